"""Speed of DGA and DMCHBA (issue 4): per nominal mission, per DGA update, per DMCHBA solve.

Per mission: median over nominal scenarios (19x19, 4 robots, 10 targets, ideal) of the
whole trial's wall and CPU time and of the team allocator time ``alloc_time_s``
(``C_mission``, docs/benchmark.md, "Campaigns"; ``TrialSpec(timing=True)``). Targets:
DGA <= 200 ms per mission, DMCHBA <= 10 ms.

Per update / solve: at 10, 25 and 50 targets (19x19, 4 robots, every peer position
known), the median wall time of one 25-generation DGA update (``DGA.improve``; the
first update of a robot and a follow-up update seeded with its previous population)
and of one DMCHBA clone-Hungarian solve.

Usage: python bench/bench_dga_dmchba.py [N_SCENARIOS=100] [N_LAYOUTS=30]
CPU time is reported beside wall time because a shared machine inflates wall time.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from mrtabench.allocators import make_view, resolve_setting
from mrtabench.scenarios import generate_scenarios, nominal_scenarios
from trial_timing import time_trials

SETTINGS = (("dmchba", "minmax"), ("dga", "minmax"), ("dga", "minsum"))


def per_mission(n: int, channel: str = "ideal") -> dict:
    scenarios = nominal_scenarios(n).scenarios
    out = {}
    for name, objective in SETTINGS:
        setting = resolve_setting(name, objective)
        wall, cpu, records = time_trials(setting, scenarios, channel, timing=True)
        alloc = [r["alloc_time_s"] for r in records]
        calls = [r["alloc_calls"] for r in records]
        out[f"{name}/{setting.record_objective}"] = tuple(
            statistics.median(v) * 1e3 for v in (wall, cpu, alloc)) + (statistics.mean(calls),)
    return out


def _view(scenario, robot_id=0):
    targets = tuple(sorted(scenario.targets))
    peers = {r: c for r, c in enumerate(scenario.starts) if r != robot_id}
    cell = scenario.starts[robot_id]
    return make_view(robot_id=robot_id, n_robots=scenario.n_robots, grid_size=scenario.grid_size, time_s=0.0,
                     cell=cell, heading=1, start_cell=cell, active_targets=targets, quarantined=(),
                     valid_targets=targets, peer_positions=peers)


def per_update(n_targets: int, n_layouts: int) -> tuple[float, float, float]:
    """Median ms of a first DGA update, a follow-up DGA update and a DMCHBA solve."""
    layouts = generate_scenarios(19, 4, n_targets, n_layouts, 777).scenarios
    first, again, solve = [], [], []
    for scenario in layouts:
        view = _view(scenario)
        dga = resolve_setting("dga", "minmax").build()
        dga.setup(0, 4, "minmax", np.random.default_rng(scenario.seed))
        t0 = time.perf_counter()
        dga.improve(view)
        t1 = time.perf_counter()
        dga.improve(view)
        t2 = time.perf_counter()
        first.append(t1 - t0)
        again.append(t2 - t1)
        dmchba = resolve_setting("dmchba").build()
        dmchba.setup(0, 4, "shared", np.random.default_rng(0))
        t0 = time.perf_counter()
        dmchba.solve(view)
        solve.append(time.perf_counter() - t0)
    return tuple(statistics.median(v) * 1e3 for v in (first, again, solve))


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    n_layouts = int(sys.argv[2]) if len(sys.argv) > 2 else 30
    per_update(10, 2)  # warm-up
    print(f"per nominal mission (ideal, n={n}): median wall / cpu / alloc_time_s, mean allocator calls")
    for key, (wall, cpu, alloc, calls) in per_mission(n).items():
        print(f"  {key:<14} wall {wall:7.2f} ms   cpu {cpu:7.2f} ms   alloc {alloc:7.2f} ms   calls {calls:6.1f}")
    print(f"per update (19x19, 4 robots, n={n_layouts} layouts): median ms")
    for n_targets in (10, 25, 50):
        first, again, solve = per_update(n_targets, n_layouts)
        print(f"  {n_targets:>2} targets: DGA 25-generation update {first:6.3f} ms (first), {again:6.3f} ms "
              f"(seeded with the previous population); DMCHBA solve {solve:6.3f} ms")


if __name__ == "__main__":
    main()
