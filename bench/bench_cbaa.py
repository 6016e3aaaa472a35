"""Median wall (and CPU) time per nominal CBAA trial, ideal and Bernoulli 0.25.

Usage: python bench/bench_cbaa.py [N_SCENARIOS=100] [ALGORITHM=cbaa]
Target (issue 2): median under 10 ms per trial on the 2-core reference machine.
CPU time is reported beside wall time because a shared machine inflates wall time.
"""

from __future__ import annotations

import sys

from mrtabench.allocators import resolve_setting
from mrtabench.scenarios import nominal_scenarios
from trial_timing import median_ms


def bench(algorithm: str = "cbaa", n: int = 100, objective: str = "minmax") -> dict[str, tuple[float, float]]:
    return median_ms(resolve_setting(algorithm, objective), nominal_scenarios(n).scenarios,
                     ("ideal", "bernoulli:0.25"))


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    algorithm = sys.argv[2] if len(sys.argv) > 2 else "cbaa"
    for channel, (wall_ms, cpu_ms) in bench(algorithm, n).items():
        print(f"{algorithm} {channel:<15} median wall {wall_ms:6.2f} ms  median cpu {cpu_ms:6.2f} ms  (n={n})")
