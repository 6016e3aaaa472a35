"""Per-trial cost of a 40-arrival Poisson trial for each allocator (issue 15).

Layouts: 19x19, 4 edge-even robots, 40 targets drawn by the nominal rule (seed 20260630),
released by ``poisson:RATE`` (default 0.2 per second: a 200 s horizon), ideal channel,
instant announcements. For each of the nine settings, the median over ``N`` scenarios
of the whole trial's wall and CPU time, with the median mission time and mean wait so a
reader sees what the cost bought. A warm-up trial loads the Numba caches first.

Usage: python bench/bench_dynamic.py [N_SCENARIOS=10] [RATE=0.2]
Report ``uptime`` with the numbers: a shared machine inflates wall time.
"""

from __future__ import annotations

import os
import statistics
import sys

from mrtabench.allocators import resolve_setting
from mrtabench.scenarios import generate_scenarios
from mrtabench.scenarios.dynamic import apply_dynamics
from trial_timing import time_trials

SETTINGS = (("cbaa", "minmax"), ("acbba", "minmax"), ("dmchba", "minmax"), ("pi", "minmax"), ("pi", "minsum"),
            ("hipc", "minmax"), ("hipc", "minsum"), ("dga", "minmax"), ("dga", "minsum"))


def main(n: int = 10, rate: float = 0.2) -> None:
    scenarios = apply_dynamics(generate_scenarios(19, 4, 40, n), f"poisson:{rate}").scenarios
    print(f"40-arrival Poisson trials (rate {rate}/s, horizon {40 / rate:g} s), {n} scenarios, ideal; "
          f"load {os.getloadavg()[0]:.1f}")
    print(f"{'setting':<14}{'wall ms':>10}{'CPU ms':>10}{'mission s':>11}{'wait s':>9}{'completed':>11}")
    for name, objective in SETTINGS:
        setting = resolve_setting(name, objective)
        wall, cpu, records = time_trials(setting, scenarios, "ideal")
        done = sum(bool(r["completed"]) for r in records)
        print(f"{name + '/' + setting.record_objective:<14}{statistics.median(wall) * 1e3:>10.0f}"
              f"{statistics.median(cpu) * 1e3:>10.0f}"
              f"{statistics.median(r['mission_time_s'] for r in records):>11.1f}"
              f"{statistics.mean(r['wait_mean_s'] for r in records):>9.1f}{done:>8}/{n}")


if __name__ == "__main__":
    main(*(int(sys.argv[1]) if len(sys.argv) > 1 else 10,), *((float(sys.argv[2]),) if len(sys.argv) > 2 else ()))
