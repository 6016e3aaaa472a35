"""Shared A* planner on the four-connected grid (docs/benchmark.md, "Planner").

Priority ``g + Manhattan(cell, goal)``; neighbours expanded in order N, E, S, W with a
FIFO tie-break. The step cost into a cell is ``1.0 + 0.3 x quarter turns`` from the
heading the robot would have on arrival at the current cell, ``+ 4.0`` if this robot
already visited that cell; stepping onto a still-active target costs the floor
``0.01`` instead, so among near-equal routes the planner passes over open targets.
Blocked cells are never entered; a blocked goal fails the search. The heading is
carried along the best path found to each cell (cell-state A*, as in the study).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from functools import lru_cache

from ..geometry import Cell

MOVE_COST = 1.0
TURN_COST = 0.3
REVISIT_PENALTY = 4.0
TARGET_STEP_COST = 0.01


@dataclass(frozen=True, slots=True)
class PlannerCosts:
    move: float = MOVE_COST
    turn: float = TURN_COST
    revisit: float = REVISIT_PENALTY
    target_floor: float = TARGET_STEP_COST


DEFAULT_COSTS = PlannerCosts()
# Turn count indexed by (new_heading - heading) % 4.
_TURNS = (0, 1, 2, 1)


@lru_cache(maxsize=16)
def _neighbour_table(g: int) -> tuple[tuple[tuple[int, int], ...], ...]:
    """For each flat index ``x*g + y``: ((neighbour index, heading), ...) in N, E, S, W order."""
    table = []
    for x in range(g):
        for y in range(g):
            row = []
            if y + 1 < g:
                row.append((x * g + y + 1, 0))
            if x + 1 < g:
                row.append(((x + 1) * g + y, 1))
            if y - 1 >= 0:
                row.append((x * g + y - 1, 2))
            if x - 1 >= 0:
                row.append(((x - 1) * g + y, 3))
            table.append(tuple(row))
    return tuple(table)


def astar(grid_size: int, start: Cell, heading: int, goal: Cell, blocked=(), visited=(),
          active_targets=(), costs: PlannerCosts = DEFAULT_COSTS) -> list[Cell] | None:
    """Plan a path ``start -> goal``; return the cells after ``start`` or ``None``.

    Args:
        blocked: cells that must not be entered (peers' perceived cells, cells that
            just blocked a move). A blocked goal fails the search.
        visited: cells this robot already entered (revisit penalty).
        active_targets: still-active targets (reduced step cost).
    """
    g = grid_size
    if goal in blocked:
        return None
    if start == goal:
        return []
    s_idx = start[0] * g + start[1]
    goal_idx = goal[0] * g + goal[1]
    gx, gy = goal
    neighbours = _neighbour_table(g)
    size = g * g
    blocked_idx = {c[0] * g + c[1] for c in blocked}
    visited_idx = {c[0] * g + c[1] for c in visited}
    target_idx = {c[0] * g + c[1] for c in active_targets}
    move, turn, revisit, floor = costs.move, costs.turn, costs.revisit, costs.target_floor
    best = [float("inf")] * size
    head = [0] * size
    parent = [-1] * size
    closed = bytearray(size)
    best[s_idx] = 0.0
    head[s_idx] = heading
    heap = [(abs(start[0] - gx) + abs(start[1] - gy), 0, s_idx)]
    counter = 0
    push, pop = heapq.heappush, heapq.heappop
    while heap:
        _, _, idx = pop(heap)
        if closed[idx]:
            continue
        if idx == goal_idx:
            break
        closed[idx] = 1
        base = best[idx]
        h_here = head[idx]
        for nxt, h_new in neighbours[idx]:
            if closed[nxt] or nxt in blocked_idx:
                continue
            if nxt in target_idx:
                step = floor
            else:
                step = move + turn * _TURNS[(h_new - h_here) % 4]
                if nxt in visited_idx:
                    step += revisit
            cand = base + step
            if cand < best[nxt]:
                best[nxt] = cand
                head[nxt] = h_new
                parent[nxt] = idx
                counter += 1
                nx, ny = divmod(nxt, g)
                push(heap, (cand + abs(nx - gx) + abs(ny - gy), counter, nxt))
    else:
        return None
    path = []
    idx = goal_idx
    while idx != s_idx:
        path.append(divmod(idx, g))
        idx = parent[idx]
    path.reverse()
    return path


def path_cost(grid_size: int, start: Cell, heading: int, path: list[Cell], visited=(),
              active_targets=(), costs: PlannerCosts = DEFAULT_COSTS) -> float:
    """Cost of a given path under the planner's step costs (reference for tests)."""
    total = 0.0
    here, h = start, heading
    visited, targets = set(visited), set(active_targets)
    for cell in path:
        step = (cell[0] - here[0], cell[1] - here[1])
        h_new = ((0, 1), (1, 0), (0, -1), (-1, 0)).index(step)
        if cell in targets:
            total += costs.target_floor
        else:
            total += costs.move + costs.turn * _TURNS[(h_new - h) % 4]
            if cell in visited:
                total += costs.revisit
        here, h = cell, h_new
    return total
