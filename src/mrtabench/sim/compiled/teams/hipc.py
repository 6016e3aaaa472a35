"""HIPC in the loop (Johnson, Choi & How 2016; docs/allocators_consensus.md, "HIPC").

:class:`~mrtabench.allocators.hipc.HIPC` over arrays, statement for statement; the Python class
stays the reference (tests/integration/test_compiled_consensus.py). The claim table, path and
last signature (with its stamps) are the shared ones (:mod:`.common`), plus the table's version
counter (``HR_VERSION``: every set, pop and clear bumps it, as ``ClaimTable`` does, because the
plan key reads it); the pending releases are a dict with insertion stamps (``HI_P*``). Per
robot, ``K_AUX`` holds the plan key of the last call and the prediction tracker (see
:func:`hi_offsets`); the greedy team assignment works in ``K_HS_I`` and ``K_HS_F``.
"""

from __future__ import annotations

import numpy as np

from ....allocators.base import EPS, REWARD
from ....allocators.hipc import BAD_PREDICTION_LIMIT, HIPC, HipcRecord
from ....comms.encoding import encoded_size
from ....jit import kernel
from ..bus import publish
from ..clock import book, clock_ns
from ..layout import (B_INT, B_LEN, B_LIST, B_LOC, B_SEND, B_STAMP, CAT_ALLOC, CELL, I_DEPTH, I_G, I_WIDTH, K_AL_F,
                      K_AL_I, K_AL_R, K_AUX, K_HS_B, K_HS_BF, K_HS_F, K_HS_I, K_HS_X, K_ICFG, K_MSG, K_ORDER, K_PATH,
                      K_PEER, K_ROB, K_RX, K_SORT, K_TCELL, MAX_LIST, SEEN)
from .common import (CL_BID, CL_PRES, CL_STAMP, CL_WIN, COMMON_F, COMMON_I, COMMON_R, R_CLOCK, R_PLEN, ac_set,
                     cb_sorted, drop_stale, first_broken, outbids, path_announceable, publish_path,
                     release_by_winner, signature_changed, stamp)
from .spec import TeamSpec
from ..view import is_valid, manhattan

#: Per-target int fields (``K_AL_I``) after the shared ones: removed, pending release (its stamp, its order).
HI_REMOVED, HI_PHAS, HI_PSTAMP, HI_PORDER = range(COMMON_I, COMMON_I + 4)
#: Per-robot field (``K_AL_R``) after the shared ones: the claim table's version.
HR_VERSION = COMMON_R



NO_PREDICTION = -2  # (a prediction of no task is -1)


@kernel(_nrt=False, inline="always")
def hi_offsets(n, m, w):
    """Column offsets in a robot's ``K_AUX`` row: the plan key (set flag 0, cell 1, table
    version 2, path length 3, then the path, the perceived peers, the valid targets and the
    bad-prediction counts), then the tracker (bad counts, -1 absent; predictions, -2
    absent; the last plan received per peer, length -1 absent, then the cells)."""
    o_path = 4
    o_peers = o_path + w
    o_valid = o_peers + n
    o_kbad = o_valid + m
    o_bad = o_kbad + n
    o_pred = o_bad + n
    o_lplen = o_pred + n
    o_lplan = o_lplen + n
    return o_path, o_peers, o_valid, o_kbad, o_bad, o_pred, o_lplen, o_lplan, o_lplan + n * w


@kernel(_nrt=False, inline="always")
def hs_offsets(n, m, w):
    """Offsets in the greedy's scratch ``K_HS_I``: the remaining cells (from 0), each cell's
    claimant (-1: none; its bid in ``K_HS_F``), each robot's modeled flag, route end, plan
    (``w`` cells) and plan length."""
    o_claim, o_mod = m, 2 * m
    o_ends = o_mod + n
    o_plans = o_ends + n
    o_lens = o_plans + n * w
    return o_claim, o_mod, o_ends, o_plans, o_lens


@kernel(_nrt=False)
def _hi_set(tb, r, k, winner, bid, stamp):
    ac_set(tb, r, k, winner, bid, stamp)
    tb[K_AL_R][r, HR_VERSION] += 1


@kernel(_nrt=False)
def _hi_pop(tb, r, k):
    tb[K_AL_I][r, k, CL_PRES] = 0
    tb[K_AL_R][r, HR_VERSION] += 1


@kernel(_nrt=False)
def _hi_release_suffix(tb, r, index):
    """``release_suffix`` with HIPC's ``_release``: a held cell becomes unowned with a fresh
    stamp, which the pending releases remember (a new key goes last)."""
    ai, ar, path = tb[K_AL_I], tb[K_AL_R], tb[K_PATH]
    for j in range(index, ar[r, R_PLEN]):
        k = path[r, j]
        if ai[r, k, CL_PRES] != 0 and ai[r, k, CL_WIN] == r:
            ar[r, R_CLOCK] += 1
            _hi_set(tb, r, k, -1, 0.0, ar[r, R_CLOCK])
            if ai[r, k, HI_PHAS] == 0:
                ai[r, k, HI_PHAS] = 1
                ai[r, k, HI_PORDER] = stamp(tb)
            ai[r, k, HI_PSTAMP] = ar[r, R_CLOCK]
    if index < ar[r, R_PLEN]:
        ar[r, R_PLEN] = index


@kernel(_nrt=False)
def _hi_best_of(tb, robot, n_remaining):
    """``best_of(robot)`` of :func:`greedy_team_assignment`: ``(cell, score)``, -1 for none."""
    hs, hf, tcell, g = tb[K_HS_I], tb[K_HS_F], tb[K_TCELL], tb[K_ICFG][I_G]
    o_claim, _, o_ends, _, _ = hs_offsets(tb[K_ROB].shape[0], tcell.shape[0], tb[K_ICFG][I_WIDTH])
    end = hs[o_ends + robot]
    best, best_score = -1, 0.0
    for j in range(n_remaining):
        k = hs[j]
        score = REWARD - float(manhattan(end, tcell[k], g))
        if best < 0 or score > best_score + EPS:
            claimant = hs[o_claim + k]
            if claimant >= 0 and claimant != robot and outbids(hf[k], claimant, score, robot):
                continue
            best, best_score = k, score
    return best, best_score


@kernel(_nrt=False)
def _hi_team_plan(tb, r, now, everyone):
    """``team_plan(view, neighbourhood(view, everyone))`` into the scratch (:func:`hs_offsets`):
    the modeled flags and, per modeled robot, its plan."""
    hs, hf, ai, af = tb[K_HS_I], tb[K_HS_F], tb[K_AL_I], tb[K_AL_F]
    rob, peer, order, icfg = tb[K_ROB], tb[K_PEER], tb[K_ORDER], tb[K_ICFG]
    n, m, depth = rob.shape[0], tb[K_TCELL].shape[0], icfg[I_DEPTH]
    w = icfg[I_WIDTH]
    o_bad = hi_offsets(n, m, w)[4]
    aux = tb[K_AUX]
    o_claim, o_mod, o_ends, o_plans, o_lens = hs_offsets(n, m, w)
    for p in range(n):  # neighbourhood: self, and every known peer (predictable, unless everyone)
        modeled = p == r
        if not modeled and peer[r, p, SEEN] >= 0:
            modeled = everyone or aux[r, o_bad + p] < BAD_PREDICTION_LIMIT
        hs[o_mod + p] = 1 if modeled else 0
        hs[o_ends + p] = rob[r, CELL] if p == r else peer[r, p, SEEN]
        hs[o_lens + p] = 0
    count = 0
    for jj in range(order.shape[0]):  # the valid cells, but those won by a robot not planned for
        k = order[jj]
        hs[o_claim + k] = -1
        if not is_valid(tb, r, k, now):
            continue
        if ai[r, k, CL_PRES] != 0 and ai[r, k, CL_WIN] >= 0 and ai[r, k, CL_WIN] != r:
            winner = ai[r, k, CL_WIN]
            if hs[o_mod + winner] == 0:
                continue
            hs[o_claim + k] = winner
            hf[k] = af[r, k, CL_BID]
        hs[count] = k
        count += 1
    best_cell, best_score = tb[K_HS_B], tb[K_HS_BF]
    for p in range(n):  # best = {r: best_of(r) for r in order}; -2: no entry (deleted or not modeled)
        if hs[o_mod + p] != 0:
            best_cell[p], best_score[p] = _hi_best_of(tb, p, count)
        else:
            best_cell[p] = -2
    while True:
        robot, top = -1, 0.0
        for p in range(n):
            if best_cell[p] >= 0 and (robot < 0 or best_score[p] > top + EPS):
                robot, top = p, best_score[p]
        if robot < 0:
            break
        cell = best_cell[robot]
        length = hs[o_lens + robot]
        hs[o_plans + robot * w + length] = cell
        hs[o_lens + robot] = length + 1
        hs[o_ends + robot] = tb[K_TCELL][cell]
        for j in range(count):  # remaining.remove(cell)
            if hs[j] == cell:
                for i in range(j, count - 1):
                    hs[i] = hs[i + 1]
                count -= 1
                break
        if length + 1 >= depth:
            best_cell[robot] = -2
        else:
            best_cell[robot], best_score[robot] = _hi_best_of(tb, robot, count)
        for p in range(n):
            if best_cell[p] == cell:
                best_cell[p], best_score[p] = _hi_best_of(tb, p, count)


@kernel(_nrt=False)
def _hi_plan_key(tb, r, now):
    """Whether the plan key (cell, perceived peers, valid targets, table version, bad-prediction
    counts, path) equals the last call's; it is stored as the last call's either way."""
    ai, ar, path, aux, rob, peer, icfg = tb[K_AL_I], tb[K_AL_R], tb[K_PATH], tb[K_AUX], tb[K_ROB], tb[K_PEER], tb[K_ICFG]
    n, m, w = rob.shape[0], tb[K_TCELL].shape[0], icfg[I_WIDTH]
    o_path, o_peers, o_valid, o_kbad, o_bad = hi_offsets(n, m, w)[:5]
    row = aux[r]
    same = row[0] != 0 and row[1] == rob[r, CELL] and row[2] == ar[r, HR_VERSION] and row[3] == ar[r, R_PLEN]
    if same:
        for j in range(ar[r, R_PLEN]):
            if row[o_path + j] != path[r, j]:
                same = False
    if same:
        for p in range(n):
            if row[o_peers + p] != peer[r, p, SEEN] or row[o_kbad + p] != row[o_bad + p]:
                same = False
    for k in range(m):  # compared and stored: the only part computed here
        valid = 1 if is_valid(tb, r, k, now) else 0
        same = same and row[o_valid + k] == valid
        row[o_valid + k] = valid
    row[0], row[1], row[2], row[3] = 1, rob[r, CELL], ar[r, HR_VERSION], ar[r, R_PLEN]
    for j in range(ar[r, R_PLEN]):
        row[o_path + j] = path[r, j]
    for p in range(n):
        row[o_peers + p] = peer[r, p, SEEN]
        row[o_kbad + p] = row[o_bad + p]
    return same


@kernel(_nrt=False)
def _hi_plan(tb, r, now):
    """``HIPC.plan``: the memo on the plan key; repair, plan the neighbourhood, claim the own
    part, predict the peers (excluded ones from a plan for every known robot)."""
    ar, path, hs, icfg, aux, peer = tb[K_AL_R], tb[K_PATH], tb[K_HS_I], tb[K_ICFG], tb[K_AUX], tb[K_PEER]
    n, m, w = tb[K_ROB].shape[0], tb[K_TCELL].shape[0], icfg[I_WIDTH]
    if _hi_plan_key(tb, r, now):
        return path[r, 0] if ar[r, R_PLEN] > 0 else -1
    _hi_release_suffix(tb, r, first_broken(tb, r, now, True))
    _hi_team_plan(tb, r, now, False)
    _, o_mod, _, o_plans, o_lens = hs_offsets(n, m, w)
    own = hs[o_lens + r]
    differs = own != ar[r, R_PLEN]
    for j in range(min(own, ar[r, R_PLEN])):
        if hs[o_plans + r * w + j] != path[r, j]:
            differs = True
    if differs:
        _hi_release_suffix(tb, r, 0)
        ai, tcell, g = tb[K_AL_I], tb[K_TCELL], icfg[I_G]
        prev = tb[K_ROB][r, CELL]
        for j in range(own):  # appended bids, claimed in order
            k = hs[o_plans + r * w + j]
            ar[r, R_CLOCK] += 1
            _hi_set(tb, r, k, r, REWARD - float(manhattan(prev, tcell[k], g)), ar[r, R_CLOCK])
            ai[r, k, HI_PHAS] = 0
            path[r, j] = k
            prev = tcell[k]
        ar[r, R_PLEN] = own
    o_pred = hi_offsets(n, m, w)[5]
    excluded, flags = False, tb[K_HS_X]
    for p in range(n):  # predictions for the modeled peers; the known others are excluded
        flags[p] = 0
        if p == r:
            continue
        if hs[o_mod + p] != 0:
            aux[r, o_pred + p] = hs[o_plans + p * w] if hs[o_lens + p] > 0 else -1
        elif peer[r, p, SEEN] >= 0:
            excluded, flags[p] = True, 1
    if excluded:  # (the flags outlive the scratch the second plan overwrites)
        _hi_team_plan(tb, r, now, True)
        for p in range(n):
            if flags[p] != 0:
                aux[r, o_pred + p] = hs[o_plans + p * w] if hs[o_lens + p] > 0 else -1
    return path[r, 0] if ar[r, R_PLEN] > 0 else -1


@kernel(_nrt=False)
def _hi_observe(tb, r, sender):
    """``PredictionTracker.observe`` of the delivered row's bundle (``K_RX``)."""
    rx, aux, icfg = tb[K_RX], tb[K_AUX], tb[K_ICFG]
    n, m, w = tb[K_ROB].shape[0], tb[K_TCELL].shape[0], icfg[I_WIDTH]
    offsets = hi_offsets(n, m, w)
    o_bad, o_pred, o_lplen, o_lplan = offsets[4], offsets[5], offsets[6], offsets[7]
    blen = rx[B_LEN]
    same = aux[r, o_lplen + sender] == blen
    if same:
        for j in range(blen):
            if aux[r, o_lplan + sender * w + j] != rx[B_LIST + j]:
                same = False
                break
    if same:
        return
    aux[r, o_lplen + sender] = blen
    for j in range(blen):
        aux[r, o_lplan + sender * w + j] = rx[B_LIST + j]
    predicted = aux[r, o_pred + sender]
    if predicted == NO_PREDICTION:
        return
    first = rx[B_LIST] if blen > 0 else -1
    count = max(aux[r, o_bad + sender], 0)
    aux[r, o_bad + sender] = count + 1 if first != predicted else max(0, count - 1)


@kernel(_nrt=False)
def _hi_receive(tb, r, bid):
    """``HIPC.receive`` of the delivered row (``K_RX``): whether the bundle emptied."""
    rx, ai, af, ar = tb[K_RX], tb[K_AL_I], tb[K_AL_F], tb[K_AL_R]
    k, sender, winner, stamp, blen = rx[B_LOC], rx[B_SEND], rx[B_INT], rx[B_STAMP], rx[B_LEN]
    if sender == r:
        return False
    _hi_observe(tb, r, sender)
    tb[K_AL_R][r, HR_VERSION] += drop_stale(tb, r)  # the message's bundle
    if winner >= 0 and ai[r, k, HI_REMOVED] == 0:  # not a release record
        present = ai[r, k, CL_PRES] != 0
        owner = ai[r, k, CL_WIN] if present else -1
        local_stamp = ai[r, k, CL_STAMP] if present else 0
        local_bid = af[r, k, CL_BID] if present else 0.0
        if (owner == sender and stamp >= local_stamp) or owner < 0 or outbids(bid, sender, local_bid, owner):
            _hi_set(tb, r, k, sender, bid, stamp)
    had_path = ar[r, R_PLEN] > 0
    _hi_release_suffix(tb, r, first_broken(tb, r, 0.0, False))
    return had_path and ar[r, R_PLEN] == 0


@kernel(_nrt=False)
def _hi_flush(tb, r, now):
    """``HIPC.flush``: bundle records when the signature changed, else (an empty bundle) the
    pending releases still in the table, in their order; the pending releases are cleared."""
    started = clock_ns(tb)
    if not path_announceable(tb, r):
        book(tb, r, started, False)
        return
    ai, ar, out = tb[K_AL_I], tb[K_AL_R], tb[K_SORT]
    changed = signature_changed(tb, r, True)
    plen = ar[r, R_PLEN]
    count = cb_sorted(tb, r, HI_PHAS, -1, 0, -1, HI_PORDER) if changed and plen == 0 else 0
    for k in range(ai.shape[1]):  # pending_releases.clear() (the releases to send are in out)
        ai[r, k, HI_PHAS] = 0
    book(tb, r, started, False)
    if changed and plen > 0:
        publish_path(tb, r, now)
        return
    msg = tb[K_MSG]
    msg[1] = 0
    for j in range(count):
        k = out[j]
        if ai[r, k, CL_PRES] == 0:
            continue
        msg[0] = ai[r, k, HI_PSTAMP]
        publish(tb, now, r, CAT_ALLOC, k, -1, -1, 0.0)


@kernel(_nrt=False)
def _hi_removed(tb, r, k):
    """``HIPC.on_target_removed``."""
    ai = tb[K_AL_I]
    ai[r, k, HI_REMOVED] = 1
    _hi_pop(tb, r, k)
    ai[r, k, HI_PHAS] = 0


@kernel(_nrt=False)
def _hi_recover(tb, r):
    """``HIPC.recover``: release the bundle, forget the claims but the pending releases,
    reset the tracker and mark every known peer at the bad-prediction limit."""
    _hi_release_suffix(tb, r, 0)
    ai, aux, peer, icfg = tb[K_AL_I], tb[K_AUX], tb[K_PEER], tb[K_ICFG]
    for k in range(ai.shape[1]):
        if ai[r, k, CL_PRES] != 0 and ai[r, k, HI_PHAS] == 0:
            _hi_pop(tb, r, k)
    n, m, w = tb[K_ROB].shape[0], tb[K_TCELL].shape[0], icfg[I_WIDTH]
    offsets = hi_offsets(n, m, w)
    o_bad, o_pred, o_lplen = offsets[4], offsets[5], offsets[6]
    for p in range(n):
        aux[r, o_bad + p] = -1
        aux[r, o_pred + p] = NO_PREDICTION
        aux[r, o_lplen + p] = -1
    for p in range(n):
        if p != r and peer[r, p, SEEN] >= 0:
            aux[r, o_bad + p] = BAD_PREDICTION_LIMIT


@kernel(_nrt=False)
def _hi_on_removed(tb, r, k, by_self):
    _hi_removed(tb, r, k)


@kernel(_nrt=False)
def _hi_collision(tb, r):
    """``on_collision_event``: the bundle is released."""
    _hi_release_suffix(tb, r, 0)


# -- the Python side --------------------------------------------------------------------------------
def _sizes(width: int) -> np.ndarray:
    """Every record carries the bundle (a release record an empty one)."""
    return np.array([0] + [encoded_size(HipcRecord(0, (0, 0), bundle=((0, 0),) * length))
                           for length in range(width + 1)], np.int64)


def _tables(n: int, m: int, width: int) -> tuple:
    """``K_AUX`` to ``K_HS_X``: the per-robot plan keys and prediction trackers (no key yet, no
    bad counts, predictions or plans received) and the greedy's scratch."""
    o_path, o_peers, o_valid, o_kbad, o_bad, o_pred, o_lplen, o_lplan, total = hi_offsets(n, m, width)
    aux = np.zeros((n, total), np.int64)
    aux[:, o_bad:o_pred] = -1
    aux[:, o_pred:o_lplen] = NO_PREDICTION
    aux[:, o_lplen:o_lplan] = -1
    scratch = hs_offsets(n, m, width)[4] + n
    return (aux, np.zeros(scratch, np.int64), np.zeros(m), np.zeros(n, np.int64), np.zeros(n),
            np.zeros(n, np.int64))


TEAM = TeamSpec(
    name="hipc", kind=4, mirrors=HIPC, accepts=lambda o: o["depth"] <= MAX_LIST, fresh=HIPC.is_fresh,
    fields=(HI_PORDER + 1, COMMON_F, HR_VERSION + 1), message_sizes=_sizes, plan=_hi_plan, flush=_hi_flush,
    receive=_hi_receive, removed=_hi_on_removed, recover=_hi_recover, collision=_hi_collision,
    is_release=release_by_winner, tables=_tables)
