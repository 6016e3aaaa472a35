"""Scenario CSV export and import (SPEC 2).

Format (the study's files): an optional first comment line with the set parameters,
``# grid_size=19, num_targets=10, num_robots=4, layout=edge_even, seed=20260630``,
then a header ``trial_id,target1_x,target1_y,...,targetM_x,targetM_y`` and one row per
trial. The reader takes grid, team size and set seed from the comment line; values the
caller gives must agree with it. Without the line they come from the caller (default:
the nominal 19x19 grid, 4 robots, seed 20260630). Starts are always edge-even (the only
layout) and every row is validated against grid and starts. Our writer emits the same
comment line, so our files carry their grid and team size.
"""

from __future__ import annotations

import csv
from pathlib import Path

from .layout import (NOMINAL_GRID, NOMINAL_ROBOTS, NOMINAL_SEED, Scenario, ScenarioSet,
                     edge_even_starts, trial_seed)


class ScenarioFileError(ValueError):
    """A scenario CSV problem; the message names the file, row and reason."""


LAYOUT = "edge_even"
#: Comment-line keys and the reader argument each one sets.
_HEADER_KEYS = {"grid_size": "grid_size", "num_robots": "n_robots", "seed": "seed", "num_targets": None,
                "layout": None}


def set_header(scenario_set: ScenarioSet) -> str:
    """The study's comment line for ``scenario_set`` (``num_targets`` is the largest row)."""
    m = max(s.n_targets for s in scenario_set.scenarios)
    return (f"# grid_size={scenario_set.grid_size}, num_targets={m}, num_robots={len(scenario_set.starts)}, "
            f"layout={LAYOUT}, seed={scenario_set.seed}")


def parse_set_header(line: str, where: str) -> dict[str, object]:
    """``# key=value, key=value`` -> a dict (ints where numeric).

    Raises:
        ScenarioFileError: a malformed pair, an unknown key, a non-integer number or a
            layout other than edge_even.
    """
    out: dict[str, object] = {}
    for part in line.lstrip("#").split(","):
        if not part.strip():
            continue
        key, sep, value = (t.strip() for t in part.partition("="))
        if not sep or not key or not value:
            raise ScenarioFileError(f"{where}: header line: expected key=value, got {part.strip()!r}")
        if key not in _HEADER_KEYS:
            raise ScenarioFileError(f"{where}: header line: unknown key {key!r} "
                                    f"(known: {', '.join(_HEADER_KEYS)})")
        if key == "layout":
            if value != LAYOUT:
                raise ScenarioFileError(f"{where}: header line: layout {value!r} is not supported "
                                        f"(only {LAYOUT})")
            out[key] = value
            continue
        try:
            out[key] = int(value)
        except ValueError:
            raise ScenarioFileError(f"{where}: header line: {key} must be an integer, got {value!r}") from None
    return out


def write_scenarios_csv(scenario_set: ScenarioSet, path: str | Path) -> Path:
    path = Path(path)
    m = max(s.n_targets for s in scenario_set.scenarios)
    header = ["trial_id"] + [f"target{k}_{axis}" for k in range(1, m + 1) for axis in ("x", "y")]
    with path.open("w", newline="") as handle:
        handle.write(set_header(scenario_set) + "\n")
        writer = csv.writer(handle)
        writer.writerow(header)
        for scenario in scenario_set.scenarios:
            writer.writerow([scenario.scenario_id] + [v for cell in scenario.targets for v in cell])
    return path


def read_set_header(path: str | Path) -> dict[str, object]:
    """The comment-line parameters of a scenario CSV (empty without the line)."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioFileError(f"scenario file {str(path)!r} does not exist")
    with path.open(newline="") as handle:
        first = handle.readline()
    return parse_set_header(first, str(path)) if first.startswith("#") else {}


def read_scenarios_csv(path: str | Path, grid_size: int | None = None, n_robots: int | None = None,
                       seed: int | None = None) -> ScenarioSet:
    """Read and validate a scenario CSV.

    ``grid_size``, ``n_robots`` and ``seed`` default to the file's comment line, else
    to the nominal values; a given value that contradicts the comment line is an error.

    Raises:
        ScenarioFileError: missing file, bad header line or header, a given value that
            contradicts the header line, malformed row, duplicate trial id, a row with
            another target count than the header line's, target outside the grid, on a
            start cell or repeated within a row.
    """
    path = Path(path)
    declared = read_set_header(path)
    given = {"grid_size": grid_size, "n_robots": n_robots, "seed": seed}
    for key, arg in _HEADER_KEYS.items():
        if arg is None or key not in declared:
            continue
        if given[arg] is not None and given[arg] != declared[key]:
            raise ScenarioFileError(f"{path}: the file says {key}={declared[key]}, but {given[arg]} was asked for")
        given[arg] = declared[key]
    grid_size = NOMINAL_GRID if given["grid_size"] is None else given["grid_size"]
    n_robots = NOMINAL_ROBOTS if given["n_robots"] is None else given["n_robots"]
    seed = NOMINAL_SEED if given["seed"] is None else given["seed"]
    try:
        starts = edge_even_starts(grid_size, n_robots)
    except ValueError as exc:
        raise ScenarioFileError(f"{path}: {exc}") from None
    with path.open(newline="") as handle:
        if declared:
            handle.readline()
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
        if "num_targets" in declared and len(targets) != declared["num_targets"]:
            raise ScenarioFileError(f"{path}: row {line_no}: {len(targets)} targets, but the header line "
                                    f"says num_targets={declared['num_targets']}")
        scenario = Scenario(trial_id, grid_size, starts, targets, trial_seed(seed, trial_id))
        try:
            scenario.validate()
        except ValueError as exc:
            raise ScenarioFileError(f"{path}: row {line_no} (trial_id {trial_id}): {exc}") from None
        scenarios.append(scenario)
    if not scenarios:
        raise ScenarioFileError(f"{path}: no trial rows")
    return ScenarioSet(grid_size, starts, tuple(scenarios), seed)
