"""Completion check of the consensus allocators on the nominal core scenarios (issue 3).

Runs the 500 nominal scenarios (19x19, 4 robots, 10 targets) for ACBBA (shared
setting) and PI / HIPC (MinMax and MinSum settings) under ideal, Bernoulli 0.7,
Gilbert-Elliott 0.7 and Rayleigh -32.58 dBm, counts incomplete trials (with their
termination reasons) and reports mean ``s_max`` / ``s_sum`` per method and channel.

Usage:
    python scripts/check_completion_consensus.py [--scenarios 500] [--workers 1]
        [--methods acbba,pi,hipc] [--channels ideal,bernoulli:0.7,...] [--csv out.csv]

Exit status 1 when any trial is incomplete, so the script can gate a change.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor

from mrtabench.allocators import get_allocator, resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial

CHANNELS = ("ideal", "bernoulli:0.7", "gilbert_elliott:0.7", "rayleigh:-32.58")
METHODS = ("acbba", "pi", "hipc")
FIELDS = ("algorithm", "objective", "comm_model", "channel", "scenario_id", "completed", "termination",
          "s_max", "s_sum", "m_alloc", "duplicate_visits", "stall_recoveries", "events", "error")


def settings(methods):
    for name in methods:
        objectives = ("minmax", "minsum") if get_allocator(name).objective_specific else ("minmax",)
        for objective in objectives:
            yield resolve_setting(name, objective)


def run_block(args):
    """All scenarios of one (setting, channel) cell; returns the slim records."""
    setting, channel, n_scenarios = args
    rows = []
    for scenario in nominal_scenarios(n_scenarios).scenarios:
        record = run_trial(TrialSpec(scenario, setting, channel)).record
        rows.append({k: record.get(k) for k in FIELDS if k in record} | {"channel": channel})
    return setting.name, setting.record_objective, channel, rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=500)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--channels", default=",".join(CHANNELS))
    parser.add_argument("--csv", default=None, help="write every slim trial record to this CSV")
    args = parser.parse_args(argv)
    if args.scenarios < 1 or args.workers < 1:
        parser.error("--scenarios and --workers must be positive")
    methods = [m.strip().lower() for m in args.methods.split(",") if m.strip()]
    channels = [c.strip() for c in args.channels.split(",") if c.strip()]
    jobs = [(s, c, args.scenarios) for s in settings(methods) for c in channels]
    if args.workers == 1:
        results = map(run_block, jobs)
    else:
        pool = ProcessPoolExecutor(args.workers)
        results = pool.map(run_block, jobs)
    all_rows, incomplete_total = [], 0
    print(f"{'method':<7}{'objective':<9}{'channel':<22}{'trials':>7}{'incomplete':>11}"
          f"{'mean s_max':>12}{'mean s_sum':>12}{'dup/trial':>10}{'stalls':>8}")
    for name, objective, channel, rows in results:
        bad = [r for r in rows if not r["completed"]]
        incomplete_total += len(bad)
        print(f"{name:<7}{objective:<9}{channel:<22}{len(rows):>7}{len(bad):>11}"
              f"{statistics.mean(r['s_max'] for r in rows):>12.2f}"
              f"{statistics.mean(r['s_sum'] for r in rows):>12.2f}"
              f"{statistics.mean(r['duplicate_visits'] for r in rows):>10.2f}"
              f"{sum(r['stall_recoveries'] for r in rows):>8d}", flush=True)
        for r in bad:
            print(f"    incomplete: scenario {r['scenario_id']} ({r['termination']}) {r.get('error', '')[:200]}")
        all_rows.extend(rows)
    if args.workers > 1:
        pool.shutdown()
    if args.csv:
        with open(args.csv, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=FIELDS)
            writer.writeheader()
            writer.writerows(all_rows)
    print(f"incomplete trials in total: {incomplete_total} of {len(all_rows)}")
    return 1 if incomplete_total else 0


if __name__ == "__main__":
    sys.exit(main())
