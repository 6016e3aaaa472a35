"""One episode of the real robot shell, stepped decision by decision.

Every robot runs a :class:`~mrtabench.allocators.policy.PolicyAllocator` whose policy
is this session's driver: when the robot reaches a planning event and the driver has
no queued action, the driver stores the observation and raises
:class:`~mrtabench.sim.shell.DecisionPending`; the shell suspends the event, and
:meth:`AllocationSession.decide` queues the action and resumes it. Scenario, bus, loss
model, RNG streams and record are exactly those of ``run_trial`` for the same
:class:`~mrtabench.sim.engine.TrialSpec`, so an episode is a trial. No Gymnasium or
PettingZoo import here: the two environment classes are thin faces on this.
"""

from __future__ import annotations

from ..allocators import resolve_setting
from ..allocators.policy import ensure_registered
from ..metrics.record import TrialResult
from ..scenarios import Scenario
from ..sim.config import ShellConfig
from ..sim.engine import TrialSpec, build_simulation, trial_result
from ..sim.shell import DecisionPending


class _Driver:
    """The injected policy: answer with the queued action, else suspend the event."""

    __slots__ = ("action", "observation")

    def __init__(self):
        self.action = None
        self.observation = None

    def __call__(self, observation):
        action = self.action
        if action is None:
            self.observation = observation
            raise DecisionPending
        self.action = None
        return action


class AllocationSession:
    """A trial driven from outside, one decision at a time.

    Args:
        scenario: the layout (its seed is the simulator seed, as in a campaign).
        channel: ``MODEL[:LEVEL]`` loss model text.
        message_size, protocol: :class:`PolicyAllocator` options (learned messages,
            companion allocator).
        shell: shell constants (event caps included).
        objective: route objective passed to a companion protocol.
    """

    def __init__(self, scenario: Scenario, channel: str = "ideal", message_size: int = 0, protocol: str = "",
                 shell: ShellConfig = ShellConfig(), objective: str = "minmax"):
        ensure_registered()
        setting = resolve_setting("policy", objective, policy="external", message_size=message_size,
                                  protocol=protocol)
        self.spec = TrialSpec(scenario, setting, channel, campaign="env", shell=shell)
        self.sim = build_simulation(self.spec)
        self.driver = _Driver()
        for allocator in self.sim.allocators:
            allocator.use_policy(self.driver, scenario.n_targets)
        self.decisions = 0
        self.sim.start()
        self.robot: int | None = None  # the robot that must decide now
        self._advance()

    @property
    def done(self) -> bool:
        return self.sim.termination is not None

    @property
    def observation(self) -> dict:
        """The deciding robot's observation dict (``observation``, ``action_mask``)."""
        return self.driver.observation

    def _advance(self) -> None:
        self.driver.observation = None
        termination = self.sim.advance()
        self.robot = None if termination is not None else self.sim.paused

    def decide(self, action) -> None:
        """Apply the deciding robot's action and run to the next decision or the end."""
        if self.robot is None:
            raise RuntimeError("the episode has ended")
        self.driver.action = action
        self.decisions += 1
        self._advance()

    def record(self) -> TrialResult:
        """The episode's trial record (the same columns ``run_trial`` writes)."""
        return trial_result(self.spec, self.sim)
