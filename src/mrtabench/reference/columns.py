"""Optimality columns for campaign records: ``opt_j_max``, ``opt_j_sum`` and the ratios.

References depend only on the layout, so they are solved once per distinct scenario
(not per record) and joined on ``(grid_size, n_robots, n_targets, scenario_id)``: a
``scenario_id`` alone is not unique across the scale conditions of one campaign.
``opt_ratio_max = s_max / opt_j_max`` and ``opt_ratio_sum = s_sum / opt_j_sum`` are
defined for completed trials only (an incomplete trial did not cover its targets) and
are ``>= 1`` whenever the reference is exact (see :mod:`.optimal`).
"""

from __future__ import annotations

from typing import Iterable, Mapping

import numpy as np
import pandas as pd

from ..scenarios.layout import Scenario, ScenarioSet
from .optimal import DEFAULT_EXACT_LIMIT, optimal_references

KEY_COLUMNS = ("grid_size", "n_robots", "n_targets", "scenario_id")
REFERENCE_COLUMNS = ("opt_j_max", "opt_j_sum", "opt_j_max_lb", "opt_j_sum_lb", "opt_method")
RATIO_COLUMNS = ("opt_ratio_max", "opt_ratio_sum")


def _scenario_list(scenarios) -> list[Scenario]:
    if isinstance(scenarios, Scenario):
        return [scenarios]
    if isinstance(scenarios, ScenarioSet):
        return list(scenarios.scenarios)
    if isinstance(scenarios, Mapping):
        return list(scenarios.values())
    return list(scenarios)


def reference_table(scenarios: ScenarioSet | Iterable[Scenario] | Mapping[int, Scenario],
                    exact_limit: int = DEFAULT_EXACT_LIMIT) -> pd.DataFrame:
    """One row per scenario: key columns plus :data:`REFERENCE_COLUMNS` and ``opt_runtime_s``.

    Store it beside a campaign's records so the references are solved once.
    """
    rows = []
    for scenario in _scenario_list(scenarios):
        result = optimal_references(scenario, exact_limit=exact_limit)
        rows.append(dict(
            grid_size=scenario.grid_size, n_robots=scenario.n_robots, n_targets=scenario.n_targets,
            scenario_id=scenario.scenario_id,
            opt_j_max=result.j_max, opt_j_sum=result.j_sum,
            opt_j_max_lb=result["minmax"].lower_bound, opt_j_sum_lb=result["minsum"].lower_bound,
            opt_method="exact" if result.exact else "heuristic",
            opt_runtime_s=result.runtime_s,
        ))
    columns = list(KEY_COLUMNS) + list(REFERENCE_COLUMNS) + ["opt_runtime_s"]
    table = pd.DataFrame(rows, columns=columns)
    return table.drop_duplicates(list(KEY_COLUMNS), keep="first").reset_index(drop=True)


def add_optimal_columns(records: pd.DataFrame, scenarios, exact_limit: int = DEFAULT_EXACT_LIMIT) -> pd.DataFrame:
    """Return ``records`` with the reference and ratio columns appended (a new frame).

    Args:
        records: trial records (needs :data:`KEY_COLUMNS`, ``s_max``, ``s_sum``, ``completed``).
        scenarios: the scenarios the records ran on (a set, an iterable, a mapping), or a
            table from :func:`reference_table`. Only scenarios that some record uses
            are solved. Records without a matching scenario get NaN.
        exact_limit: largest target count solved exactly.

    Raises:
        ValueError: a required record column is missing.
    """
    missing = [c for c in KEY_COLUMNS + ("s_max", "s_sum", "completed") if c not in records.columns]
    if missing:
        raise ValueError(f"records lack column(s) {', '.join(missing)} needed for optimality columns")
    out = records.drop(columns=[c for c in REFERENCE_COLUMNS + RATIO_COLUMNS if c in records.columns])
    if isinstance(scenarios, pd.DataFrame):
        table = scenarios
    else:
        used = set(map(tuple, records[list(KEY_COLUMNS)].astype("int64").to_numpy().tolist()))
        wanted = [s for s in _scenario_list(scenarios)
                  if (s.grid_size, s.n_robots, s.n_targets, s.scenario_id) in used]
        table = reference_table(wanted, exact_limit)
    table = table[list(KEY_COLUMNS) + list(REFERENCE_COLUMNS)].drop_duplicates(list(KEY_COLUMNS))
    keys = out[list(KEY_COLUMNS)].astype("int64")
    joined = keys.merge(table.astype({c: "int64" for c in KEY_COLUMNS}), how="left", on=list(KEY_COLUMNS))
    for column in REFERENCE_COLUMNS:
        out[column] = joined[column].to_numpy()
    done = out["completed"].astype(bool).to_numpy()
    for ratio, realized, reference in (("opt_ratio_max", "s_max", "opt_j_max"),
                                       ("opt_ratio_sum", "s_sum", "opt_j_sum")):
        value = out[realized].to_numpy(dtype=float) / out[reference].to_numpy(dtype=float)
        out[ratio] = np.where(done, value, np.nan)
    return out
