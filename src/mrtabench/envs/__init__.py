"""Learning interfaces over the real robot shell, bus and loss models (optional ``rl`` extra).

* :func:`parallel_env` — a PettingZoo ``ParallelEnv`` (agents are robots);
* :func:`gym_env` — a Gymnasium single-agent wrapper, also ``gymnasium.make("mrtabench/Allocation-v0")``;
* :class:`~mrtabench.allocators.policy.PolicyAllocator` — a trained policy as an allocator
  setting for ``trial``, campaigns and the report.

Importing this package registers the allocator ``policy`` and, when Gymnasium is
installed, the Gymnasium id; PettingZoo and Gymnasium are imported only by the two
factory functions. See ``docs/learning.md``.
"""

from __future__ import annotations

from ..allocators.policy import LearnedMessage, PolicyAllocator
from ..allocators.policy.observation import ObservationEncoder, ObservationLayout
from ..allocators.policy.policies import RandomPolicy, SlotPolicy, load_policy
from .episodes import EnvOptions
from .session import AllocationSession

GYM_ID = "mrtabench/Allocation-v0"


def parallel_env(**options):
    """A PettingZoo ``ParallelEnv``; keyword options are those of :class:`EnvOptions`."""
    from .parallel import AllocationParallelEnv
    return AllocationParallelEnv(**options)


def gym_env(**options):
    """A Gymnasium ``Env`` (one controller for whichever robot decides); options of :class:`EnvOptions`."""
    from dataclasses import replace

    import gymnasium

    from .single import AllocationEnv
    env = AllocationEnv(**options)
    env.spec = replace(gymnasium.spec(GYM_ID), kwargs=dict(options))
    return env


def _register_gym_id() -> None:
    try:
        from gymnasium.envs.registration import register, registry
    except ImportError:
        return
    if GYM_ID not in registry:
        register(id=GYM_ID, entry_point="mrtabench.envs.single:AllocationEnv")


_register_gym_id()

__all__ = ["GYM_ID", "AllocationSession", "EnvOptions", "LearnedMessage", "ObservationEncoder",
           "ObservationLayout", "PolicyAllocator", "RandomPolicy", "SlotPolicy", "gym_env", "load_policy",
           "parallel_env"]
