"""DMCHBA: the Distributed Multi-task Clone Hungarian allocator (Samiei et al. 2024), SPEC 5.5.

DMCHBA extends the one-to-one Distributed Hungarian Based Algorithm (DHBA, Ismail &
Sun 2017) to multi-task allocation by cloning agents: each known agent gets
``k = ceil(T/N)`` clones, the clone x target cost matrix is squared with pseudo-tasks and
solved once with the Hungarian method. Robots exchange **no allocator messages**: every
robot rebuilds the allocation from what it shares with the others (peer positions from
state reports and its local active set). Small deterministic tie-break terms make the
optimum unique in practice, and the matrix is built in a canonical order (agents by id,
targets by ``(x, y)``), so two robots with the same inputs compute the same assignment.

A robot orders its own targets by greedy nearest neighbour and commits the first three.
It re-solves when a peer completion removed a target from its route, when its route is
empty (and the candidates or team positions changed since the last solve), and after
a collision-avoidance event; an own completion just pops the target. After a stall
recovery it plans for itself only for the rest of the trial.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..geometry import Cell
from .spec import register
from .base import REWARD, Allocator, RobotView

#: Targets committed from the ordered own assignment (SPEC 5.5).
COMMIT_DEPTH = 3
#: Cost of every pseudo-task column (its value never changes the real assignment).
PSEUDO_TASK_COST = 1.0e6
#: Total tie-break mass per term stays below this, so it never overrides a distance difference.
_TIE_BUDGET = 0.2


def clone_cost_matrix(positions, targets) -> tuple[np.ndarray, int]:
    """The square clone-expanded cost matrix and the clone count ``k``.

    Rows are ``agent * k + clone`` (agents in the given order), columns the targets in
    the given order followed by pseudo-tasks. A real entry costs
    ``d1(p_a, t_c) - 5 + eps_row * (row + 1) + eps_pair * (row + 1) * (T - c)``: the row
    term (which carries the clone index and the agent rank) prefers lower clones and
    lower robot ids, the pair term pairs lower rows with lower cells. Each term sums to
    less than 0.2 over any assignment, so integer distance differences always win.
    """
    n_agents, n_targets = len(positions), len(targets)
    if n_agents == 0:
        raise ValueError("the clone matrix needs at least one agent")
    k = max(1, math.ceil(n_targets / n_agents))
    size = n_agents * k
    pos = np.asarray(positions, np.float64).reshape(-1, 2)
    cells = np.asarray(targets, np.float64).reshape(-1, 2)
    distance = np.abs(pos[:, None, :] - cells[None, :, :]).sum(axis=2)
    rows = np.arange(1, size + 1, dtype=np.float64)[:, None]
    eps_row = _TIE_BUDGET / (max(1, n_targets) * size)
    eps_pair = _TIE_BUDGET / (max(1, n_targets) ** 2 * size)
    cost = np.full((size, size), PSEUDO_TASK_COST)
    cost[:, :n_targets] = (np.repeat(distance, k, axis=0) - REWARD + eps_row * rows
                           + eps_pair * rows * (n_targets - np.arange(n_targets))[None, :])
    return cost, k


def clone_assignment(positions, targets) -> list[list[int]]:
    """Solve the clone matrix once; return the target indices held by each agent (by clone)."""
    held: list[list[int]] = [[] for _ in positions]
    if not targets:
        return held
    cost, k = clone_cost_matrix(positions, targets)
    rows, cols = linear_sum_assignment(cost)
    for row, col in sorted(zip(rows.tolist(), cols.tolist())):
        if col < len(targets):
            held[row // k].append(col)
    return held


def nearest_neighbour_route(start: Cell, cells) -> list[Cell]:
    """Greedy nearest-neighbour order from ``start`` (ties: smaller ``(x, y)``)."""
    rest = sorted(cells)
    route: list[Cell] = []
    here = start
    while rest:
        nxt = min(rest, key=lambda c: (abs(c[0] - here[0]) + abs(c[1] - here[1]), c))
        rest.remove(nxt)
        route.append(nxt)
        here = nxt
    return route


@register
class DMCHBA(Allocator):
    name = "dmchba"
    objective_specific = False
    default_params = {"shared": {}}

    def setup(self, robot_id, n_robots, objective, rng):
        super().setup(robot_id, n_robots, objective, rng)
        self.route: list[Cell] = []
        self.assigned: tuple[Cell, ...] = ()
        self.self_only = False
        self.must_solve = True
        self.last_inputs = None
        self.solves = 0

    def team(self, view: RobotView) -> tuple[tuple[int, Cell], ...]:
        """Self plus every peer with a known position (self only after a stall recovery)."""
        if self.self_only:
            return ((self.robot_id, view.cell),)
        return tuple(sorted([*view.peer_positions.items(), (self.robot_id, view.cell)]))

    def team_assignment(self, view: RobotView) -> dict[int, tuple[Cell, ...]]:
        """One clone-Hungarian solve over the team: the targets each robot holds (by clone)."""
        team = self.team(view)
        targets = view.valid_targets
        held = clone_assignment([cell for _, cell in team], targets)
        return {rid: tuple(targets[c] for c in cols) for (rid, _), cols in zip(team, held)}

    def solve(self, view: RobotView) -> tuple[Cell, ...]:
        """Solve and return the own targets in nearest-neighbour order."""
        self.solves += 1
        return tuple(nearest_neighbour_route(view.cell, self.team_assignment(view)[self.robot_id]))

    def plan(self, view: RobotView) -> Cell | None:
        self.route = [cell for cell in self.route if view.is_valid(cell)]
        if self.must_solve or not self.route:
            inputs = (view.valid_targets, self.team(view))
            if self.must_solve or inputs != self.last_inputs:
                self.assigned = self.solve(view)
                self.route = list(self.assigned[:COMMIT_DEPTH])
                self.last_inputs = inputs
                self.must_solve = False
        return self.route[0] if self.route else None

    def on_target_removed(self, cell: Cell, by_self: bool, view: RobotView) -> None:
        if cell in self.route:
            self.route.remove(cell)
            if not by_self:
                self.must_solve = True

    def on_collision_event(self, view: RobotView) -> bool:
        self.must_solve = True
        return True

    def recover(self, view: RobotView) -> None:
        self.self_only = True
        self.must_solve = True
        self.route = []

    def current_route(self) -> tuple[Cell, ...]:
        return tuple(self.route)

    def assigned_route(self) -> tuple[Cell, ...]:
        """The full ordered own assignment of the last solve (the pre-allocation view, SPEC 8;
        the :class:`~.base.FullAssignment` protocol)."""
        return self.assigned
