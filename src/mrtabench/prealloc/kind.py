"""The ``prealloc`` trial kind of the campaign runner (SPEC 8, issue 9).

Registered as a *serial* kind: the runner runs it with one worker and one numerical
thread, as the study's pre-allocation campaign requires. The treatment label of a
record is the condition's channel text (e.g. ``bernoulli:0.25``).
"""

from __future__ import annotations

from ..campaigns.async_kind import AsyncTrial, plan_async
from ..campaigns.kinds import register_trial_kind
from .protocol import PREALLOC_COLUMNS

#: A planned pre-allocation trial carries the same fields as an asynchronous one.
PreallocTrial = AsyncTrial
plan_prealloc = plan_async


def run_prealloc_trial(trial: PreallocTrial) -> dict[str, list[dict]]:
    from .protocol import PreallocSpec, run_prealloc
    spec = PreallocSpec(trial.scenario, trial.allocator_setting(), trial.channel, treatment=trial.channel,
                        campaign=trial.campaign, trial_id=trial.trial_id)
    return {"records": [run_prealloc(spec)]}


def fail_prealloc(trial: PreallocTrial, message: str) -> dict[str, list[dict]]:
    record = dict.fromkeys(PREALLOC_COLUMNS)
    record.update(campaign=trial.campaign, trial_id=trial.trial_id, algorithm=trial.algorithm,
                  objective=trial.record_objective, treatment=trial.channel,
                  comm_model=trial.channel.split(":", 1)[0], comm_level=float(trial.level),
                  n_targets=trial.scenario.n_targets, scenario_id=trial.scenario.scenario_id,
                  termination="error", viable=False, stable=False, seed=int(trial.scenario.seed),
                  params=";".join(f"{k}={v}" for k, v in sorted(trial.params)), error=message[:2000])
    return {"records": [record]}


PREALLOC = register_trial_kind("prealloc", plan_prealloc, run_prealloc_trial, fail_fn=fail_prealloc,
                               tables=("records",), serial=True)
