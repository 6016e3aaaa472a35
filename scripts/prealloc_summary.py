"""Pre-allocation summary for one treatment (issue 9): viable/stable counts, median
C_term and median route costs per setting, on the paired nominal layouts.

Usage: python scripts/prealloc_summary.py [N=100] [CHANNEL=ideal] [TARGETS=10]
"""

import statistics
import sys

from mrtabench.allocators import resolve_setting
from mrtabench.prealloc import PreallocSpec, run_prealloc
from mrtabench.scenarios import generate_scenarios

SETTINGS = [("acbba", "minmax"), ("pi", "minmax"), ("hipc", "minmax"), ("dmchba", "minmax"),
            ("dga", "minmax"), ("dga", "minsum")]


def main(n=100, channel="ideal", targets=10):
    scenarios = generate_scenarios(19, 4, targets, n, 20260630).scenarios
    print(f"{n} scenarios, {targets} targets, {channel}")
    print(f"{'setting':<14}{'viable':>7}{'stable':>7}{'med C_term ms':>15}{'med rounds':>11}"
          f"{'med J_max':>10}{'med J_sum':>10}{'errors':>7}")
    for name, objective in SETTINGS:
        setting = resolve_setting(name, objective)
        records = [run_prealloc(PreallocSpec(s, setting, channel, channel)) for s in scenarios]
        stable = [r for r in records if r["stable"]]
        c_term = statistics.median(r["c_term_s"] for r in records) * 1e3
        rounds = statistics.median(r["rounds"] for r in records)
        j_max = statistics.median(r["j_max"] for r in stable) if stable else float("nan")
        j_sum = statistics.median(r["j_sum"] for r in stable) if stable else float("nan")
        errors = sum(1 for r in records if r["error"])
        print(f"{name + '/' + setting.record_objective:<14}{sum(r['viable'] for r in records):>7}"
              f"{len(stable):>7}{c_term:>15.2f}{rounds:>11}{j_max:>10}{j_sum:>10}{errors:>7}", flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(args[0]) if args else 100, args[1] if len(args) > 1 else "ideal", int(args[2]) if len(args) > 2 else 10)
