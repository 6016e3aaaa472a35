"""Scenario CSV export and import (SPEC 2).

Format: a header ``trial_id,target1_x,target1_y,...,targetM_x,targetM_y``, one row per
trial. Grid size and starts are not in the file: the reader takes them as arguments
(default: the nominal 19x19 grid with edge-even starts for the given team size), and
every row is validated against them.
"""

from __future__ import annotations

import csv
from pathlib import Path

from .layout import (NOMINAL_GRID, NOMINAL_ROBOTS, NOMINAL_SEED, Scenario, ScenarioSet,
                     edge_even_starts, trial_seed)


class ScenarioFileError(ValueError):
    """A scenario CSV problem; the message names the file, row and reason."""


def write_scenarios_csv(scenario_set: ScenarioSet, path: str | Path) -> Path:
    path = Path(path)
    m = max(s.n_targets for s in scenario_set.scenarios)
    header = ["trial_id"] + [f"target{k}_{axis}" for k in range(1, m + 1) for axis in ("x", "y")]
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for scenario in scenario_set.scenarios:
            writer.writerow([scenario.scenario_id] + [v for cell in scenario.targets for v in cell])
    return path


def read_scenarios_csv(path: str | Path, grid_size: int = NOMINAL_GRID, n_robots: int = NOMINAL_ROBOTS,
                       seed: int = NOMINAL_SEED) -> ScenarioSet:
    """Read and validate a scenario CSV.

    Raises:
        ScenarioFileError: missing file, bad header, malformed row, duplicate trial id,
            target outside the grid, on a start cell or repeated within a row.
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioFileError(f"scenario file {str(path)!r} does not exist")
    starts = edge_even_starts(grid_size, n_robots)
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    if not rows:
        raise ScenarioFileError(f"{path}: empty file (expected a header trial_id,target1_x,target1_y,...)")
    header = [h.strip() for h in rows[0]]
    if not header or header[0] != "trial_id" or len(header) < 3 or len(header) % 2 == 0:
        raise ScenarioFileError(f"{path}: header must be trial_id,target1_x,target1_y,... got {','.join(header)!r}")
    scenarios: list[Scenario] = []
    seen_ids: set[int] = set()
    for line_no, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        values = [c.strip() for c in row]
        while values and values[-1] == "":
            values.pop()
        try:
            numbers = [int(v) for v in values]
        except ValueError:
            raise ScenarioFileError(f"{path}: row {line_no}: non-integer value in {','.join(row)!r}") from None
        if len(numbers) < 3 or len(numbers) % 2 == 0:
            raise ScenarioFileError(f"{path}: row {line_no}: expected trial_id followed by x,y pairs")
        trial_id = numbers[0]
        if trial_id in seen_ids:
            raise ScenarioFileError(f"{path}: row {line_no}: duplicate trial_id {trial_id}")
        seen_ids.add(trial_id)
        targets = tuple((numbers[k], numbers[k + 1]) for k in range(1, len(numbers), 2))
        scenario = Scenario(trial_id, grid_size, starts, targets, trial_seed(seed, trial_id))
        try:
            scenario.validate()
        except ValueError as exc:
            raise ScenarioFileError(f"{path}: row {line_no} (trial_id {trial_id}): {exc}") from None
        scenarios.append(scenario)
    if not scenarios:
        raise ScenarioFileError(f"{path}: no trial rows")
    return ScenarioSet(grid_size, starts, tuple(scenarios), seed)
