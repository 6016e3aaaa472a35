"""Publishing through the loss models: :meth:`mrtabench.comms.bus.Bus.publish` over the
loop's arrays (the loss model per receiver in id order, then the delays of the kept copies).

Delivery is the loop's (:func:`.loop._deliver_due`): the bus never calls back into the loop
or into a team.
"""

from __future__ import annotations

import math

from ...jit import kernel
from .heap import draw, heap_up
from .layout import (B_CAT, B_INT, B_LEN, B_LIST, B_LOC, B_MSEQ, B_RECV, B_SEND, B_SEQ, B_STAMP, B_VAL, CAT_ALLOC,
                     CAT_INTENT, CAT_STATE, CELL, C_DELAY, C_DJIT, C_PBB, C_PDROP, C_PGG, I_G, I_MODEL, K_BUS_F,
                     K_BUS_I, K_BUS_T, K_CFG, K_ICFG, K_LINKS, K_MSG, K_RAND, K_ROB, K_RPOS, K_SCRATCH, K_SIZES,
                     K_STATE, K_THRESH, M_BERNOULLI, M_GE, M_IDEAL, R_BUS, R_CHAN, S_BSEQ, S_BSIZE, S_BYTES_AL,
                     S_DROP, S_PUB_AL, S_PUB_IN, S_PUB_ST)


@kernel(_nrt=False)
def publish(tb, now, sender, cat, loc, intent, mseq, value):
    """:meth:`Bus.publish`: the loss model per receiver in id order, then the delays of the kept copies.
    An allocator message travels as ``loc`` = the target's index, ``intent`` = the winner (PI:
    the owner), ``mseq`` = CBAA's release flag or the record's order, ``value`` = the bid, and
    its stamp and list from ``K_MSG``."""
    state, cfg, icfg, rand, rpos = tb[K_STATE], tb[K_CFG], tb[K_ICFG], tb[K_RAND], tb[K_RPOS]
    bus_t, bus_i, links, thresholds, rob = tb[K_BUS_T], tb[K_BUS_I], tb[K_LINKS], tb[K_THRESH], tb[K_ROB]
    n, g = rob.shape[0], icfg[I_G]
    if cat == CAT_STATE:
        state[S_PUB_ST] += 1
    elif cat == CAT_INTENT:
        state[S_PUB_IN] += 1
    else:
        state[S_PUB_AL] += 1
        state[S_BYTES_AL] += tb[K_SIZES][tb[K_MSG][1] + 1]
    model = icfg[I_MODEL]
    kept = tb[K_SCRATCH]
    n_kept = 0
    for r in range(n):
        if r == sender:
            continue
        keep = True
        if cat != CAT_INTENT and model != M_IDEAL:
            u = draw(rand, rpos, R_CHAN)
            if model == M_BERNOULLI:
                keep = u >= cfg[C_PDROP]
            elif model == M_GE:
                bad = links[sender, r] != 0
                stay = cfg[C_PBB] if bad else cfg[C_PGG]
                links[sender, r] = (1 if bad else 0) if u < stay else (0 if bad else 1)
                keep = not bad
            else:
                sc, rc = rob[sender, CELL], rob[r, CELL]
                dx, dy = sc // g - rc // g, sc % g - rc % g
                keep = -math.log1p(-u) >= thresholds[dx + g - 1, dy + g - 1]
        if keep:
            kept[n_kept] = r
            n_kept += 1
    if cat != CAT_INTENT:
        state[S_DROP] += (n - 1) - n_kept
    base = now + cfg[C_DELAY]
    jitter = cfg[C_DJIT]
    if state[S_BSIZE] + n_kept > bus_t.shape[0]:
        raise RuntimeError("compiled shell: the bus queue is full")
    for j in range(n_kept):
        u = draw(rand, rpos, R_BUS)
        state[S_BSEQ] += 1
        size = state[S_BSIZE]
        bus_t[size] = base + jitter * (2.0 * u - 1.0)
        bus_i[size, B_SEQ] = state[S_BSEQ]
        bus_i[size, B_RECV] = kept[j]
        bus_i[size, B_CAT] = cat
        bus_i[size, B_SEND] = sender
        bus_i[size, B_LOC] = loc
        bus_i[size, B_INT] = intent
        bus_i[size, B_MSEQ] = mseq
        tb[K_BUS_F][size, B_VAL] = value
        if cat == CAT_ALLOC:  # the stamp and the list (K_MSG)
            msg = tb[K_MSG]
            bus_i[size, B_STAMP], bus_i[size, B_LEN] = msg[0], msg[1]
            for j in range(max(msg[1], 0)):
                bus_i[size, B_LIST + j] = msg[2 + j]
        state[S_BSIZE] = size + 1
        heap_up(bus_t, bus_i, size)
