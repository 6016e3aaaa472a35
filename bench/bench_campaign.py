"""Campaign throughput: simulations per second per setting, and the full core wall time.

Part 1 times every registered setting of the ``core`` campaign in this process (one
thread) on nominal scenarios spread over the 25 core conditions, and extrapolates the
full campaign (12,500 simulations per setting) to ``--workers`` workers by dividing
the CPU total by the worker count. Part 2 (``--limit K``) runs the real ``core``
campaign with the first K scenario ids of every cell through the runner (process pool,
``--workers`` workers, Parquet store) and scales its measured wall time by 500 / K.

    python bench/bench_campaign.py --trials 25                # part 1 only
    python bench/bench_campaign.py --trials 25 --limit 25     # + a measured 5% run (5,625 sims)
    python bench/bench_campaign.py --write-costs costs.json   # for 'mrtabench plan core --costs costs.json'

Numbers depend on machine load: run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from mrtabench.allocators import ALLOCATORS
from mrtabench.campaigns import build_plan, load_config
from mrtabench.campaigns.runner import run_campaign

CORE_PER_SETTING = 12_500


def time_settings(trials: int) -> dict[str, dict]:
    """Serial seconds per simulation for every registered core setting."""
    from mrtabench.campaigns.worker import run_planned
    from mrtabench.campaigns import get_trial_kind
    plan = build_plan(load_config("core"), only=ALLOCATORS.names(), limit=trials)
    kind = get_trial_kind("async")
    by_setting: dict[str, list] = {}
    for cell in plan.cells:
        by_setting.setdefault(cell.setting.key, []).append(cell)
    out = {}
    for key, cells in by_setting.items():
        trials_run = []
        for i in range(trials):  # scenario i under condition i mod 25: every condition, distinct scenarios
            cell = cells[i % len(cells)]
            shard = next(s for s in plan.shards if s.cell is cell)
            task = plan.task(shard)
            trials_run.append(next(t for t in task.trials if t.payload.scenario.scenario_id == i))
        run_planned(kind, trials_run[0])  # warm-up (imports, JIT)
        started = time.perf_counter()
        events = 0
        for trial in trials_run:
            events += run_planned(kind, trial)["records"][0]["events"]
        elapsed = time.perf_counter() - started
        out[key] = dict(algorithm=cells[0].setting.name, s_per_sim=elapsed / trials,
                        sims_per_s=trials / elapsed, events_per_sim=events / trials, trials=trials)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=25, help="simulations timed per setting (part 1)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--limit", type=int, default=None, help="also run core with --limit K (part 2)")
    parser.add_argument("--out", type=Path, default=None, help="results directory for part 2 (default: temporary)")
    parser.add_argument("--write-costs", type=Path, default=None, help="write per-algorithm base_s JSON")
    parser.add_argument("--json", type=Path, default=None, help="write all numbers as JSON")
    args = parser.parse_args(argv)

    print(f"registered allocators: {', '.join(ALLOCATORS.names())}; cpu count {os.cpu_count()}; "
          f"load average {os.getloadavg()[0]:.2f}")
    timings = time_settings(args.trials)
    total_cpu = 0.0
    print(f"\n{'setting':<22} {'sims/s':>8} {'ms/sim':>8} {'events':>7} {'core CPU':>10}")
    for key, t in timings.items():
        cpu = t["s_per_sim"] * CORE_PER_SETTING
        total_cpu += cpu
        print(f"{key:<22} {t['sims_per_s']:>8.1f} {t['s_per_sim'] * 1000:>8.2f} {t['events_per_sim']:>7.0f} "
              f"{cpu / 60:>8.1f} min")
    n_sims = CORE_PER_SETTING * len(timings)
    extrapolated = total_cpu / args.workers
    print(f"\ncore with these {len(timings)} settings: {n_sims:,} sims, {total_cpu / 3600:.2f} h CPU, "
          f"extrapolated {extrapolated / 60:.1f} min wall with {args.workers} workers "
          f"(target for all 112,500: <= 60 min)")
    report = dict(timings=timings, core_sims=n_sims, core_cpu_s=total_cpu, workers=args.workers,
                  extrapolated_wall_s=extrapolated, load_average=os.getloadavg()[0])

    if args.write_costs:
        costs = {}
        for key, t in timings.items():  # key algorithm/record_objective[/params]: keep the first two
            algorithm, objective = key.split("/")[:2]
            name = algorithm if objective == "shared" else f"{algorithm}/{objective}"
            costs[name] = {"base_s": t["s_per_sim"], "source": "measured: bench_campaign.py"}
        args.write_costs.write_text(json.dumps(costs, indent=1))
        print(f"wrote {args.write_costs}")

    if args.limit:
        out = args.out or Path(tempfile.mkdtemp(prefix="bench_core_"))
        config = load_config("core")
        started = time.perf_counter()
        summary = run_campaign(config, out, workers=args.workers, limit=args.limit, only=ALLOCATORS.names(),
                               progress=sys.stderr.isatty())
        wall = time.perf_counter() - started
        scale = 500 / args.limit
        print(f"\nmeasured: core --limit {args.limit}: {summary.ran_trials:,} sims in {wall:.1f} s "
              f"({summary.ran_trials / wall:.1f} sims/s, {args.workers} workers, errors {summary.errors}, "
              f"incomplete {summary.incomplete}) -> full core about {wall * scale / 60:.1f} min; results in {out}")
        report.update(measured_limit=args.limit, measured_sims=summary.ran_trials, measured_wall_s=wall,
                      measured_full_core_s=wall * scale, measured_out=str(out))
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
