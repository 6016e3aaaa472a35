"""The fixed-size observation a learned policy sees at a planning event.

One layout serves the learning environments (:mod:`mrtabench.envs`) and
:class:`~mrtabench.allocators.policy.PolicyAllocator`, so a policy trained in one runs
unchanged in the other. Everything is computed from the robot's own
:class:`~mrtabench.allocators.base.RobotView` and the hooks the shell calls on its
allocator: never from the world. The layout is documented in ``docs/learning.md``.

Action indices: ``0`` is *wait* (no goal: the robot idles 0.5 s and decides again),
``k >= 1`` is the target in slot ``k - 1``. Slots are given in order of first sight:
the targets of the first view plus every target removed before it (``on_target_removed``
reports those), in ``(x, y)`` order, then each target released later (dynamic
missions, ``on_target_added``) in the next free slot. In a static mission every target
is in the first view, so the slots are the mission's targets in ``(x, y)`` order.

The slot count ``M`` is fixed when it is known: a trained policy declares it (its
layout) and the environments pass the scenario's target count, so a dynamic or
capability-restricted mission fills its slots as targets appear and a released target
beyond ``M`` is an error. A policy without a declared count (``random``, ``follow``,
a bare callable) gets ``M`` = the first view's count, grown by one for each later
release; only such policies see the vector lengthen.

Distances are the trial's path distances (``view.distance``: Manhattan on the empty
grid, shortest paths on a map), scaled by ``2 (g - 1)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...geometry import Cell

#: Ages and intervals are clipped at this many seconds before scaling to [0, 1].
AGE_CLIP_S = 60.0
#: Message counts are scaled by (team size - 1) and clipped at this many per peer.
MESSAGES_CLIP = 4.0
OWN_FEATURES = 6  # x, y, heading one-hot (N, E, S, W)
TARGET_FEATURES = 5  # valid, active, x, y, path distance from the robot
PEER_FEATURES = 5  # known, x, y, path distance from the robot, age
SUMMARY_FEATURES = 5  # peer removals, own removals, messages, time since decision, active share


@dataclass(frozen=True)
class ObservationLayout:
    """Sizes and offsets of the flat observation vector.

    Attributes:
        n_robots: team size ``N``.
        n_targets: mission size ``M`` (the action space is ``M + 1``).
        message_size: learned-message length ``K`` (0: learned communication off).
        suggestion: append the companion protocol's choice as a one-hot over actions.
    """

    n_robots: int
    n_targets: int
    message_size: int = 0
    suggestion: bool = False

    @property
    def n_actions(self) -> int:
        return self.n_targets + 1

    @property
    def targets_at(self) -> int:
        return OWN_FEATURES

    @property
    def peers_at(self) -> int:
        return self.targets_at + TARGET_FEATURES * self.n_targets

    @property
    def summary_at(self) -> int:
        return self.peers_at + PEER_FEATURES * (self.n_robots - 1)

    @property
    def payload_at(self) -> int:
        return self.summary_at + SUMMARY_FEATURES

    @property
    def suggestion_at(self) -> int:
        return self.payload_at + self.message_size

    @property
    def size(self) -> int:
        return self.suggestion_at + (self.n_actions if self.suggestion else 0)

    def targets(self, obs: np.ndarray) -> np.ndarray:
        """``(M, 5)`` view: valid, active, x, y, distance per mission target."""
        return obs[self.targets_at:self.peers_at].reshape(self.n_targets, TARGET_FEATURES)

    def peers(self, obs: np.ndarray) -> np.ndarray:
        """``(N-1, 5)`` view: known, x, y, distance, age per peer (next id first, cyclic)."""
        return obs[self.peers_at:self.summary_at].reshape(self.n_robots - 1, PEER_FEATURES)

    def summary(self, obs: np.ndarray) -> np.ndarray:
        return obs[self.summary_at:self.payload_at]

    def payload(self, obs: np.ndarray) -> np.ndarray:
        """Mean learned-message payload received since the last decision (``K`` values)."""
        return obs[self.payload_at:self.suggestion_at]

    def suggested(self, obs: np.ndarray) -> np.ndarray:
        return obs[self.suggestion_at:self.size]


def observation_dict(observation: np.ndarray, mask: np.ndarray, message_size: int = 0) -> dict:
    """The dict an agent receives. With learned messages the action is a dict
    ``{target, message}`` and the mask is named ``target_mask`` (the environments put a
    ``{target, message}`` mask in ``info["action_mask"]``, PettingZoo's place for it)."""
    return {"observation": observation, "target_mask" if message_size else "action_mask": mask}


def action_mask(obs: dict) -> np.ndarray:
    """The target mask of an observation dict, whichever its mode."""
    mask = obs.get("action_mask")
    return obs["target_mask"] if mask is None else mask


class ObservationEncoder:
    """One robot's encoder: its mission slots, peer ages and inbox since the last decision.

    The encoder is driven by the allocator's hooks (:meth:`note_view`,
    :meth:`note_removed`, :meth:`note_payload`); :meth:`encode` reads that state without
    changing it, and :meth:`commit` closes a decision (empties the inbox), so encoding
    the same planning event twice (a suspended and resumed event) gives the same vector.
    """

    def __init__(self, n_robots: int, message_size: int = 0, suggestion: bool = False,
                 n_targets: int | None = None):
        self._shape = (n_robots, message_size, suggestion, n_targets)
        self.layout: ObservationLayout | None = None
        self.mission: tuple[Cell, ...] | None = None
        self.slot: dict[Cell, int] = {}
        self._removed_early: list[Cell] = []
        self._peer_seen: dict[int, tuple[Cell, float]] = {}
        self.last_decision_s = 0.0
        self.peer_removals = 0
        self.own_removals = 0
        self.messages = 0
        self.payload_sum = np.zeros(message_size)
        self._plan: _EncodingPlan | None = None

    def expect_targets(self, n_targets: int) -> None:
        """Fix the slot count before the first view (the environments: the scenario's count)."""
        if self.mission is not None:
            raise RuntimeError("the slot count is fixed before the first view")
        self._shape = self._shape[:3] + (n_targets,)

    def note_view(self, view) -> None:
        """Learn the mission targets (first view, later releases) and refresh the peer sighting times."""
        if self.mission is None:
            cells = sorted(set(view.active_targets) | set(self._removed_early))
            n_robots, message_size, suggestion, n_targets = self._shape
            if n_targets is not None and len(cells) > n_targets:
                raise ValueError(f"the policy was built for {n_targets} targets, the mission has {len(cells)}")
            self.mission = tuple(cells)
            self.slot = {cell: k for k, cell in enumerate(self.mission)}
            self.layout = ObservationLayout(n_robots, len(cells) if n_targets is None else n_targets,
                                            message_size, suggestion)
        else:
            slot = self.slot
            for cell in view.active_targets:
                if cell not in slot:  # released (the shell calls on_target_added; this is the backstop)
                    self.note_added(cell)
        seen = self._peer_seen
        for peer, cell in view.peer_positions.items():
            old = seen.get(peer)
            if old is None or old[0] != cell:
                seen[peer] = (cell, view.time_s)

    def note_added(self, cell: Cell) -> None:
        """A target released after the first view takes the next free slot."""
        if self.mission is None or cell in self.slot:
            return
        n_robots, message_size, suggestion, n_targets = self._shape
        k = len(self.mission)
        if n_targets is not None and k >= n_targets:
            raise ValueError(f"the policy was built for {n_targets} targets, the mission released a "
                             f"{k + 1}-th at {cell}")
        self.mission = self.mission + (cell,)
        self.slot[cell] = k
        if n_targets is None:
            self.layout = ObservationLayout(n_robots, k + 1, message_size, suggestion)

    def note_removed(self, cell: Cell, by_self: bool, view) -> None:
        if self.mission is None:
            self._removed_early.append(cell)
        self.note_view(view)
        if by_self:
            self.own_removals += 1
        else:
            self.peer_removals += 1

    def note_payload(self, payload) -> None:
        self.messages += 1
        if len(self.payload_sum) and payload is not None:
            self.payload_sum += payload

    def commit(self, time_s: float) -> None:
        """A decision was taken: the next observation summarises what arrives from now on."""
        self.last_decision_s = time_s
        self.peer_removals = self.own_removals = self.messages = 0
        if self.payload_sum.size:  # an empty array's slice assignment still costs ~0.5 us
            self.payload_sum.fill(0.0)

    def encode(self, view, suggestion: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The observation vector (float32) and action mask (int8) of ``view``."""
        self.note_view(view)
        return self.encode_noted(view, suggestion)

    def encode_noted(self, view, suggestion: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`encode` of a view :meth:`note_view` has already seen.

        :class:`~mrtabench.allocators.policy.PolicyAllocator` notes the view before asking
        its companion (whose choice needs the slots), and noting the same view twice
        changes nothing, so it encodes without noting again.

        The same values as :func:`encode_reference` (the readable version, tested equal
        on every decision of real episodes), computed with less per-decision work: the
        layout's offsets and each target's slot offset and scaled coordinates are kept in
        an :class:`_EncodingPlan` (they change only when a slot is added), and the list
        becomes float32 through ``np.fromiter`` (half the time of ``np.array``, the same
        double-to-float rounding).
        """
        plan = self._plan
        if plan is None or plan.layout is not self.layout or plan.grid_size != view.grid_size:
            plan = self._plan = _EncodingPlan(self.layout, view.grid_size)
        n, m, s, two_s = plan.n_robots, plan.n_targets, plan.scale, plan.two_scale
        x, y = here = view.cell
        out = [0.0] * plan.size
        out[0], out[1] = x / s, y / s
        out[2 + view.heading] = 1.0
        mask = [1] + [0] * m
        targets = plan.targets
        slot = self.slot
        valid = set(view.valid_targets)
        distance = view.distance
        active = view.active_targets
        for cell in active:
            entry = targets.get(cell)
            if entry is None:
                entry = plan.add_target(cell, slot[cell])
            action, at, tx, ty = entry
            if cell in valid:
                out[at] = 1.0
                mask[action] = 1
            out[at + 1] = 1.0
            out[at + 2] = tx
            out[at + 3] = ty
            out[at + 4] = distance(here, cell) / two_s
        now = view.time_s
        at = plan.peers_at
        seen = self._peer_seen
        robot_id = view.robot_id
        for offset in range(1, n):
            known = seen.get((robot_id + offset) % n)
            if known is not None:
                peer_cell, since = known
                px, py = peer_cell
                out[at] = 1.0
                out[at + 1] = px / s
                out[at + 2] = py / s
                out[at + 3] = distance(here, peer_cell) / two_s
                out[at + 4] = min(now - since, AGE_CLIP_S) / AGE_CLIP_S
            at += PEER_FEATURES
        out[at] = self.peer_removals / m
        out[at + 1] = self.own_removals / m
        out[at + 2] = min(self.messages / plan.peers, MESSAGES_CLIP) / MESSAGES_CLIP
        out[at + 3] = min(now - self.last_decision_s, AGE_CLIP_S) / AGE_CLIP_S
        out[at + 4] = len(active) / m
        obs = np.fromiter(out, np.float32, plan.size)
        layout = plan.layout
        if layout.message_size and self.messages:
            obs[layout.payload_at:layout.suggestion_at] = self.payload_sum / self.messages
        if layout.suggestion and suggestion is not None:
            obs[layout.suggestion_at + suggestion] = 1.0
        return obs, np.fromiter(mask, np.int8, m + 1)

    def action_of(self, goal: Cell | None) -> int:
        """The action index that means ``goal`` (``None``: wait)."""
        return 0 if goal is None else self.slot[goal] + 1

    def goal_of(self, action: int) -> Cell | None:
        return None if action == 0 else self.mission[action - 1]


class _EncodingPlan:
    """What :meth:`ObservationEncoder.encode_noted` reuses from one decision to the next:
    the layout's sizes and offsets, the grid scale, and per mission target its action
    index, its slot's offset and its scaled coordinates (a target never changes slot).
    Rebuilt when the layout changes (a growing mission) or the grid does."""

    __slots__ = ("layout", "grid_size", "n_robots", "n_targets", "size", "peers_at", "peers", "scale",
                 "two_scale", "targets")

    def __init__(self, layout: ObservationLayout, grid_size: int):
        self.layout = layout
        self.grid_size = grid_size
        self.n_robots, self.n_targets = layout.n_robots, layout.n_targets
        self.size, self.peers_at = layout.size, layout.peers_at
        self.peers = max(layout.n_robots - 1, 1)
        self.scale = float(max(grid_size - 1, 1))
        self.two_scale = 2.0 * self.scale
        self.targets: dict[Cell, tuple[int, int, float, float]] = {}

    def add_target(self, cell: Cell, slot: int) -> tuple[int, int, float, float]:
        tx, ty = cell
        entry = (slot + 1, OWN_FEATURES + TARGET_FEATURES * slot, tx / self.scale, ty / self.scale)
        self.targets[cell] = entry
        return entry


def encode_reference(encoder: ObservationEncoder, view,
                     suggestion: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`ObservationEncoder.encode` as first written: one readable pass over the
    layout. The encoder's fast path must give exactly these arrays (tests compare them
    on every decision of real episodes)."""
    encoder.note_view(view)
    layout = encoder.layout
    n, m = layout.n_robots, layout.n_targets
    s = float(max(view.grid_size - 1, 1))
    two_s = 2.0 * s
    x, y = view.cell
    out = [0.0] * layout.size
    out[0], out[1] = x / s, y / s
    out[2 + view.heading] = 1.0
    mask = [1] + [0] * m
    slot = encoder.slot
    valid = set(view.valid_targets)
    base = OWN_FEATURES
    here = view.cell
    distance = view.distance
    for cell in view.active_targets:
        k = slot[cell]
        at = base + TARGET_FEATURES * k
        tx, ty = cell
        if cell in valid:
            out[at] = 1.0
            mask[k + 1] = 1
        out[at + 1] = 1.0
        out[at + 2] = tx / s
        out[at + 3] = ty / s
        out[at + 4] = distance(here, cell) / two_s
    now = view.time_s
    at = layout.peers_at
    seen = encoder._peer_seen
    for offset in range(1, n):
        peer = (view.robot_id + offset) % n
        known = seen.get(peer)
        if known is not None:
            (px, py), since = known
            out[at] = 1.0
            out[at + 1] = px / s
            out[at + 2] = py / s
            out[at + 3] = distance(here, (px, py)) / two_s
            out[at + 4] = min(now - since, AGE_CLIP_S) / AGE_CLIP_S
        at += PEER_FEATURES
    peers = max(n - 1, 1)
    out[at] = encoder.peer_removals / m
    out[at + 1] = encoder.own_removals / m
    out[at + 2] = min(encoder.messages / peers, MESSAGES_CLIP) / MESSAGES_CLIP
    out[at + 3] = min(now - encoder.last_decision_s, AGE_CLIP_S) / AGE_CLIP_S
    out[at + 4] = len(view.active_targets) / m
    obs = np.array(out, dtype=np.float32)
    if layout.message_size and encoder.messages:
        obs[layout.payload_at:layout.suggestion_at] = encoder.payload_sum / encoder.messages
    if layout.suggestion and suggestion is not None:
        obs[layout.suggestion_at + suggestion] = 1.0
    return obs, np.array(mask, dtype=np.int8)
