"""Per-algorithm cost estimates used to order shards and to estimate campaign time.

``trial_s(g, N, M)`` scales a nominal cost (19x19 grid, 4 robots, 10 targets) by
``(N/4)^a (g/19)^b (M/10)^c``. The exponents were fitted by eye to CBAA timings over
g in {14, 19, 25, 34}, N in {4 .. 24}, M in {5 .. 100} (event count grows with team
size and grid, per-event shell work with team size). Each entry says where its number
comes from: ``measured`` entries come from ``bench/bench_campaign.py`` on the
development machine (2 cores); ``assumed`` entries are placeholders for allocators not
yet measured and are replaced by a measurement when ``--costs FILE`` (written by the
bench script) is given. Estimates only order work and print an ETA: they never change
a result.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path


@dataclass(frozen=True)
class CostModel:
    """Seconds of one trial at the nominal size, and the scaling exponents."""

    base_s: float
    source: str
    robots_exp: float = 2.0
    grid_exp: float = 1.0
    targets_exp: float = 0.5

    def trial_s(self, grid_size: int, n_robots: int, n_targets: int) -> float:
        return (self.base_s * (n_robots / 4.0) ** self.robots_exp * (grid_size / 19.0) ** self.grid_exp
                * (n_targets / 10.0) ** self.targets_exp)


COSTS: dict[str, CostModel] = {
    "cbaa": CostModel(0.012, "measured: bench_campaign.py, 19x19/4/10, core conditions"),
    "acbba": CostModel(0.030, "assumed (not measured): bundle method, ~2.5x CBAA"),
    "pi": CostModel(0.030, "assumed (not measured): bundle method, ~2.5x CBAA"),
    "hipc": CostModel(0.040, "assumed (not measured): greedy team planning per call"),
    "dmchba": CostModel(0.030, "assumed (not measured): one Hungarian solve per re-plan"),
    "dga": CostModel(0.300, "assumed (not measured): SPEC 5.6 population search, vectorised",
                     targets_exp=1.2),
}
DEFAULT_COST = CostModel(0.050, "assumed: unknown allocator")


def cost_model(algorithm: str, table: dict[str, CostModel] | None = None) -> CostModel:
    return (table or COSTS).get(algorithm, DEFAULT_COST)


def load_costs(path: str | Path) -> dict[str, CostModel]:
    """Merge a JSON ``{algorithm: {"base_s": s, ...}}`` file (from the bench script) over :data:`COSTS`."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"cost file {str(path)!r} does not exist")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path.name}: not valid JSON: {exc}") from None
    table = dict(COSTS)
    for name, entry in data.items():
        if not isinstance(entry, dict) or not isinstance(entry.get("base_s"), (int, float)):
            raise ValueError(f"{path.name}: entry {name!r} needs a numeric base_s")
        model = table.get(name, DEFAULT_COST)
        fields = {k: float(v) for k, v in entry.items() if k in ("base_s", "robots_exp", "grid_exp", "targets_exp")}
        table[name] = replace(model, source=str(entry.get("source", f"measured: {path.name}")), **fields)
    return table
