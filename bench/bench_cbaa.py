"""Median wall (and CPU) time per nominal CBAA trial, ideal and Bernoulli 0.25.

Usage: python bench/bench_cbaa.py [N_SCENARIOS=100] [ALGORITHM=cbaa]
Target (issue 2): median under 10 ms per trial on the 2-core reference machine.
CPU time is reported beside wall time because a shared machine inflates wall time.
"""

from __future__ import annotations

import statistics
import sys
import time

from mrtabench.allocators import resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial


def bench(algorithm: str = "cbaa", n: int = 100, objective: str = "minmax") -> dict[str, tuple[float, float]]:
    scenarios = nominal_scenarios(n).scenarios
    setting = resolve_setting(algorithm, objective)
    run_trial(TrialSpec(scenarios[0], setting, "ideal"))  # warm-up (Numba cache load)
    out = {}
    for channel in ("ideal", "bernoulli:0.25"):
        wall, cpu = [], []
        for scenario in scenarios:
            w0, c0 = time.perf_counter(), time.process_time()
            run_trial(TrialSpec(scenario, setting, channel))
            wall.append(time.perf_counter() - w0)
            cpu.append(time.process_time() - c0)
        out[channel] = (statistics.median(wall) * 1e3, statistics.median(cpu) * 1e3)
    return out


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    algorithm = sys.argv[2] if len(sys.argv) > 2 else "cbaa"
    for channel, (wall_ms, cpu_ms) in bench(algorithm, n).items():
        print(f"{algorithm} {channel:<15} median wall {wall_ms:6.2f} ms  median cpu {cpu_ms:6.2f} ms  (n={n})")
