"""DMCHBA in the loop (Samiei et al. 2024; docs/allocators_matching_evolutionary.md, "DMCHBA").

:class:`~mrtabench.allocators.dmchba.DMCHBA` over arrays, statement for statement; the Python
class stays the reference (tests/integration/test_compiled_consensus.py). It sends no messages,
so the loop runs its plan and hooks where the Python shell calls them. Per robot, the committed
route is its ``K_PATH`` row (length ``R_PLEN``, :mod:`.common`), and ``K_AUX`` holds the flags
and the inputs of the last solve (:func:`dm_offsets`); a solve builds the clone matrix in
``K_HS_F`` and solves it with :func:`lsap` in ``K_HS_I``.
"""

from __future__ import annotations

import numpy as np

from ....allocators.base import REWARD
from ....allocators.dmchba import DMCHBA, COMMIT_DEPTH as DMCHBA_DEPTH, PSEUDO_TASK_COST as DMCHBA_PSEUDO_COST, TIE_BUDGET as DMCHBA_TIE_BUDGET
from ....jit import kernel
from ..layout import (CELL, I_G, K_AL_R, K_AUX, K_HS_F, K_HS_I, K_ICFG, K_ORDER, K_PATH, K_PEER, K_ROB, K_TARGET_AT,
                      K_TCELL, SEEN)
from .common import COMMON_R, R_PLEN, on_path, release_by_winner
from .spec import TeamSpec
from ..view import is_valid, manhattan




DM_MUST, DM_SELF, DM_HASLAST = range(3)


@kernel(_nrt=False, inline="always")
def dm_offsets(n, m):
    """Column offsets in a robot's ``K_AUX`` row after the flags: the last solve's team (a
    cell per robot id, -1: not in it) and valid targets (0/1 per target), then the row's width."""
    o_team = DM_HASLAST + 1
    o_valid = o_team + n
    return o_team, o_valid, o_valid + m


@kernel(_nrt=False, inline="always")
def _dm_cap(scratch):
    """The largest clone matrix's size (``K_HS_I`` holds 9 rows of it, see :func:`_dm_scratch`)."""
    return scratch.shape[0] // 9


@kernel(_nrt=False, inline="always")
def _dm_scratch(cap):
    """Offsets in ``K_HS_I`` (after the team ids, cells and valid targets, ``3 * cap``):
    :func:`lsap`'s path, col4row, row4col, SR, SC and remaining; and in ``K_HS_F`` after the
    ``cap * cap`` cost matrix: u, v and the shortest path costs."""
    base = 3 * cap
    return base, base + cap, base + 2 * cap, base + 3 * cap, base + 4 * cap, base + 5 * cap


@kernel(_nrt=False)
def lsap(cost, size, u, v, spc, path, col4row, row4col, sr, sc, remaining):
    """The square linear sum assignment of ``cost`` (row-major, ``size x size``) into
    ``col4row``: the shortest augmenting path method of Crouse (2016, "On implementing 2D
    rectangular assignment algorithms", Algorithm 1), with the choices SciPy's
    ``linear_sum_assignment`` makes where several columns tie (the columns scanned from the
    last; a tie goes to an unassigned column), so it returns SciPy's assignment also where
    the optimum is not unique (tested equal, ties included). Rows are added one at a time;
    each is joined to the assignment by a Dijkstra search over reduced costs, then the dual
    variables ``u`` (rows) and ``v`` (columns) are updated and the path is flipped."""
    for i in range(size):
        u[i] = 0.0
        v[i] = 0.0
        col4row[i] = -1
        row4col[i] = -1
        path[i] = -1
    for row in range(size):
        for j in range(size):
            remaining[j] = size - 1 - j
            spc[j] = np.inf
            sr[j] = 0
            sc[j] = 0
        left = size
        low = 0.0
        i = row
        sink = -1
        while sink < 0:
            sr[i] = 1
            best, lowest = -1, np.inf
            for it in range(left):
                j = remaining[it]
                reduced = low + cost[i * size + j] - u[i] - v[j]
                if reduced < spc[j]:
                    path[j] = i
                    spc[j] = reduced
                if spc[j] < lowest or (spc[j] == lowest and row4col[j] < 0):
                    lowest = spc[j]
                    best = it
            low = lowest
            if low == np.inf:
                raise RuntimeError("lsap: an infeasible cost matrix")
            j = remaining[best]
            if row4col[j] < 0:
                sink = j
            else:
                i = row4col[j]
            sc[j] = 1
            left -= 1
            remaining[best] = remaining[left]
        u[row] += low
        for i in range(size):
            if sr[i] != 0 and i != row:
                u[i] += low - spc[col4row[i]]
        for j in range(size):
            if sc[j] != 0:
                v[j] -= low - spc[j]
        j = sink
        while True:
            i = path[j]
            row4col[j] = i
            col4row[i], j = j, col4row[i]
            if i == row:
                break


@kernel(_nrt=False)
def _dm_inputs(tb, r, now):
    """The solve's inputs, ``(valid_targets, team)``, into ``K_HS_I``: the team's ids and cells
    (self plus every perceived peer by id; self alone after a recovery) and the valid targets
    in cell order; returns ``(team size, target count)``."""
    rob, peer, aux, scratch, order = tb[K_ROB], tb[K_PEER], tb[K_AUX], tb[K_HS_I], tb[K_ORDER]
    n, m = rob.shape[0], order.shape[0]
    cap = _dm_cap(scratch)
    agents = 0
    for p in range(n):
        cell = rob[r, CELL] if p == r else (-1 if aux[r, DM_SELF] != 0 else peer[r, p, SEEN])
        if cell >= 0:
            scratch[agents] = p
            scratch[cap + agents] = cell
            agents += 1
    count = 0
    for j in range(m):
        k = order[j]
        if is_valid(tb, r, k, now):
            scratch[2 * cap + count] = k
            count += 1
    return agents, count


@kernel(_nrt=False)
def _dm_same_inputs(tb, r, agents, count):
    """Whether the inputs in ``K_HS_I`` are those of the robot's last solve."""
    aux, scratch, n, m = tb[K_AUX], tb[K_HS_I], tb[K_ROB].shape[0], tb[K_ORDER].shape[0]
    if aux[r, DM_HASLAST] == 0:
        return False
    cap = _dm_cap(scratch)
    o_team, o_valid, _ = dm_offsets(n, m)
    held = 0
    for p in range(n):
        cell = aux[r, o_team + p]
        if cell >= 0:
            if held >= agents or scratch[held] != p or scratch[cap + held] != cell:
                return False
            held += 1
    if held != agents:
        return False
    seen = 0
    for k in range(m):
        if aux[r, o_valid + k] != 0:
            seen += 1
    if seen != count:
        return False
    for j in range(count):
        if aux[r, o_valid + scratch[2 * cap + j]] == 0:
            return False
    return True


@kernel(_nrt=False)
def _dm_keep_inputs(tb, r, agents, count):
    """Remember the inputs in ``K_HS_I`` as the robot's last solve's."""
    aux, scratch, n, m = tb[K_AUX], tb[K_HS_I], tb[K_ROB].shape[0], tb[K_ORDER].shape[0]
    cap = _dm_cap(scratch)
    o_team, o_valid, _ = dm_offsets(n, m)
    for p in range(n):
        aux[r, o_team + p] = -1
    for a in range(agents):
        aux[r, o_team + scratch[a]] = scratch[cap + a]
    for k in range(m):
        aux[r, o_valid + k] = 0
    for j in range(count):
        aux[r, o_valid + scratch[2 * cap + j]] = 1
    aux[r, DM_HASLAST] = 1


@kernel(_nrt=False)
def _dm_solve(tb, r, agents, count):
    """:meth:`DMCHBA.solve` on the inputs in ``K_HS_I``: one clone-Hungarian solve over the
    team (:func:`~mrtabench.allocators.dmchba.manhattan_clone_costs`' matrix, entry by entry
    in its operation order), then the own targets in greedy nearest-neighbour order from the
    robot's cell; the first ``DMCHBA_DEPTH`` become the route."""
    scratch, costs, tcell, path, ar = tb[K_HS_I], tb[K_HS_F], tb[K_TCELL], tb[K_PATH], tb[K_AL_R]
    g = tb[K_ICFG][I_G]
    ar[r, R_PLEN] = 0
    if count == 0:
        return
    cap = _dm_cap(scratch)
    k = max(1, (count + agents - 1) // agents)
    size = agents * k
    eps_row = DMCHBA_TIE_BUDGET / (max(1, count) * size)
    eps_pair = DMCHBA_TIE_BUDGET / (max(1, count) ** 2 * size)
    for i in range(size * size):
        costs[i] = DMCHBA_PSEUDO_COST
    own = -1
    for row in range(size):
        a = row // k
        if scratch[a] == r:
            own = a
        rank = float(row + 1)
        row_term, pair_weight = eps_row * rank, eps_pair * rank
        here = scratch[cap + a]
        for c in range(count):
            d = float(manhattan(here, tcell[scratch[2 * cap + c]], g))
            costs[row * size + c] = ((d - REWARD) + row_term) + pair_weight * (count - c)
    o_path, o_col, o_row, o_sr, o_sc, o_rem = _dm_scratch(cap)
    f0 = cap * cap
    lsap(costs, size, costs[f0:f0 + cap], costs[f0 + cap:f0 + 2 * cap], costs[f0 + 2 * cap:f0 + 3 * cap],
         scratch[o_path:o_path + cap], scratch[o_col:o_col + cap], scratch[o_row:o_row + cap],
         scratch[o_sr:o_sr + cap], scratch[o_sc:o_sc + cap], scratch[o_rem:o_rem + cap])
    # the own targets (at most k), greedy nearest neighbour from the robot's cell, ties: the lower cell
    held = 0
    for row in range(own * k, own * k + k):
        col = scratch[o_col + row]
        if col < count:
            scratch[o_rem + held] = tcell[scratch[2 * cap + col]]  # (the search is done with remaining)
            held += 1
    here = tb[K_ROB][r, CELL]
    while held > 0 and ar[r, R_PLEN] < DMCHBA_DEPTH:
        pick = 0
        for j in range(1, held):
            dj, dp = manhattan(here, scratch[o_rem + j], g), manhattan(here, scratch[o_rem + pick], g)
            if dj < dp or (dj == dp and scratch[o_rem + j] < scratch[o_rem + pick]):
                pick = j
        here = scratch[o_rem + pick]
        path[r, ar[r, R_PLEN]] = tb[K_TARGET_AT][here]
        ar[r, R_PLEN] += 1
        held -= 1
        scratch[o_rem + pick] = scratch[o_rem + held]


@kernel(_nrt=False)
def _dm_plan(tb, r, now):
    """:meth:`DMCHBA.plan`: drop the route's invalid targets; re-solve when asked to or when
    the route is empty and the inputs changed; the route's first target (-1: none)."""
    aux, path, ar = tb[K_AUX], tb[K_PATH], tb[K_AL_R]
    kept = 0
    for j in range(ar[r, R_PLEN]):
        k = path[r, j]
        if is_valid(tb, r, k, now):
            path[r, kept] = k
            kept += 1
    ar[r, R_PLEN] = kept
    if aux[r, DM_MUST] != 0 or kept == 0:
        agents, count = _dm_inputs(tb, r, now)
        if aux[r, DM_MUST] != 0 or not _dm_same_inputs(tb, r, agents, count):
            _dm_solve(tb, r, agents, count)
            _dm_keep_inputs(tb, r, agents, count)
            aux[r, DM_MUST] = 0
    return path[r, 0] if ar[r, R_PLEN] > 0 else -1


@kernel(_nrt=False)
def _dm_removed(tb, r, k, by_self):
    """:meth:`DMCHBA.on_target_removed`: the target leaves the route; a peer's completion of
    a routed target asks for a new solve."""
    path, ar = tb[K_PATH], tb[K_AL_R]
    length = ar[r, R_PLEN]
    j = on_path(tb, r, k, length)
    if j < 0:
        return
    for i in range(j, length - 1):
        path[r, i] = path[r, i + 1]
    ar[r, R_PLEN] = length - 1
    if not by_self:
        tb[K_AUX][r, DM_MUST] = 1


@kernel(_nrt=False)
def _dm_recover(tb, r):
    """:meth:`DMCHBA.recover`: plan for itself only from now on, re-solve, forget the route."""
    aux = tb[K_AUX]
    aux[r, DM_SELF] = 1
    aux[r, DM_MUST] = 1
    tb[K_AL_R][r, R_PLEN] = 0


@kernel(_nrt=False)
def _dm_collision(tb, r):
    """``on_collision_event``: a new solve at the next call."""
    tb[K_AUX][r, DM_MUST] = 1


# -- the Python side --------------------------------------------------------------------------------
def _sizes(width: int) -> np.ndarray:
    return np.zeros(1, np.int64)


def _tables(n: int, m: int, width: int) -> tuple:
    """``K_AUX`` to ``K_HS_X``: the per-robot flags and last inputs (a solve first) and the
    solve's scratch, sized for the largest clone matrix (``n * ceil(m / n) < m + n`` rows)."""
    aux = np.zeros((n, dm_offsets(n, m)[2]), np.int64)
    aux[:, DM_MUST] = 1
    cap = m + n
    return (aux, np.zeros(9 * cap, np.int64), np.zeros(cap * cap + 3 * cap), np.zeros(n, np.int64),
            np.zeros(n), np.zeros(n, np.int64))


TEAM = TeamSpec(
    name="dmchba", kind=5, mirrors=DMCHBA, accepts=lambda options: True, fresh=DMCHBA.is_fresh,
    fields=(1, 1, COMMON_R), message_sizes=_sizes, plan=_dm_plan, removed=_dm_removed, recover=_dm_recover,
    collision=_dm_collision, is_release=release_by_winner, sends=False, route_width=DMCHBA_DEPTH, tables=_tables)
