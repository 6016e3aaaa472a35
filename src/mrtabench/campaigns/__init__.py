"""Campaigns: configs as data, paired deterministic plans, executors, result store.

The shipped campaigns: docs/benchmark.md, "Campaigns"; the machinery: docs/campaigns.md.

* :mod:`.config` parses and validates TOML campaign configs (shipped ones in ``configs/``)
  into the frozen specs of :mod:`.spec` (section checks in :mod:`.sections`);
* :mod:`.plan` expands a config into cells and shards with stable trial ids;
* :mod:`.kinds` is the trial-kind registry (``async`` is built in, :mod:`.async_kind`;
  other kinds, such as ``prealloc``, register through the ``mrtabench.trial_kinds``
  entry-point group, so this package never imports them);
* :mod:`.executors` runs shards on a local process pool or a Dask cluster;
* :mod:`.store` writes Parquet shard files atomically and loads a results directory;
* :mod:`.runner` ties them together with resume; :mod:`.tuning` selects depth ``B*``.

Importing this package does not import pandas, pyarrow or dask (workers stay light).
"""

from .config import (CampaignConfig, ConfigError, Condition, ScenarioSource, load_config,
                     load_overrides_file, parse_config, shipped_campaigns)
from .kinds import TRIAL_KINDS, TrialKind, get_trial_kind, register_trial_kind
from . import async_kind  # noqa: F401  (registers the "async" kind; "prealloc" comes by entry point)
from .plan import Plan, build_plan
from .tasks import PlannedTrial, ShardResult, ShardTask, TrialContext

__all__ = [
    "CampaignConfig", "Condition", "ConfigError", "Plan", "PlannedTrial", "ScenarioSource",
    "ShardResult", "ShardTask", "TRIAL_KINDS", "TrialContext", "TrialKind", "build_plan", "get_trial_kind",
    "load_config", "load_overrides_file", "parse_config", "register_trial_kind", "shipped_campaigns",
]
