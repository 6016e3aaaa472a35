"""A receiver's challenge inputs packed in one array, for :func:`.fast.challenge_packed`.

At 16 robots x 100 targets a DGA receiver challenges its local best with ~150,000
received plans per mission, and Numba's call of the compiled challenge paid
for each of its 17 arguments: about as much as the encoding and most of the bounded
repair of a losing plan. The snapshot's tables do not change between those calls (a
snapshot lives until the candidates or the team change, ~80 challenges on average), so
they are packed once per snapshot and the call passes the plan, this array, the local
best and the output rows.

Layout (int64): the :data:`.fast.PACK_HEADER` fields ``(slots R, candidates C, grid side g,
objective, team-lookup length L, scratch width W, all allowed)``, then ``ext[C, C + R]``
(``ext[c, a]``: the distance to candidate ``c`` from candidate ``a``, and from slot ``r``'s
start at ``a = C + r``: the appends of repair read every slot's cost for one cell from
one row), ``allowed[R, C]`` (0/1), ``floors[C]``, ``slot_lookup[L]``, ``cell_lookup[g * g]``,
and the kernel's scratch: ``raw[R, W]``, ``raw_lens[R]``, ``seen[C]``, ``lengths[R]``,
``ends[R]``. ``W`` bounds the gene rows of a plan the kernel can take; a longer plan gets
a wider table.
"""

from __future__ import annotations

import numpy as np

from .fast import PACK_HEADER


def challenge_tables(problem, lookups, width: int) -> np.ndarray:
    """The packed tables of ``problem`` (a step-priced :class:`.ops.GaProblem`) with the
    snapshot's ``lookups`` ``(slot_lookup, cell_lookup, grid_size)``, scratch for plans of
    up to ``width`` gene rows."""
    slot_lookup, cell_lookup, grid_size = lookups
    n_slots, n_cand = problem.start_dist.shape
    width = max(1, int(width))
    allowed = problem.allowed
    header = np.array([n_slots, n_cand, grid_size, problem.objective, len(slot_lookup), width,
                       int(bool(allowed.all()))], np.int64)
    assert len(header) == PACK_HEADER
    ext = np.concatenate((problem.cell_dist, problem.start_dist)).T  # (C, C + R): row c, the costs to reach c
    scratch = np.zeros(n_slots * width + 3 * n_slots + n_cand, np.int64)
    return np.concatenate((header, ext.ravel(), allowed.ravel().astype(np.int64), problem.append_floors,
                           slot_lookup, cell_lookup, scratch)).astype(np.int64, copy=False)

def tables_for(problem, lookups, n_rows: int) -> np.ndarray:
    """``problem``'s packed tables for a plan of ``n_rows`` gene rows, kept on the problem
    (one robot's snapshot, used by one thread) and rebuilt only for other lookups or a
    longer plan than the last table's scratch holds."""
    cached = problem.__dict__.get("_packed_challenge")
    if cached is None or cached[0] is not lookups or cached[1][5] < n_rows:
        cached = (lookups, challenge_tables(problem, lookups, max(n_rows, 8)))
        problem.__dict__["_packed_challenge"] = cached
    return cached[1]
