"""CBAA in the loop (Choi, Brunet & How 2009; docs/allocators_consensus.md, "CBAA").

:class:`~mrtabench.allocators.cbaa.CBAA` over arrays, statement for statement; the Python class
stays the reference (tests/integration/test_compiled_consensus.py). A cell is its target's
index. Each of the Python allocator's dicts keyed by cell is a presence field, its values and
an insertion stamp (``state[S_STAMP]`` counts them), because the order of a dict's items
decides the order of the messages: the winner table (``CB_WIN`` -1 when absent, the bid
``CB_BID``), the outbox (``CB_O*``), the last entry sent per cell (``CB_S*``, no order) and
the learned releases (``CB_L*``). The view's valid targets are ``is_valid`` in the order of
the cells (``K_ORDER``), its distance Manhattan's (the empty grid) and its speed 1 (a
homogeneous team), so a bid is ``REWARD - d`` exactly.
"""

from __future__ import annotations

import numpy as np

from ....allocators.base import EPS, REWARD
from ....allocators.cbaa import CBAA, CbaaDelta
from ....comms.encoding import encoded_size
from ....jit import kernel
from ..bus import publish
from ..clock import book, clock_ns
from ..layout import (AR_FIRST, B_INT, B_LOC, B_MSEQ, CAT_ALLOC, CELL, I_G, I_RELEASES, K_AL_F, K_AL_I, K_AL_R,
                      K_ICFG, K_MSG, K_ORDER, K_ROB, K_RX, K_SORT, K_TCELL)
from .common import cb_sorted, outbids, stamp
from .spec import TeamSpec
from ..view import is_valid, manhattan

#: Per-target int fields (``K_AL_I``).
(CB_WIN, CB_WSTAMP, CB_OHAS, CB_OWIN, CB_OREL, CB_OSTAMP, CB_SHAS, CB_SWIN, CB_SREL, CB_LHAS, CB_LWIN, CB_LREL,
 CB_LSTAMP) = range(13)
#: Per-target float fields (``K_AL_F``).
CB_BID, CB_OBID, CB_SBID, CB_LBID = range(4)
#: Per-robot field (``K_AL_R``): the task held (-1: none).
CBR_TASK = AR_FIRST



@kernel(_nrt=False)
def _cb_queue(tb, r, k, winner, bid, release):
    """``outbox[cell] = (winner, bid, release)``: a new key goes last, an existing one keeps its place."""
    ci, cf = tb[K_AL_I], tb[K_AL_F]
    if ci[r, k, CB_OHAS] == 0:
        ci[r, k, CB_OHAS] = 1
        ci[r, k, CB_OSTAMP] = stamp(tb)
    ci[r, k, CB_OWIN], ci[r, k, CB_OREL] = winner, release
    cf[r, k, CB_OBID] = bid


@kernel(_nrt=False)
def _cb_set(tb, r, k, winner, bid):
    """``CBAA._set``: the table entry, queued."""
    ci = tb[K_AL_I]
    if ci[r, k, CB_WIN] < 0:
        ci[r, k, CB_WSTAMP] = stamp(tb)
    ci[r, k, CB_WIN] = winner
    tb[K_AL_F][r, k, CB_BID] = bid
    _cb_queue(tb, r, k, winner, bid, 0)


@kernel(_nrt=False)
def _cb_clear(tb, r, k):
    """``CBAA._clear``: drop the entry, queue its release."""
    ci = tb[K_AL_I]
    winner = ci[r, k, CB_WIN]
    ci[r, k, CB_WIN] = -1
    _cb_queue(tb, r, k, winner, tb[K_AL_F][r, k, CB_BID], 1)


@kernel(_nrt=False)
def _cb_clear_held(tb, r, winner, skip):
    """``for cell in [c for c, w in winner.items() if w == winner and c != skip]: _clear(cell)``."""
    out = tb[K_SORT]
    for j in range(cb_sorted(tb, r, 0, CB_WIN, winner, skip, CB_WSTAMP)):
        _cb_clear(tb, r, out[j])


@kernel(_nrt=False)
def _cb_plan(tb, r, now):
    """``CBAA.plan``: keep the task while valid and won, else the best claimable valid cell (-1: none)."""
    ci, cf, cr, out = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_SORT]
    for j in range(cb_sorted(tb, r, CB_LHAS, -1, 0, -1, CB_LSTAMP)):  # outbox.update(learned)
        k = out[j]
        _cb_queue(tb, r, k, ci[r, k, CB_LWIN], cf[r, k, CB_LBID], ci[r, k, CB_LREL])
        ci[r, k, CB_LHAS] = 0
    task = cr[r, CBR_TASK]
    if task >= 0:
        if is_valid(tb, r, task, now) and ci[r, task, CB_WIN] == r:
            return task
        if ci[r, task, CB_WIN] == r:
            _cb_clear(tb, r, task)
        cr[r, CBR_TASK] = -1
    order, tcell, g = tb[K_ORDER], tb[K_TCELL], tb[K_ICFG][I_G]
    cell = tb[K_ROB][r, CELL]
    best, best_bid = -1, 0.0
    for j in range(order.shape[0]):  # the valid targets by cell: ties go to the smaller cell
        k = order[j]
        if not is_valid(tb, r, k, now):
            continue
        bid = REWARD - float(manhattan(cell, tcell[k], g))
        owner = ci[r, k, CB_WIN]
        claimable = owner < 0 or owner == r or outbids(bid, r, cf[r, k, CB_BID], owner)
        if claimable and (best < 0 or bid > best_bid + EPS):
            best, best_bid = k, bid
    _cb_clear_held(tb, r, r, best)
    if best >= 0:
        _cb_set(tb, r, best, r, best_bid)
        cr[r, CBR_TASK] = best
    return best


@kernel(_nrt=False)
def _cb_flush(tb, r, now):
    """``CBAA.flush`` and the shell's publication of its messages, in the outbox's order."""
    started = clock_ns(tb)
    ci, cf, out = tb[K_AL_I], tb[K_AL_F], tb[K_SORT]
    task = tb[K_AL_R][r, CBR_TASK]
    if task >= 0 and ci[r, task, CB_WIN] == r:
        bid = REWARD - float(manhattan(tb[K_ROB][r, CELL], tb[K_TCELL][task], tb[K_ICFG][I_G]))
        if abs(bid - cf[r, task, CB_BID]) > EPS:
            _cb_set(tb, r, task, r, bid)
    count = cb_sorted(tb, r, CB_OHAS, -1, 0, -1, CB_OSTAMP)
    sent = 0
    for j in range(count):
        k = out[j]
        winner, bid, release = ci[r, k, CB_OWIN], cf[r, k, CB_OBID], ci[r, k, CB_OREL]
        ci[r, k, CB_OHAS] = 0
        if (ci[r, k, CB_SHAS] != 0 and ci[r, k, CB_SWIN] == winner and cf[r, k, CB_SBID] == bid
                and ci[r, k, CB_SREL] == release):
            continue  # the entry last sent for the cell
        ci[r, k, CB_SHAS], ci[r, k, CB_SWIN], ci[r, k, CB_SREL] = 1, winner, release
        cf[r, k, CB_SBID] = bid
        out[sent] = k  # the messages, in order (sent <= j: the list is read ahead of the writes)
        sent += 1
    book(tb, r, started, False)
    msg = tb[K_MSG]
    msg[0], msg[1] = 0, -1  # no stamp, no list
    for j in range(sent):  # the shell publishes the returned messages (not allocator time)
        k = out[j]
        publish(tb, now, r, CAT_ALLOC, k, ci[r, k, CB_SWIN], ci[r, k, CB_SREL], cf[r, k, CB_SBID])


@kernel(_nrt=False)
def _cb_receive(tb, r, k, sender_winner, bid, release):
    """``CBAA.receive`` of the entry ``(cell k, sender_winner, bid, release)``: whether the task was lost."""
    ci, cf, cr = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R]
    if sender_winner == r or sender_winner < 0:
        return False  # this robot is the authority on its own claims
    if release != 0:
        if ci[r, k, CB_WIN] == sender_winner and cf[r, k, CB_BID] <= bid + EPS:
            _cb_clear(tb, r, k)
        return False
    _cb_clear_held(tb, r, sender_winner, k)
    owner = ci[r, k, CB_WIN]
    if owner == sender_winner:
        if abs(cf[r, k, CB_BID] - bid) > EPS:
            _cb_set(tb, r, k, sender_winner, bid)
        return False
    if owner >= 0 and not outbids(bid, sender_winner, cf[r, k, CB_BID], owner):
        return False
    lost = owner == r and k == cr[r, CBR_TASK]
    _cb_set(tb, r, k, sender_winner, bid)
    if lost:
        cr[r, CBR_TASK] = -1
    return lost


@kernel(_nrt=False)
def _cb_removed(tb, r, k, by_self):
    """``CBAA.on_target_removed``: drop the entry; with completion releases, release it (now
    or after the next call) and keep a queued release queued (it moves to the end)."""
    ci, cf, cr = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R]
    winner, bid = ci[r, k, CB_WIN], cf[r, k, CB_BID]
    ci[r, k, CB_WIN] = -1
    queued, queued_release = ci[r, k, CB_OHAS] != 0, ci[r, k, CB_OREL] != 0
    ci[r, k, CB_OHAS] = 0
    releases = tb[K_ICFG][I_RELEASES] != 0
    if releases and queued and queued_release:
        _cb_queue(tb, r, k, ci[r, k, CB_OWIN], cf[r, k, CB_OBID], 1)
    if releases and winner >= 0:
        if by_self:
            _cb_queue(tb, r, k, winner, bid, 1)
        else:
            if ci[r, k, CB_LHAS] == 0:
                ci[r, k, CB_LHAS] = 1
                ci[r, k, CB_LSTAMP] = stamp(tb)
            ci[r, k, CB_LWIN], ci[r, k, CB_LREL] = winner, 1
            cf[r, k, CB_LBID] = bid
    if cr[r, CBR_TASK] == k:
        cr[r, CBR_TASK] = -1


@kernel(_nrt=False)
def _cb_recover(tb, r):
    """``CBAA.recover``: release the own claims, forget the table and the task."""
    _cb_clear_held(tb, r, r, -1)
    ci = tb[K_AL_I]
    for k in range(ci.shape[1]):
        ci[r, k, CB_WIN] = -1
    tb[K_AL_R][r, CBR_TASK] = -1


@kernel(_nrt=False)
def _cb_on_message(tb, r, bid):
    """``receive`` of the delivered row: ``loc`` is the cell's target index, ``intent`` the
    winner, ``mseq`` a release."""
    rx = tb[K_RX]
    return _cb_receive(tb, r, rx[B_LOC], rx[B_INT], bid, rx[B_MSEQ])


@kernel(_nrt=False, inline="always")
def _cb_is_release(loc, intent, mseq):
    return mseq != 0


# -- the Python side --------------------------------------------------------------------------------
def _sizes(width: int) -> np.ndarray:
    return np.array([encoded_size(CbaaDelta(0, (0, 0)))], np.int64)


def _init(al_i: np.ndarray, al_f: np.ndarray, al_r: np.ndarray) -> None:
    al_i[:, :, CB_WIN] = -1
    al_r[:, CBR_TASK] = -1


TEAM = TeamSpec(
    name="cbaa", kind=1, mirrors=CBAA, accepts=lambda options: True, fresh=CBAA.is_fresh,
    fields=(CB_LSTAMP + 1, CB_LBID + 1, CBR_TASK + 1), message_sizes=_sizes, plan=_cb_plan, flush=_cb_flush,
    receive=_cb_on_message, removed=_cb_removed, recover=_cb_recover, is_release=_cb_is_release, init=_init)
