"""Calibrate shell + CBAA against the published study on the 500 nominal layouts.

Study reference (issue 2): CBAA mean s_max ~ 23.0, s_sum ~ 76.8 under ideal delivery;
~ 25.5 / 94.8 under Bernoulli 0.25.
"""

import statistics
import sys

from mrtabench.allocators import resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial

REFERENCE = {"ideal": (23.0, 76.8), "bernoulli:0.25": (25.5, 94.8)}


def main(n: int = 500, algorithm: str = "cbaa") -> None:
    scenarios = nominal_scenarios(n).scenarios
    setting = resolve_setting(algorithm)
    for channel, (ref_max, ref_sum) in REFERENCE.items():
        records = [run_trial(TrialSpec(s, setting, channel)).record for s in scenarios]
        done = [r for r in records if r["completed"]]
        s_max = statistics.fmean(r["s_max"] for r in done)
        s_sum = statistics.fmean(r["s_sum"] for r in done)
        dup = statistics.fmean(r["duplicate_visits"] for r in done)
        m_step = statistics.fmean(r["m_step"] for r in done)
        cp = statistics.fmean(r["collision_preventions"] for r in done)
        print(f"{algorithm} {channel:<15} n={len(records)} complete={len(done)} "
              f"s_max={s_max:.2f} ({100 * (s_max / ref_max - 1):+.1f}% vs {ref_max}) "
              f"s_sum={s_sum:.2f} ({100 * (s_sum / ref_sum - 1):+.1f}% vs {ref_sum}) "
              f"dup={dup:.2f} m_step={m_step:.2f} collision_prev={cp:.2f}", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 500)
