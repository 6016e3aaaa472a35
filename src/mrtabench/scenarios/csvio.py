"""Scenario CSV export and import (SPEC 2).

Format: a header ``trial_id,target1_x,target1_y,...,targetM_x,targetM_y``, one row per
trial. Grid size and starts are not in the file: the reader takes them as arguments
(default: the nominal 19x19 grid with edge-even starts for the given team size), and
every row is validated against them.

Optional columns (``docs/dynamic_hetero.md``), found by header name, in any order after
the coordinates: ``target{k}_release`` (seconds), ``target{k}_tag`` (empty: open to all),
``robot{i}_speed`` (speed factor) and ``robot{i}_tags`` (tags joined by ``|``). An absent
column means release 0, speed 1, no tags, so a file without them reads exactly as
before. The writer adds a column family only when some scenario uses it.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

from .layout import (NOMINAL_GRID, NOMINAL_ROBOTS, NOMINAL_SEED, Scenario, ScenarioSet,
                     edge_even_starts, trial_seed)

_COLUMN = re.compile(r"^(target|robot)(\d+)_(x|y|release|tag|speed|tags)$")
_TARGET_FIELDS = ("x", "y", "release", "tag")
_ROBOT_FIELDS = ("speed", "tags")


class ScenarioFileError(ValueError):
    """A scenario CSV problem; the message names the file, row and reason."""


def write_scenarios_csv(scenario_set: ScenarioSet, path: str | Path) -> Path:
    path = Path(path)
    scenarios = scenario_set.scenarios
    m = max(s.n_targets for s in scenarios)
    n = max(s.n_robots for s in scenarios)
    releases = any(s.release_s for s in scenarios)
    target_tags = any(s.target_tags for s in scenarios)
    speeds = any(s.speeds for s in scenarios)
    robot_tags = any(s.robot_tags for s in scenarios)
    header = ["trial_id"] + [f"target{k}_{axis}" for k in range(1, m + 1) for axis in ("x", "y")]
    header += [f"target{k}_release" for k in range(1, m + 1)] if releases else []
    header += [f"target{k}_tag" for k in range(1, m + 1)] if target_tags else []
    header += [f"robot{i}_speed" for i in range(1, n + 1)] if speeds else []
    header += [f"robot{i}_tags" for i in range(1, n + 1)] if robot_tags else []
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for s in scenarios:
            pad_m, pad_n = [""] * (m - s.n_targets), [""] * (n - s.n_robots)
            row = [s.scenario_id] + [v for cell in s.targets for v in cell] + [""] * (2 * (m - s.n_targets))
            if releases:
                row += [repr(float(t)) for t in s.releases] + pad_m
            if target_tags:
                row += [s.tag_of(k) for k in range(s.n_targets)] + pad_m
            if speeds:
                row += [repr(s.speed_of(i)) for i in range(s.n_robots)] + pad_n
            if robot_tags:
                row += ["|".join(sorted(s.tags_of(i))) for i in range(s.n_robots)] + pad_n
            writer.writerow(row)
    return path


def _header_columns(path: Path, header: list[str]) -> dict[tuple[str, int, str], int]:
    """Map ``(kind, index, field)`` to a column; raise naming the first bad column."""
    if not header or header[0] != "trial_id":
        raise ScenarioFileError(f"{path}: header must be trial_id,target1_x,target1_y,... got {','.join(header)!r}")
    columns: dict[tuple[str, int, str], int] = {}
    for col, name in enumerate(header[1:], start=2):
        match = _COLUMN.match(name)
        if match is None or (match[1] == "target") != (match[3] in _TARGET_FIELDS) or int(match[2]) < 1:
            raise ScenarioFileError(f"{path}: column {col} {name!r}: unknown column (expected targetK_x, targetK_y, "
                                    f"targetK_release, targetK_tag, robotI_speed or robotI_tags)")
        key = (match[1], int(match[2]), match[3])
        if key in columns:
            raise ScenarioFileError(f"{path}: column {col} {name!r}: duplicate column")
        columns[key] = col - 1
    m = max((k for kind, k, f in columns if kind == "target" and f in "xy"), default=0)
    if m == 0:
        raise ScenarioFileError(f"{path}: header must be trial_id,target1_x,target1_y,... got {','.join(header)!r}")
    for k in range(1, m + 1):
        for axis in ("x", "y"):
            if ("target", k, axis) not in columns:
                raise ScenarioFileError(f"{path}: header lacks column target{k}_{axis}")
    for kind, k, field in columns:
        if kind == "target" and k > m:
            raise ScenarioFileError(f"{path}: column target{k}_{field} has no target{k}_x/target{k}_y")
    return columns


def _cell(values: list[str], index: int | None) -> str:
    return values[index] if index is not None and index < len(values) else ""


def _parse_row(path: Path, line_no: int, values: list[str], header: list[str], columns, n_robots: int):
    """One row's ``(trial_id, targets, release_s, target_tags, speeds, robot_tags)``."""
    def number(col: int, kind):
        text = values[col]
        try:
            return kind(text)
        except ValueError:
            raise ScenarioFileError(f"{path}: row {line_no}, column {col + 1} {header[col]!r}: "
                                    f"{'non-integer' if kind is int else 'non-numeric'} value {text!r}") from None

    for col, text in enumerate(values):
        if col >= len(header) and text:
            raise ScenarioFileError(f"{path}: row {line_no}, column {col + 1}: value {text!r} beyond the header")
    if not values[0]:
        raise ScenarioFileError(f"{path}: row {line_no}, column 1 'trial_id': missing value")
    trial_id = number(0, int)
    m = max(k for kind, k, f in columns if kind == "target" and f in "xy")
    targets, present = [], []
    for k in range(1, m + 1):
        cx, cy = columns[("target", k, "x")], columns[("target", k, "y")]
        tx, ty = _cell(values, cx), _cell(values, cy)
        if not tx and not ty:
            present.append(False)
            continue
        if not tx or not ty:
            col = cx if not tx else cy
            raise ScenarioFileError(f"{path}: row {line_no}, column {col + 1} {header[col]!r}: missing value "
                                    f"(expected trial_id followed by x,y pairs)")
        if not all(present + [True]):
            raise ScenarioFileError(f"{path}: row {line_no}, column {cx + 1} {header[cx]!r}: target {k} follows an "
                                    f"empty target")
        present.append(True)
        targets.append((number(cx, int), number(cy, int)))
    if not targets:
        raise ScenarioFileError(f"{path}: row {line_no}: expected trial_id followed by x,y pairs")
    release, tags = [], []
    for k in range(1, len(targets) + 1):
        col = columns.get(("target", k, "release"))
        text = _cell(values, col)
        value = number(col, float) if text else 0.0
        if not (math.isfinite(value) and value >= 0):
            raise ScenarioFileError(f"{path}: row {line_no}, column {col + 1} {header[col]!r}: release time must be "
                                    f"a finite number >= 0, got {text!r}")
        release.append(value)
        tags.append(_cell(values, columns.get(("target", k, "tag"))))
    speeds, robot_tags = [], []
    for i in range(1, n_robots + 1):
        col = columns.get(("robot", i, "speed"))
        text = _cell(values, col)
        value = number(col, float) if text else 1.0
        if not (math.isfinite(value) and value > 0):
            raise ScenarioFileError(f"{path}: row {line_no}, column {col + 1} {header[col]!r}: speed factor must be "
                                    f"a finite number > 0, got {text!r}")
        speeds.append(value)
        text = _cell(values, columns.get(("robot", i, "tags")))
        robot_tags.append(frozenset(t.strip() for t in text.split("|") if t.strip()))
    for kind, i, field in columns:
        if kind == "robot" and i > n_robots and _cell(values, columns[(kind, i, field)]):
            col = columns[(kind, i, field)]
            raise ScenarioFileError(f"{path}: row {line_no}, column {col + 1} {header[col]!r}: the team has only "
                                    f"{n_robots} robots")
    return (trial_id, tuple(targets),
            tuple(release) if any(release) else (), tuple(tags) if any(tags) else (),
            tuple(speeds) if any(v != 1.0 for v in speeds) else (),
            tuple(robot_tags) if any(robot_tags) else ())


def read_scenarios_csv(path: str | Path, grid_size: int = NOMINAL_GRID, n_robots: int = NOMINAL_ROBOTS,
                       seed: int = NOMINAL_SEED) -> ScenarioSet:
    """Read and validate a scenario CSV.

    Raises:
        ScenarioFileError: missing file, bad header, malformed row (naming row and column),
            duplicate trial id, target outside the grid, on a start cell or repeated
            within a row, bad release time, speed factor or tag.
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioFileError(f"scenario file {str(path)!r} does not exist")
    starts = edge_even_starts(grid_size, n_robots)
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    rows = [r for r in rows if not (r and r[0].lstrip().startswith("#"))]
    if not rows:
        raise ScenarioFileError(f"{path}: empty file (expected a header trial_id,target1_x,target1_y,...)")
    header = [h.strip() for h in rows[0]]
    while header and header[-1] == "":
        header.pop()
    columns = _header_columns(path, header)
    scenarios: list[Scenario] = []
    seen_ids: set[int] = set()
    for line_no, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        values = [c.strip() for c in row]
        values += [""] * (len(header) - len(values))
        trial_id, targets, release, tags, speeds, robot_tags = _parse_row(path, line_no, values, header, columns,
                                                                         n_robots)
        if trial_id in seen_ids:
            raise ScenarioFileError(f"{path}: row {line_no}: duplicate trial_id {trial_id}")
        seen_ids.add(trial_id)
        scenario = Scenario(trial_id, grid_size, starts, targets, trial_seed(seed, trial_id), release_s=release,
                            speeds=speeds, robot_tags=robot_tags, target_tags=tags)
        try:
            scenario.validate()
        except ValueError as exc:
            raise ScenarioFileError(f"{path}: row {line_no} (trial_id {trial_id}): {exc}") from None
        scenarios.append(scenario)
    if not scenarios:
        raise ScenarioFileError(f"{path}: no trial rows")
    return ScenarioSet(grid_size, starts, tuple(scenarios), seed)
