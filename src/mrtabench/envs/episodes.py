"""What the two environments share: options, scenario draws, rewards, spaces' shapes.

Kept free of Gymnasium and PettingZoo so the options are validated (one clear
``ValueError``) before any optional dependency is touched.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..allocators.policy.observation import ObservationLayout, action_mask
from ..comms.channel import parse_channel
from ..scenarios import NOMINAL_GRID, NOMINAL_ROBOTS, NOMINAL_SEED, NOMINAL_TARGETS, Scenario, generate_scenarios
from ..sim.config import ShellConfig
from .session import AllocationSession

REWARDS = ("minmax", "minsum")
INVALID_ACTIONS = ("wait", "raise")


@dataclass(frozen=True)
class EnvOptions:
    """The keyword options of :func:`mrtabench.envs.parallel_env` and ``gym_env``.

    Attributes:
        grid, robots, targets: scenario shape (nominal 19 x 19, 4 robots, 10 targets).
        n_scenarios, scenario_seed: the paired scenario set episodes draw from (the rule
            of docs/benchmark.md, "Scenarios"; the nominal core set by default).
        scenarios: explicit layouts instead (all of one shape); overrides the above.
        channel: loss model ``MODEL[:LEVEL]`` (``ideal``, ``bernoulli:0.25``, ...).
        reward: ``minmax`` (team reward ``-Δ max_i s_i``) or ``minsum`` (``-Δ Σ_i s_i``).
        incomplete_penalty: reward added per unvisited target when an episode is
            truncated (default ``2 (g - 1)``, the longest Manhattan distance).
        message_size: learned-message length ``K`` (0: off).
        protocol: companion allocator name (its choice is appended to the observation).
        invalid_action: ``wait`` (a masked-out action means wait, counted in ``info``)
            or ``raise``.
        max_events, max_stagnant_events: the shell's event caps (truncation).
    """

    grid: int = NOMINAL_GRID
    robots: int = NOMINAL_ROBOTS
    targets: int = NOMINAL_TARGETS
    n_scenarios: int = 500
    scenario_seed: int = NOMINAL_SEED
    scenarios: tuple[Scenario, ...] | None = None
    channel: str = "ideal"
    reward: str = "minmax"
    incomplete_penalty: float | None = None
    message_size: int = 0
    protocol: str = ""
    invalid_action: str = "wait"
    max_events: int | None = None
    max_stagnant_events: int | None = None
    shell: ShellConfig = field(default_factory=ShellConfig)

    def __post_init__(self):
        if self.reward not in REWARDS:
            raise ValueError(f"reward must be one of {', '.join(REWARDS)}, got {self.reward!r}")
        if self.invalid_action not in INVALID_ACTIONS:
            raise ValueError(f"invalid_action must be one of {', '.join(INVALID_ACTIONS)}, got {self.invalid_action!r}")
        parse_channel(self.channel)
        from ..allocators.policy import PolicyAllocator
        PolicyAllocator.validate_params({"policy": "random", "message_size": self.message_size,
                                         "protocol": self.protocol})
        if self.scenarios is not None:
            if not self.scenarios:
                raise ValueError("scenarios must not be empty")
            first = self.scenarios[0]
            for scenario in self.scenarios:
                scenario.validate()
                if (scenario.grid_size, scenario.n_robots, scenario.n_targets) != (
                        first.grid_size, first.n_robots, first.n_targets):
                    raise ValueError("all scenarios of an environment need the same grid, robots and targets")
        elif self.n_scenarios < 1:
            raise ValueError(f"n_scenarios must be at least 1, got {self.n_scenarios}")
        caps = {k: v for k, v in (("max_events", self.max_events),
                                  ("max_stagnant_events", self.max_stagnant_events)) if v is not None}
        if caps:
            object.__setattr__(self, "shell", replace(self.shell, **caps))

    def scenario_set(self) -> tuple[Scenario, ...]:
        if self.scenarios is not None:
            return tuple(self.scenarios)
        return generate_scenarios(self.grid, self.robots, self.targets, self.n_scenarios, self.scenario_seed).scenarios

    def layout(self, scenario: Scenario) -> ObservationLayout:
        return ObservationLayout(scenario.n_robots, scenario.n_targets, self.message_size, bool(self.protocol))

    def penalty(self, grid_size: int) -> float:
        return float(2 * (grid_size - 1) if self.incomplete_penalty is None else self.incomplete_penalty)


class Episode:
    """One episode: the session plus the reward bookkeeping of the chosen objective."""

    def __init__(self, options: EnvOptions, scenario: Scenario):
        self.options = options
        self.scenario = scenario
        self.session = AllocationSession(scenario, options.channel, options.message_size, options.protocol,
                                         options.shell, options.reward)
        self.steps = self.session.sim.recorder.steps
        self._score = 0
        self.invalid_actions = 0

    def objective(self) -> int:
        return max(self.steps) if self.options.reward == "minmax" else sum(self.steps)

    def apply(self, action) -> float:
        """Apply the deciding robot's action; return the team reward until the next decision."""
        action = self.checked(action)
        self.session.decide(action)
        score = self.objective()
        reward = float(self._score - score)
        self._score = score
        if self.truncated:
            reward -= self.options.penalty(self.scenario.grid_size) * self.session.sim.recorder.remaining
        return reward

    def checked(self, action):
        """The action to queue: the policy's if its target is allowed, else wait (or raise).

        A target that is a Python ``int`` inside the mask's range is used as it is (what
        ``int(np.asarray(target).reshape(()))`` would give, without building an array);
        anything else goes through that conversion, errors included.
        """
        mask = action_mask(self.session.observation)
        target = action["target"] if isinstance(action, dict) else action
        if type(target) is not int or not 0 <= target < len(mask):
            target = int(np.asarray(target).reshape(()))
        if self.options.message_size and not isinstance(action, dict):
            action = {"target": target, "message": np.zeros(self.options.message_size)}
        if 0 <= target < len(mask) and mask[target]:
            return {"target": target, "message": action["message"]} if isinstance(action, dict) else target
        if self.options.invalid_action == "raise":
            raise ValueError(f"action {target} is masked out (valid: {np.flatnonzero(mask).tolist()})")
        self.invalid_actions += 1
        if isinstance(action, dict):
            return {"target": 0, "message": action.get("message")}
        return 0

    @property
    def terminated(self) -> bool:
        return self.session.sim.termination == "all_visited"

    @property
    def truncated(self) -> bool:
        return self.session.done and not self.terminated
