"""Measure how the quarantine jitter changes nominal records (issue 13, symmetric back-off).

Runs every golden setting on the first K nominal scenarios under the given channels
with ``quarantine_jitter`` 0 (bare 5/15/45/120 s durations) and with the default, and
prints how many records differ and by how much (S_sum, S_max, completion).

    .venv/bin/python scripts/quarantine_jitter_effect.py --scenarios 20 --channels ideal,bernoulli:0.25
"""

from __future__ import annotations

import argparse

import numpy as np

from mrtabench.allocators import resolve_setting
from mrtabench.golden import GOLDEN_SETTINGS
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.config import ShellConfig
from mrtabench.sim.engine import TrialSpec, run_trial


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=20)
    parser.add_argument("--channels", default="ideal,bernoulli:0.25")
    args = parser.parse_args()
    scenarios = nominal_scenarios(args.scenarios).scenarios
    bare = ShellConfig(quarantine_jitter=0.0)
    for channel in args.channels.split(","):
        n = changed = 0
        d_sum, d_max, completed = [], [], [0, 0]
        for name, objective in GOLDEN_SETTINGS:
            setting = resolve_setting(name, objective)
            for scenario in scenarios:
                a = run_trial(TrialSpec(scenario, setting, channel, shell=bare)).record
                b = run_trial(TrialSpec(scenario, setting, channel)).record
                n += 1
                completed[0] += bool(a["completed"])
                completed[1] += bool(b["completed"])
                if any(a[k] != b[k] for k in ("s_sum", "s_max", "m_sum", "events", "completed")):
                    changed += 1
                    d_sum.append(b["s_sum"] - a["s_sum"])
                    d_max.append(b["s_max"] - a["s_max"])
        mean = lambda v: float(np.mean(v)) if v else 0.0  # noqa: E731
        print(f"{channel}: {changed}/{n} records differ; completed {completed[0]} -> {completed[1]}; "
              f"mean change over all records: S_sum {sum(d_sum) / n:+.3f}, S_max {sum(d_max) / n:+.3f} "
              f"(over the changed ones: S_sum {mean(d_sum):+.2f}, S_max {mean(d_max):+.2f})")


if __name__ == "__main__":
    main()
