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
from ..allocators.policy import check_action, ensure_registered
from ..allocators.policy.observation import ObservationLayout, action_mask
from ..metrics.record import TrialResult
from ..scenarios import Scenario
from ..sim import compiled as compiled_core
from ..sim.compiled.observation import CompiledObserver
from ..sim.config import ShellConfig
from ..sim.engine import TrialSpec, build_simulation, trial_result
from ..sim.shell import DecisionPending
from ..twins import COMPILED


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
        compiled: run the shell's event loop compiled (:mod:`mrtabench.sim.compiled`) when it
            reproduces the trial exactly: no learned messages, no companion, and a trial
            :func:`~mrtabench.sim.compiled.supports` (static, homogeneous, the empty grid).
            The observations then come from the loop's tables
            (:class:`~mrtabench.sim.compiled.observation.CompiledObserver`) instead of the robots'
            ``PolicyAllocator`` encoders. ``False``: always the Python shell and the
            allocators (the reference; same observations, same records).
    """

    def __init__(self, scenario: Scenario, channel: str = "ideal", message_size: int = 0, protocol: str = "",
                 shell: ShellConfig = ShellConfig(), objective: str = "minmax", compiled: bool = True):
        ensure_registered()
        setting = resolve_setting("policy", objective, policy="external", message_size=message_size,
                                  protocol=protocol)
        self.spec = TrialSpec(scenario, setting, channel, campaign="env", shell=shell)
        self.sim = build_simulation(self.spec)
        self.driver = _Driver()
        for allocator in self.sim.allocators:
            allocator.use_policy(self.driver, scenario.n_targets)
        self.decisions = 0
        self.robot: int | None = None  # the robot that must decide now
        # Between decisions a policy without messages or companion does nothing but note
        # removals (PolicyAllocator.quiet): the compiled loop can run the shell, and its
        # tables give the observations.
        self._observation = None
        if compiled and compiled_core.supports(self.sim, self.spec):
            self.core = compiled_core.CompiledShell(self.sim, start=True)
            self.observer = CompiledObserver(self.core, ObservationLayout(scenario.n_robots, scenario.n_targets))
            self._ask(self.core.advance())
        else:
            self.core = self.observer = None
            self.sim.start()
            self._advance()

    @property
    def done(self) -> bool:
        return self.sim.termination is not None

    @property
    def observation(self) -> dict:
        """The deciding robot's observation dict (``observation``, ``action_mask``)."""
        return self.driver.observation if self.core is None else self._observation

    def _advance(self) -> None:
        self.driver.observation = None
        termination = self.sim.advance()
        self.robot = None if termination is not None else self.sim.paused

    def _ask(self, termination) -> None:
        """Compiled shell: the paused robot's observation (every planning event is the
        driver's decision, as the allocators would suspend each one), or the end."""
        if termination is None:
            self.robot = rid = self.core.paused
            self._observation = self.observer.observe(rid)
        else:
            self.robot = self._observation = None

    def decide(self, action) -> None:
        """Apply the deciding robot's action and run to the next decision or the end.

        An action the mask forbids raises ``ValueError`` (``PolicyAllocator.plan``'s
        :func:`~mrtabench.allocators.policy.check_action`, made here first) and changes nothing: the same robot still decides.
        """
        if self.robot is None:
            raise RuntimeError("the episode has ended")
        target = int(action["target"] if isinstance(action, dict) else action)
        check_action(self.sim.allocators[self.robot].policy, target, action_mask(self.observation))
        self.decisions += 1
        if self.core is None:
            self.driver.action = action
            self._advance()
            return
        rid = self.robot
        self.observer.commit(rid, self.sim.now)
        self._ask(self.core.decide_index(self.observer.target_index(target)))

    def record(self) -> TrialResult:
        """The episode's trial record (the same columns ``run_trial`` writes)."""
        return trial_result(self.spec, self.sim, engine=COMPILED if self.core is not None else None)
