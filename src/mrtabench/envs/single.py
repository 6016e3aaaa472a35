"""The Gymnasium single-agent wrapper: one controller decides for whichever robot is at a
planning event (``pip install mrtabench[rl]``; ``gymnasium.make("mrtabench/Allocation-v0")``).

Observation and action spaces are the per-agent spaces of the parallel environment;
``info["robot"]`` names the robot deciding. The reward of a step is the team reward
accrued until the next decision.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from .episodes import EnvOptions, Episode
from ..allocators.policy.observation import action_mask
from .spaces import action_space, info_mask, mask_key, observation_space


class AllocationEnv(gym.Env):
    """See :func:`mrtabench.envs.gym_env` for the options (:class:`EnvOptions`)."""

    metadata = {"render_modes": []}

    def __init__(self, render_mode=None, **options):
        self.options = EnvOptions(**options)
        self.render_mode = render_mode
        self._scenarios = self.options.scenario_set()
        self.layout = self.options.layout(self._scenarios[0])
        self.observation_space = observation_space(self.layout)
        self.action_space = action_space(self.layout)
        self.episode: Episode | None = None

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if options and "scenario_id" in options:
            wanted = int(options["scenario_id"])
            matches = [s for s in self._scenarios if s.scenario_id == wanted]
            if not matches:
                raise ValueError(f"no scenario with id {wanted} in this environment's set")
            scenario = matches[0]
        else:
            scenario = self._scenarios[int(self.np_random.integers(len(self._scenarios)))]
        self.episode = Episode(self.options, scenario)
        return self._observation(), self._info()

    def _observation(self):
        session = self.episode.session
        if session.observation is not None:
            return session.observation
        zero = np.zeros(self.layout.size, np.float32)
        mask = np.zeros(self.layout.n_actions, np.int8)
        mask[0] = 1
        return {"observation": zero, mask_key(self.layout): mask}

    def _info(self) -> dict:
        session = self.episode.session
        return {"robot": -1 if session.robot is None else session.robot, "time_s": session.sim.now,
                "remaining": session.sim.recorder.remaining, "invalid_actions": self.episode.invalid_actions,
                "action_mask": info_mask(self.layout, action_mask(self._observation()))}

    def step(self, action):
        if self.episode is None:
            raise RuntimeError("call reset() before step()")
        if self.episode.session.done:
            raise RuntimeError("the episode has ended: call reset()")
        reward = self.episode.apply(action)
        return self._observation(), reward, self.episode.terminated, self.episode.truncated, self._info()

    def record(self) -> dict:
        """The finished episode's trial record (as ``run_trial`` writes it)."""
        return self.episode.session.record().record
