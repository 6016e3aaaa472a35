"""The policy observation computed straight from the compiled shell's tables.

When a session runs on the compiled event loop (:mod:`mrtabench.sim.compiled`), the Python
way to an observation is: build the robot's :class:`~mrtabench.allocators.base.RobotView`
from the tables, replay every logged removal to ``PolicyAllocator.on_target_removed``
with its own view, and let :class:`~mrtabench.allocators.policy.observation.ObservationEncoder`
walk the views. That glue was ~40 % of a decision of the PettingZoo environment (py-spy,
nominal scenarios) against ~20 % for the event loop itself. :class:`CompiledObserver`
keeps the encoder's state (peer sightings and their times, removals since the last
decision, the last decision's time) in arrays and computes the same vector and mask in
one compiled call per decision, and one per batch of logged removals.

It reproduces :meth:`ObservationEncoder.encode` exactly for what the compiled loop runs
(a static mission on the empty grid, no learned messages, no companion): the slots are
the mission's targets in ``(x, y)`` order, distances are Manhattan, every value is
computed in float64 in the encoder's operation order and rounded once to float32.
``ObservationEncoder`` stays the reference: ``tests/integration/test_compiled_core.py``
compares every decision's observation bytes with the Python shell's.
"""

from __future__ import annotations

import numpy as np

from ...allocators.policy.observation import (AGE_CLIP_S, OWN_FEATURES, PEER_FEATURES, TARGET_FEATURES,
                                             ObservationLayout, observation_dict)
from ...jit import kernel
from . import layout as core
from .driver import CompiledShell
from .layout import ACTIVE, CELL, F_NOW, HASQ, HEAD, LOG_PEERS, SEEN

# Columns of the encoder's per-robot integer state: the sighted peer cells (flat, -1 for
# never seen), then the removals since the last decision by the robot itself and by peers.
_OWN = 0  # offset after the n peer cells
_PEERS = 1


@kernel
def _note(enc_i, enc_f, rid, now, seen):
    """``ObservationEncoder.note_view``'s sightings: a peer whose perceived cell changed
    (or is seen for the first time) is stamped with ``now``; unknown cells change nothing."""
    for p in range(seen.shape[0]):
        c = seen[p]
        if c >= 0 and enc_i[rid, p] != c:
            enc_i[rid, p] = c
            enc_f[rid, p] = now


@kernel
def note_removals(log_i, log_f, count, enc_i, enc_f):
    """``PolicyAllocator.on_target_removed`` for each logged removal, in order: count it
    (own or peer's) and note the sightings of the removal's view."""
    n = enc_i.shape[0]
    for i in range(count):
        rid = log_i[i, 0]
        if log_i[i, 2]:
            enc_i[rid, n + _OWN] += 1
        else:
            enc_i[rid, n + _PEERS] += 1
        _note(enc_i, enc_f, rid, log_f[i, 0], log_i[i, LOG_PEERS:LOG_PEERS + n])


@kernel
def encode(rob, peer, rt, quntil, fstate, rid, g, targets, enc_i, enc_f, out, mask):
    """Note the decision view's sightings, then write ``ObservationEncoder.encode_noted``'s
    vector into ``out`` (zeros, float32) and its mask into ``mask`` (zeros, int8).

    ``fstate``: the loop's float scalars (the clock); ``targets``: per target index of
    the tables, its flat cell and its slot.
    """
    now = fstate[F_NOW]
    n, m = rob.shape[0], rt.shape[1]
    _note(enc_i, enc_f, rid, now, peer[rid, :, SEEN])
    s = float(max(g - 1, 1))
    two_s = 2.0 * s
    here = rob[rid, CELL]
    x, y = here // g, here % g
    out[0] = x / s
    out[1] = y / s
    out[2 + rob[rid, HEAD]] = 1.0
    mask[0] = 1
    quarantines = rob[rid, HASQ] != 0
    active = 0
    for k in range(m):
        if rt[rid, k, ACTIVE] == 0:
            continue
        active += 1
        cell, slot = targets[k, 0], targets[k, 1]
        at = OWN_FEATURES + TARGET_FEATURES * slot
        tx, ty = cell // g, cell % g
        if not (quarantines and quntil[rid, k] > now):
            out[at] = 1.0
            mask[slot + 1] = 1
        out[at + 1] = 1.0
        out[at + 2] = tx / s
        out[at + 3] = ty / s
        out[at + 4] = (abs(x - tx) + abs(y - ty)) / two_s
    at = OWN_FEATURES + TARGET_FEATURES * m
    for offset in range(1, n):
        p = (rid + offset) % n
        c = enc_i[rid, p]
        if c >= 0:
            px, py = c // g, c % g
            out[at] = 1.0
            out[at + 1] = px / s
            out[at + 2] = py / s
            out[at + 3] = (abs(x - px) + abs(y - py)) / two_s
            out[at + 4] = min(now - enc_f[rid, p], AGE_CLIP_S) / AGE_CLIP_S
        at += PEER_FEATURES
    out[at] = enc_i[rid, n + _PEERS] / m
    out[at + 1] = enc_i[rid, n + _OWN] / m
    out[at + 2] = 0.0  # messages: none without learned communication
    out[at + 3] = min(now - enc_f[rid, n], AGE_CLIP_S) / AGE_CLIP_S
    out[at + 4] = active / m


class CompiledObserver:
    """Every robot's observation encoder for a session on :class:`~mrtabench.sim.CompiledShell`.

    It takes the shell's removal log in place of the allocators' hooks (so the session
    must not ask the robots' ``PolicyAllocator`` objects, whose encoders then see
    nothing) and gives the deciding robot's observation dict (:meth:`observe`), the
    table index of an action's target (:meth:`target_index`) and the decision's close
    (:meth:`commit`), as ``PolicyAllocator.observe`` / ``plan`` and
    ``ObservationEncoder.commit`` do.
    """

    def __init__(self, shell: CompiledShell, layout: ObservationLayout):
        if layout.message_size or layout.suggestion:
            raise ValueError("the compiled observer encodes neither learned messages nor a companion's choice")
        targets = shell.cells_of
        if layout.n_targets != len(targets):
            raise ValueError(f"the layout has {layout.n_targets} target slots, the mission {len(targets)} targets")
        self.shell, self.layout = shell, layout
        n, g = shell.n, shell.g
        slot_of = {cell: k for k, cell in enumerate(sorted(targets))}
        self._targets = np.array([(x * g + y, slot_of[(x, y)]) for x, y in targets], np.int64)
        self._index_of_action = [-1] + [targets.index(cell) for cell in sorted(targets)]
        self._enc_i = np.full((n, n + 2), -1, np.int64)
        self._enc_i[:, n:] = 0
        self._enc_f = np.zeros((n, n + 1))  # sighting times, then the last decision's time
        self._tables = t = shell.tables  # the arrays live as long as the shell: bound once
        self._rob, self._peer, self._rt, self._quntil, self._fstate = (
            t[core.K_ROB], t[core.K_PEER], t[core.K_RT], t[core.K_QUNTIL], t[core.K_FSTATE])
        self._n, self._g, self._size, self._n_actions = n, g, layout.size, layout.n_actions
        shell.removals = self.note_removals

    def note_removals(self) -> None:
        """Consume the shell's removal log (:attr:`CompiledShell.removals`)."""
        tables = self._tables
        state = tables[core.K_STATE]
        count = int(state[core.S_LOGN])
        if count:
            note_removals(tables[core.K_LOG_I], tables[core.K_LOG_F], count, self._enc_i, self._enc_f)
            state[core.S_LOGN] = 0

    def observe(self, rid: int) -> dict:
        """The paused robot's observation dict (``observation``, ``action_mask``)."""
        out = np.zeros(self._size, np.float32)
        mask = np.zeros(self._n_actions, np.int8)
        encode(self._rob, self._peer, self._rt, self._quntil, self._fstate, rid, self._g, self._targets,
               self._enc_i, self._enc_f, out, mask)
        return observation_dict(out, mask)

    def target_index(self, action: int) -> int:
        """The tables' index of the target an action names (-1: wait)."""
        return self._index_of_action[action]

    def commit(self, rid: int, time_s: float) -> None:
        """The robot decided: its next observation counts what arrives from now on."""
        n, enc_i = self._n, self._enc_i
        self._enc_f[rid, n] = time_s
        enc_i[rid, n + _OWN] = enc_i[rid, n + _PEERS] = 0
