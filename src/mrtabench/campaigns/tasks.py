"""Plain data passed between the planner, the executors and the workers.

Kept free of heavy imports (no pandas, no dask) so that a worker process starts fast:
a worker imports this module, :mod:`.kinds` and whatever the trial kind needs.
Everything here pickles (no ``MappingProxyType``), so a shard can travel to a process
pool or a Dask cluster.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..scenarios import Scenario


@dataclass(frozen=True)
class Setting:
    """One allocator setting of a campaign.

    Attributes:
        algorithm: registry name.
        objective: the route objective the robots optimise in the run.
        record_objective: the record's ``objective`` (``shared`` when one run serves both
            objective views, SPEC 6).
        params: resolved parameters, sorted by name.
        views: the objective views (``minmax``/``minsum``) this setting's records belong to.
        registered: ``False`` only in a counting plan built before the allocator exists.
        explicit: names of the parameters the config sets (sweep, params, overrides); only
            these appear in the setting key (all resolved values are in the ``params`` column).
    """

    algorithm: str
    objective: str
    record_objective: str
    params: tuple[tuple[str, Any], ...]
    views: tuple[str, ...]
    registered: bool = True
    explicit: tuple[str, ...] = ()

    @property
    def params_text(self) -> str:
        """Same ``k=v;k=v`` text as :meth:`AllocatorSetting.params_text` (the ``params`` column)."""
        return ";".join(f"{k}={v}" for k, v in sorted(self.params))

    @property
    def key(self) -> str:
        """``algorithm/record_objective[/k=v;...]`` with the explicitly set parameters."""
        text = ";".join(f"{k}={v}" for k, v in sorted(self.params) if k in self.explicit)
        return f"{self.algorithm}/{self.record_objective}" + (f"/{text}" if text else "")


@dataclass(frozen=True)
class TrialContext:
    """What a trial kind's plan function sees for one planned trial.

    ``condition`` and ``scenario_set`` are :class:`~.config.Condition` and
    :class:`~.config.ScenarioSource` instances.
    """

    campaign: str
    part: str
    trial_id: str
    scenario: Scenario
    setting: Setting
    condition: Any
    scenario_set: Any
    timing: bool
    compute: str = "off"


@dataclass(frozen=True)
class PlannedTrial:
    """One trial as shipped to a worker: its id, the columns added to its record, its payload."""

    trial_id: str
    extras: tuple[tuple[str, Any], ...]
    payload: Any


@dataclass(frozen=True)
class ShardTask:
    """A shard: trials of one cell run together by one worker, stored as one file per table."""

    shard_id: str
    kind: str
    plugins: tuple[str, ...]
    trials: tuple[PlannedTrial, ...]


@dataclass
class ShardResult:
    """Rows per table of a finished shard plus its counters.

    ``crashed`` counts trials recorded as errors because the worker process running
    them died (see :mod:`.executors`).
    """

    shard_id: str
    tables: dict[str, list[dict]] = field(default_factory=dict)
    n_trials: int = 0
    errors: int = 0
    incomplete: int = 0
    elapsed_s: float = 0.0
    crashed: int = 0
