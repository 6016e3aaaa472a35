"""``PolicyAllocator``: a learned (or any callable) policy as an allocator setting.

The allocator turns its robot's view into the fixed-size observation of
:mod:`.observation`, asks its policy for an action and returns the chosen target (or no
goal, for *wait*). The policy is named by a text reference (:func:`.policies.load_policy`),
so a setting is plain picklable data and runs in ``trial``, in campaigns (process pool
or Dask) and in the report beside the six published methods, with the same records.

It is a plugin, not one of the six: ``import mrtabench.allocators.policy`` (or list it
in a campaign's ``plugins``) registers it under the name ``policy``.

Options beyond the policy itself:

* ``message_size = K > 0``: learned communication. With each decision the policy also
  emits ``K`` numbers in ``[-1, 1]``; they travel as one :class:`LearnedMessage`
  through the bus and the active loss model like any allocator message, and a receiver
  sees the mean payload received since its last decision.
* ``protocol = NAME``: a companion allocator that runs beside the policy on the same
  robot: it receives the messages and hooks, speaks its own protocol, and its choice at
  each decision is appended to the observation (one-hot). With the ``follow`` policy the
  robot behaves exactly as the companion would (the equivalence check); a learned policy
  can imitate or override it. The companion announces its own choice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...params import Param, ParamError
from .. import Allocator, AllocatorMessage, get_allocator, register, resolve_setting
from .observation import ObservationEncoder, ObservationLayout, action_mask, observation_dict
from .policies import load_policy


def check_action(policy: str, action: int, mask: np.ndarray) -> None:
    """``ValueError`` naming the policy and the valid actions when ``mask`` forbids ``action``
    (:meth:`PolicyAllocator.plan`, and the environments' session before it changes anything)."""
    if not (0 <= action < len(mask)) or not mask[action]:
        raise ValueError(f"policy {policy!r} chose action {action}, which the mask forbids "
                         f"(valid: {np.flatnonzero(mask).tolist()})")


@dataclass(frozen=True, slots=True)
class LearnedMessage(AllocatorMessage):
    """A learned-communication payload (``cell=None``: never discarded as stale)."""

    payload: tuple[float, ...] = ()


def message_payload(message, size: int) -> tuple[float, ...]:
    """The payload a policy's ``message`` becomes on the wire: ``size`` float32 in [-1, 1]."""
    values = np.clip(np.asarray(message, dtype=np.float64).reshape(-1), -1.0, 1.0).astype(np.float32)
    if values.shape != (size,):
        raise ValueError(f"a learned message has {size} values, got {values.shape[0]}")
    return tuple(float(v) for v in values)


class PolicyAllocator(Allocator):
    """Each robot asks a policy ``obs -> action`` which target to visit next.

    Args:
        policy: policy reference (``random``, ``follow``, ``file.npz``, ``module:attr``).
        message_size: learned-message length ``K`` (0: off).
        protocol: companion allocator name (``""``: none).
    """

    name = "policy"
    objective_specific = False
    parameters = (
        Param("policy", "str", doc="policy reference: random, follow, FILE.npz or module:attr"),
        Param("message_size", "int", 0, 64, doc="learned-message length K (0: off)"),
        Param("protocol", "str", doc="companion allocator name ('' for none)"),
    )
    default_params = {"shared": {"policy": "random", "message_size": 0, "protocol": ""}}

    def __init__(self, *, policy: str = "random", message_size: int = 0, protocol: str = ""):
        self.policy = policy
        self.message_size = message_size
        self.protocol = protocol

    @classmethod
    def validate_params(cls, params):
        """The declared checks, then: the companion exists (and is not ``policy``), the policy loads."""
        params = super().validate_params(params)
        protocol = params.get("protocol", "")
        if protocol:
            if protocol == cls.name or issubclass(get_allocator(protocol), PolicyAllocator):
                raise ParamError(f"allocator {cls.name!r} parameter protocol cannot be a policy allocator itself")
        try:
            load_policy(params.get("policy", "random"))
        except ValueError as exc:
            raise ParamError(f"allocator {cls.name!r} parameter policy: {exc}") from None
        return params

    @property
    def quiet(self) -> bool:
        """Without learned messages or a companion the policy only chooses and counts
        removals (:attr:`Allocator.quiet`): the compiled shell loop can run it."""
        return not self.message_size and not self.protocol

    def use_policy(self, policy, n_targets: int | None = None) -> None:
        """Inject a callable in place of the reference (after ``setup``; the environments do).

        ``n_targets`` fixes the observation's slot count (the environments pass the
        scenario's target count, so a dynamic mission keeps one observation size).
        """
        self.decide = policy
        if n_targets is not None:
            self.encoder.expect_targets(n_targets)

    def setup(self, robot_id, n_robots, objective, rng):
        super().setup(robot_id, n_robots, objective, rng)
        self.companion = None
        if self.protocol:
            companion_rng = rng.spawn(1)[0]  # the policy's stream; the companion keeps the robot's own
            self.companion = resolve_setting(self.protocol, objective).build()
            self.companion.setup(robot_id, n_robots, objective, rng)
        else:
            companion_rng = rng
        policy = load_policy(self.policy)
        if hasattr(policy, "seeded"):
            policy = policy.seeded(companion_rng)
        self.decide = policy
        layout = getattr(policy, "layout", None)
        if isinstance(layout, ObservationLayout):
            if (layout.n_robots, layout.message_size, layout.suggestion) != (
                    n_robots, self.message_size, bool(self.protocol)):
                raise ValueError(f"policy {self.policy!r} was trained for {layout.n_robots} robots, message size "
                                 f"{layout.message_size}, suggestion {layout.suggestion}; this setting has "
                                 f"{n_robots}, {self.message_size}, {bool(self.protocol)}")
        self.encoder = ObservationEncoder(n_robots, self.message_size, bool(self.protocol),
                                          layout.n_targets if isinstance(layout, ObservationLayout) else None)
        self.goal = None
        self.choice = None  # the companion's choice at the last decision
        self.outbox: LearnedMessage | None = None
        self._pending = None  # (view, observation) of a suspended decision

    def observe(self, view):
        """The observation dict of this planning event (also the environments' observation)."""
        pending = self._pending
        if pending is not None and pending[0] is view:
            return pending[1]
        encoder = self.encoder
        encoder.note_view(view)
        suggestion = None
        if self.companion is not None:
            self.choice = self.companion.plan(view)
            suggestion = encoder.action_of(self.choice)
        obs, mask = encoder.encode_noted(view, suggestion)  # noted above
        observation = observation_dict(obs, mask, self.message_size)
        self._pending = (view, observation)
        return observation

    def plan(self, view):
        observation = self.observe(view)
        action = self.decide(observation)  # may suspend the trial (mrtabench.envs)
        self._pending = None
        encoder = self.encoder
        message = None
        if isinstance(action, dict):
            message, action = action.get("message"), action["target"]
        action = int(action)
        check_action(self.policy, action, action_mask(observation))
        if self.message_size:
            if message is None:  # a bare target index: the message is all zeros
                message = np.zeros(self.message_size)
            self.outbox = LearnedMessage(self.robot_id, None, message_payload(message, self.message_size))
        encoder.commit(view.time_s)
        self.goal = encoder.goal_of(action)
        return self.goal

    def flush(self, view):
        out = list(self.companion.flush(view)) if self.companion is not None else []
        if self.outbox is not None:
            out.append(self.outbox)
            self.outbox = None
        return out

    def receive(self, message, view):
        if isinstance(message, LearnedMessage):
            self.encoder.note_payload(message.payload if self.message_size else None)
            return False
        if self.companion is None:
            return False
        released = self.companion.receive(message, view)
        return bool(released) and self.goal is not None and self.goal == self.choice

    def on_target_added(self, cell, view):
        """A released target takes the next observation slot; the companion hears of it too."""
        self.encoder.note_added(cell)
        if self.companion is not None:
            return bool(self.companion.on_target_added(cell, view))
        return False

    def on_target_removed(self, cell, by_self, view):
        self.encoder.note_removed(cell, by_self, view)
        if self.companion is not None:
            self.companion.on_target_removed(cell, by_self, view)

    def on_collision_event(self, view):
        return bool(self.companion.on_collision_event(view)) if self.companion is not None else False

    def recover(self, view):
        if self.companion is not None:
            self.companion.recover(view)

    def current_route(self):
        return (self.goal,) if self.goal is not None else ()


def ensure_registered() -> None:
    """(Re-)register ``policy`` (idempotent; the environments call it, tests may unregister it)."""
    from .. import ALLOCATORS
    ALLOCATORS.add(PolicyAllocator.name, PolicyAllocator)


register(PolicyAllocator)

__all__ = ["LearnedMessage", "PolicyAllocator", "check_action", "ensure_registered", "message_payload"]
