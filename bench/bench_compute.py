"""Effect of compute-aware timing on nominal missions (issue 8).

Usage: ``python bench/bench_compute.py [N_SCENARIOS=20] [CHANNEL=bernoulli:0.25]``

Per registered allocator: mean mission time, S_max, allocator calls and simulated
thinking time under ``off``, two deterministic cost models and measured wall time x 20
(an embedded CPU twenty times slower than this host; not reproducible). Also checks
that the modeled runs repeat bit-identically.
"""

from __future__ import annotations

import statistics
import sys

from mrtabench.allocators import ALLOCATORS, resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.compute import parse_compute
from mrtabench.sim.engine import TrialSpec, run_trial

MODELS = ("off", "modeled:0.05,0.001", "modeled:0.5,0.01", "measured:20")


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    channel = sys.argv[2] if len(sys.argv) > 2 else "bernoulli:0.25"
    scenarios = nominal_scenarios(n).scenarios
    print(f"{n} nominal scenarios, {channel}")
    print(f"{'algorithm':<9} {'compute':<20} {'mission_s':>9} {'s_max':>6} {'calls':>6} {'think_s':>8} {'done':>5}")
    for name in ALLOCATORS.names():
        setting = resolve_setting(name, "minmax")
        for text in MODELS:
            model = parse_compute(text)
            records = [run_trial(TrialSpec(s, setting, channel, compute=model)).record for s in scenarios]
            if text.startswith("modeled"):
                again = [run_trial(TrialSpec(s, setting, channel, compute=model)).record for s in scenarios[:3]]
                same = all({k: v for k, v in a.items() if k != "alloc_time_s"} ==
                           {k: v for k, v in b.items() if k != "alloc_time_s"} for a, b in zip(records, again))
                assert same, f"{name} {text}: modeled records differ between runs"
            done = [r for r in records if r["completed"]]
            print(f"{name:<9} {text:<20} {statistics.mean(r['mission_time_s'] for r in done):9.2f} "
                  f"{statistics.mean(r['s_max'] for r in done):6.2f} {statistics.mean(r['alloc_calls'] for r in records):6.1f} "
                  f"{statistics.mean(r['compute_delay_s'] for r in records):8.2f} {len(done):>5}")


if __name__ == "__main__":
    main()
