"""The ``async`` trial kind: one asynchronous event-driven mission (SPEC 3) per trial.

The payload carries the scenario, the setting as plain fields (``AllocatorSetting``
holds a ``MappingProxyType``, which does not pickle) and the channel text; the worker
rebuilds the :class:`~mrtabench.sim.engine.TrialSpec` and calls ``run_trial``.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from ..allocators import AllocatorSetting
from ..scenarios import Scenario
from .kinds import register_trial_kind
from .tasks import TrialContext


@dataclass(frozen=True)
class AsyncTrial:
    """Everything one asynchronous trial needs, in picklable form."""

    trial_id: str
    campaign: str
    scenario: Scenario
    algorithm: str
    objective: str
    record_objective: str
    params: tuple[tuple[str, Any], ...]
    channel: str
    model: str
    level: float
    severity: float
    timing: bool
    compute: str = "off"

    def allocator_setting(self) -> AllocatorSetting:
        return AllocatorSetting(self.algorithm, self.objective, self.record_objective,
                                MappingProxyType(dict(self.params)))


def plan_async(ctx: TrialContext) -> AsyncTrial:
    s, c = ctx.setting, ctx.condition
    return AsyncTrial(ctx.trial_id, ctx.campaign, ctx.scenario, s.algorithm, s.objective, s.record_objective,
                      s.params, c.channel, c.model, c.level, c.severity, ctx.timing, ctx.compute)


def _spec(trial: AsyncTrial):
    from ..sim.compute import parse_compute  # imported in the worker only
    from ..sim.engine import TrialSpec
    return TrialSpec(trial.scenario, trial.allocator_setting(), trial.channel, severity=trial.severity,
                     campaign=trial.campaign, trial_id=trial.trial_id, timing=trial.timing,
                     compute=parse_compute(trial.compute))


def run_async(trial: AsyncTrial) -> dict[str, list[dict]]:
    from ..sim.engine import run_trial
    result = run_trial(_spec(trial))
    return {"records": [dict(result.record)], "robots": [dict(r) for r in result.robots],
            "targets": [dict(t) for t in result.targets]}


def fail_async(trial: AsyncTrial, message: str) -> dict[str, list[dict]]:
    """The record of a trial whose worker died: built exactly as ``run_trial`` builds one
    for a trial that raised (same columns and types)."""
    from ..sim.engine import error_record
    record = error_record(_spec(trial), message)
    record["comm_level"] = float(trial.level)
    return {"records": [record], "robots": [], "targets": []}


ASYNC = register_trial_kind("async", plan_async, run_async, fail_fn=fail_async,
                            tables=("records", "robots", "targets"))
