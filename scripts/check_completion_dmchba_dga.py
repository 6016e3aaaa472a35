"""Completion check of DMCHBA and DGA on the nominal core scenarios (issue 4).

Runs the nominal scenarios (19x19, 4 robots, 10 targets) under ideal and Bernoulli 0.7
communication: DMCHBA (shared setting) on all 500 core scenarios, DGA (MinMax and
MinSum settings) on the first 100 by default. Counts incomplete trials (with their
termination reasons) and reports mean ``s_max`` / ``s_sum``, duplicate visits, stall
recoveries and allocator calls per setting and channel.

Usage:
    python scripts/check_completion_dmchba_dga.py [--dmchba 500] [--dga 100] [--workers 1]
        [--channels ideal,bernoulli:0.7]

Exit status 1 when any trial is incomplete.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor

from mrtabench.allocators import resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial

CHANNELS = ("ideal", "bernoulli:0.7")


def run_block(job):
    """All scenarios of one (setting, channel) cell; returns slim records."""
    name, objective, channel, n_scenarios = job
    setting = resolve_setting(name, objective)
    rows = []
    for scenario in nominal_scenarios(n_scenarios).scenarios:
        record = run_trial(TrialSpec(scenario, setting, channel)).record
        rows.append(record)
    return name, setting.record_objective, channel, rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dmchba", type=int, default=500, help="DMCHBA scenarios (0 to skip)")
    parser.add_argument("--dga", type=int, default=100, help="DGA scenarios per objective (0 to skip)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--channels", default=",".join(CHANNELS))
    args = parser.parse_args(argv)
    if args.dmchba < 0 or args.dga < 0 or args.workers < 1:
        parser.error("scenario counts must be >= 0 and --workers positive")
    channels = [c.strip() for c in args.channels.split(",") if c.strip()]
    jobs = []
    for channel in channels:
        if args.dmchba:
            jobs.append(("dmchba", "minmax", channel, args.dmchba))
        if args.dga:
            jobs += [("dga", "minmax", channel, args.dga), ("dga", "minsum", channel, args.dga)]
    if args.workers == 1:
        results = list(map(run_block, jobs))
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            results = list(pool.map(run_block, jobs))
    incomplete = 0
    print(f"{'method':<7}{'objective':<9}{'channel':<16}{'trials':>7}{'incomplete':>11}{'mean s_max':>12}"
          f"{'mean s_sum':>12}{'dup/trial':>10}{'stalls':>8}{'calls/trial':>12}{'m_alloc':>9}")
    for name, objective, channel, rows in results:
        bad = [r for r in rows if not r["completed"]]
        incomplete += len(bad)
        print(f"{name:<7}{objective:<9}{channel:<16}{len(rows):>7}{len(bad):>11}"
              f"{statistics.mean(r['s_max'] for r in rows):>12.2f}"
              f"{statistics.mean(r['s_sum'] for r in rows):>12.2f}"
              f"{statistics.mean(r['duplicate_visits'] for r in rows):>10.2f}"
              f"{sum(r['stall_recoveries'] for r in rows):>8d}"
              f"{statistics.mean(r['alloc_calls'] for r in rows):>12.1f}"
              f"{statistics.mean(r['m_alloc'] for r in rows):>9.1f}", flush=True)
        for r in bad:
            print(f"    incomplete: scenario {r['scenario_id']} ({r['termination']}) {r.get('error', '')[:200]}")
    print(f"incomplete trials in total: {incomplete} of {sum(len(rows) for *_, rows in results)}")
    return 1 if incomplete else 0


if __name__ == "__main__":
    sys.exit(main())
