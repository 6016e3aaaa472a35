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
from ..metrics.record import EXTRA_COLUMNS, RECORD_COLUMNS
from ..scenarios import Scenario
from .kinds import register_trial_kind
from .tasks import TrialContext

_NAN_COLUMNS = ("m_step", "completion_gini", "mission_time_s", "alloc_time_s", "sim_time_s")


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

    def allocator_setting(self) -> AllocatorSetting:
        return AllocatorSetting(self.algorithm, self.objective, self.record_objective,
                                MappingProxyType(dict(self.params)))


def plan_async(ctx: TrialContext) -> AsyncTrial:
    s, c = ctx.setting, ctx.condition
    return AsyncTrial(ctx.trial_id, ctx.campaign, ctx.scenario, s.algorithm, s.objective, s.record_objective,
                      s.params, c.channel, c.model, c.level, c.severity, ctx.timing)


def run_async(trial: AsyncTrial) -> dict[str, list[dict]]:
    from ..sim.engine import TrialSpec, run_trial  # imported in the worker only
    spec = TrialSpec(trial.scenario, trial.allocator_setting(), trial.channel, severity=trial.severity,
                     campaign=trial.campaign, trial_id=trial.trial_id, timing=trial.timing)
    result = run_trial(spec)
    return {"records": [dict(result.record)], "robots": [dict(r) for r in result.robots],
            "targets": [dict(t) for t in result.targets]}


def fail_async(trial: AsyncTrial, message: str) -> dict[str, list[dict]]:
    """An error record with the same columns and types as ``run_trial``'s error records.

    Required count columns are 0, measured floats NaN, unknown extra columns empty
    (``None``), exactly as ``run_trial`` fills a trial that raised.
    """
    scenario = trial.scenario
    record: dict[str, Any] = dict.fromkeys(RECORD_COLUMNS, 0)
    record.update(dict.fromkeys(EXTRA_COLUMNS))
    record.update(
        campaign=trial.campaign, trial_id=trial.trial_id, scenario_id=scenario.scenario_id,
        algorithm=trial.algorithm, objective=trial.record_objective, comm_model=trial.model,
        comm_level=float(trial.level), severity=float(trial.severity), grid_size=scenario.grid_size,
        n_robots=scenario.n_robots, n_targets=scenario.n_targets, seed=int(scenario.seed),
        completed=False, termination="error", params=trial.allocator_setting().params_text(),
        channel=trial.channel, error=message[:2000])
    record.update(dict.fromkeys(_NAN_COLUMNS, float("nan")))
    return {"records": [record], "robots": [], "targets": []}


ASYNC = register_trial_kind("async", plan_async, run_async, fail_fn=fail_async,
                            tables=("records", "robots", "targets"))
