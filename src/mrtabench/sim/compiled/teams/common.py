"""What the claim-table teams share: their claim table and route, their scalar rules, and
the path signature PI and HIPC publish.

The claim table of a bundle method (ACBBA, PI and HIPC keep one, :class:`~mrtabench.
allocators.consensus.ClaimTable`) is per target ``CL_PRES`` (an unowned entry is present with
winner -1), ``CL_WIN``, ``CL_STAMP`` and the bid ``CL_BID``; the robot's route is its
``K_PATH`` row, ``R_PLEN`` long (DMCHBA's committed route too). The last path signature sent
(PI's and HIPC's) is its length ``R_SIGLEN`` and, row ``j`` of the robot's per-target fields,
its ``j``-th cell, bid and stamp (``SIG_CELL``, ``SIG_BID``, ``SIG_STAMP``; a path is never
longer than the targets). A team's own fields follow these: per target from
``COMMON_I``/``COMMON_F``, per robot from ``COMMON_R``.
"""

from __future__ import annotations

from ....allocators import bidding
from ....jit import kernel
from ..bus import publish
from ..layout import (AR_FIRST, B_LEN, B_LIST, B_SEND, CAT_ALLOC, CELL, I_G, K_AL_F, K_AL_I, K_AL_R, K_ICFG, K_MSG,
                      K_PATH, K_ROB, K_RX, K_SORT, K_STATE, K_TCELL, S_STAMP)
from ..view import is_valid

#: Per-target int fields (``K_AL_I``): the claim table's, then the last signature's row.
CL_PRES, CL_WIN, CL_STAMP, SIG_CELL, SIG_STAMP = range(5)
#: Per-target float fields (``K_AL_F``).
CL_BID, SIG_BID = range(2)
#: Per-robot fields (``K_AL_R``): the route's length, the claim clock, the last signature's length.
R_PLEN, R_CLOCK, R_SIGLEN = AR_FIRST, AR_FIRST + 1, AR_FIRST + 2
#: Where a claim-table team's own fields begin.
COMMON_I, COMMON_F, COMMON_R = 5, 2, AR_FIRST + 3


#: The Python allocators' own tie rules, compiled as they are: one definition for both paths
#: (:func:`mrtabench.allocators.bidding.outbids` and ``undercuts``).
outbids = kernel(_nrt=False, inline="always")(bidding.outbids)
undercuts = kernel(_nrt=False, inline="always")(bidding.undercuts)


@kernel(_nrt=False)
def stamp(tb):
    state = tb[K_STATE]
    state[S_STAMP] += 1
    return state[S_STAMP]


@kernel(_nrt=False)
def cb_sorted(tb, r, has_field, value_field, value, skip, stamp_field):
    """Into ``tb[K_SORT]``, in insertion order (the stamps), the cells whose ``has_field`` is
    set (``value_field`` < 0) or whose ``value_field`` equals ``value``, but ``skip``; their count."""
    ci, out = tb[K_AL_I], tb[K_SORT]
    count = 0
    for k in range(ci.shape[1]):
        if k == skip:
            continue
        if value_field >= 0:
            if ci[r, k, value_field] != value:
                continue
        elif ci[r, k, has_field] == 0:
            continue
        stamp = ci[r, k, stamp_field]
        j = count
        while j > 0 and ci[r, out[j - 1], stamp_field] > stamp:
            out[j] = out[j - 1]
            j -= 1
        out[j] = k
        count += 1
    return count


@kernel(_nrt=False, inline="always")
def on_path(tb, r, k, length):
    """The index of target ``k`` in robot ``r``'s path (its first ``length`` entries), else -1."""
    path = tb[K_PATH]
    for j in range(length):
        if path[r, j] == k:
            return j
    return -1


@kernel(_nrt=False)
def cheapest_insertion(tb, r, k, length):
    """:func:`mrtabench.allocators.routes.insertion_cost` of target ``k`` into robot ``r``'s path
    (its first ``length`` entries) from its cell, in the closed form of the empty grid:
    ``(increase, index)``, ties to the earlier index."""
    path, tcell, g = tb[K_PATH], tb[K_TCELL], tb[K_ICFG][I_G]
    start = tb[K_ROB][r, CELL]
    px, py = start // g, start % g
    cx, cy = tcell[k] // g, tcell[k] % g
    increase, index = -1, 0
    for j in range(length):
        nc = tcell[path[r, j]]
        nx, ny = nc // g, nc % g
        step = abs(px - cx) + abs(py - cy) + abs(cx - nx) + abs(cy - ny) - abs(px - nx) - abs(py - ny)
        if increase < 0 or step < increase:
            increase, index = step, j
        px, py = nx, ny
    append = abs(px - cx) + abs(py - cy)
    if increase < 0 or append < increase:
        increase, index = append, length
    return increase, index


@kernel(_nrt=False)
def insert(tb, r, k, index):
    """``path.insert(index, k)``."""
    path, ar = tb[K_PATH], tb[K_AL_R]
    for j in range(ar[r, R_PLEN], index, -1):
        path[r, j] = path[r, j - 1]
    path[r, index] = k
    ar[r, R_PLEN] += 1


@kernel(_nrt=False)
def first_broken(tb, r, now, valid):
    """:func:`mrtabench.allocators.routes.first_broken` of robot ``r``'s path with the test
    "held" (``valid``: held and valid at ``now``, a bundle method's ``release_broken``)."""
    ai, ar, path = tb[K_AL_I], tb[K_AL_R], tb[K_PATH]
    for j in range(ar[r, R_PLEN]):
        k = path[r, j]
        held = ai[r, k, CL_PRES] != 0 and ai[r, k, CL_WIN] == r
        if not held or (valid and not is_valid(tb, r, k, now)):
            return j
    return ar[r, R_PLEN]


@kernel(_nrt=False, inline="always")
def unown(tb, r, k):
    """``ClaimTable.unown`` of a present entry: no winner, no bid, its stamp kept."""
    tb[K_AL_I][r, k, CL_WIN] = -1
    tb[K_AL_F][r, k, CL_BID] = 0.0


@kernel(_nrt=False)
def drop_stale(tb, r):
    """``ClaimTable.drop_stale(sender, list)`` of the delivered row (``K_RX``): the sender's
    claims not in its list become unowned, stamps kept; how many (HIPC bumps its table
    version for each, as ``ClaimTable.set`` does)."""
    rx, ai, af = tb[K_RX], tb[K_AL_I], tb[K_AL_F]
    sender, length = rx[B_SEND], rx[B_LEN]
    dropped = 0
    for c in range(ai.shape[1]):
        if ai[r, c, CL_PRES] == 0 or ai[r, c, CL_WIN] != sender:
            continue
        listed = False
        for j in range(length):
            if rx[B_LIST + j] == c:
                listed = True
                break
        if not listed:
            unown(tb, r, c)
            dropped += 1
    return dropped


@kernel(_nrt=False)
def ac_set(tb, r, k, winner, bid, stamp):
    """``ClaimTable.set``."""
    ai = tb[K_AL_I]
    ai[r, k, CL_PRES], ai[r, k, CL_WIN], ai[r, k, CL_STAMP] = 1, winner, stamp
    tb[K_AL_F][r, k, CL_BID] = bid




@kernel(_nrt=False)
def path_announceable(tb, r):
    """Every path task is still in the table: a path still holding a just-completed task is
    not announced (the planning event due at the next wake settles it first)."""
    ai, path = tb[K_AL_I], tb[K_PATH]
    for j in range(tb[K_AL_R][r, R_PLEN]):
        if ai[r, path[r, j], CL_PRES] == 0:
            return False
    return True


@kernel(_nrt=False)
def signature_changed(tb, r, stamps):
    """Whether the path's signature (its cells and their bids, with ``stamps`` their stamps
    too: HIPC's) differs from the last one announced; a changed one becomes the last."""
    ai, af, ar, path = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_PATH]
    plen = ar[r, R_PLEN]
    same = ar[r, R_SIGLEN] == plen
    if same:
        for j in range(plen):
            k = path[r, j]
            if (ai[r, j, SIG_CELL] != k or af[r, j, SIG_BID] != af[r, k, CL_BID]
                    or (stamps and ai[r, j, SIG_STAMP] != ai[r, k, CL_STAMP])):
                same = False
                break
    if same:
        return False
    ar[r, R_SIGLEN] = plen
    for j in range(plen):
        k = path[r, j]
        ai[r, j, SIG_CELL], ai[r, j, SIG_STAMP] = k, ai[r, k, CL_STAMP]
        af[r, j, SIG_BID] = af[r, k, CL_BID]
    return True


@kernel(_nrt=False)
def publish_path(tb, r, now):
    """One record per path task ``(cell, owner r, bid, stamp, order)``, each with the whole path."""
    ai, af, path, msg = tb[K_AL_I], tb[K_AL_F], tb[K_PATH], tb[K_MSG]
    plen = tb[K_AL_R][r, R_PLEN]
    msg[1] = plen
    for j in range(plen):
        msg[2 + j] = path[r, j]
    for j in range(plen):
        k = path[r, j]
        msg[0] = ai[r, k, CL_STAMP]
        publish(tb, now, r, CAT_ALLOC, k, r, j, af[r, k, CL_BID])


@kernel(_nrt=False, inline="always")
def release_by_winner(loc, intent, mseq):
    """A record without a winner releases its cell (ACBBA's and HIPC's releases)."""
    return intent < 0
