"""Per-mission time of every core setting, nominal and at 16 robots x 100 targets (issue 17).

Two workloads, each timed per setting (the nine settings of ``core``):

* **nominal**: 19x19, 4 robots, 10 targets; nominal scenario ``i`` under core
  condition ``i mod 25`` (the mix of the core campaign), ``--nominal`` scenarios;
* **large**: 19x19, 16 robots, 100 targets, ideal (the largest ``target_team`` cell),
  ``--large`` layouts.

For each it prints the mean and median wall time per mission, the mean CPU time, the
mean ``alloc_time_s`` (allocator time as the record measures it) and the mean number
of allocator calls, and extrapolates the core campaign's wall time to ``--workers``
workers from the nominal means (12,500 simulations per setting).

``--before REV`` also runs this same script against the source tree of git revision
``REV`` (a temporary ``git worktree``, imported through ``PYTHONPATH``) and prints both
side by side, so one run gives before and after on the same machine load::

    python bench/bench_speed.py --before 2462dd1              # before vs. the working tree
    python bench/bench_speed.py --before 2462dd1 --concurrent # both at once (same load)
    python bench/bench_speed.py --nominal 100 --large 3 --json speed.json

Targets on the 2-core machine (issue 17): DGA-MinMax <= 10 ms and DGA-MinSum <= 25 ms
per nominal mission, DGA <= 2 s per 16/100 mission, the other five <= 3 ms per
nominal mission, the full core campaign <= 8 min with 2 workers. Numbers depend on
machine load (the load average is printed): compare before and after of one run.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SETTINGS = (("cbaa", "minmax"), ("acbba", "minmax"), ("pi", "minmax"), ("pi", "minsum"),
            ("hipc", "minmax"), ("hipc", "minsum"), ("dmchba", "minmax"), ("dga", "minmax"),
            ("dga", "minsum"))
CORE_PER_SETTING = 12_500
LARGE = (19, 16, 100, 20261216)
#: Record columns left out of the behaviour digest: measured wall time and labels that
#: name the implementation rather than describe the trial.
UNTIMED_FREE = {"alloc_time_s", "alloc_entry_time_s", "params", "version", "implementation", "algorithm_id"}


def core_conditions() -> list[str]:
    from mrtabench.campaigns import build_plan, load_config
    plan = build_plan(load_config("core"), limit=1)
    channels = []
    for cell in plan.cells:
        channel = getattr(cell, "channel", None) or getattr(cell.condition, "channel", None)
        if channel not in channels:
            channels.append(channel)
    return channels


def make_setting(name: str, objective: str):
    """The default setting, whichever allocator-spec API this revision has."""
    import mrtabench.allocators as allocators
    for factory in ("resolve_setting", "resolve_spec", "make_spec"):
        if hasattr(allocators, factory):
            return getattr(allocators, factory)(name, objective)
    raise RuntimeError("no setting factory found in mrtabench.allocators")


def setting_key(setting) -> str:
    algorithm = getattr(setting, "name", None) or getattr(setting, "algorithm")
    return f"{algorithm}/{setting.record_objective}"


def time_missions(setting, jobs) -> dict:
    from mrtabench.sim import engine
    from mrtabench.sim.engine import TrialSpec, run_trial
    run_trial(TrialSpec(jobs[0][0], setting, jobs[0][1]))  # warm-up: imports, Numba caches
    # A timed trial first warms its (setting, channel) with one whole untimed trial
    # (engine.warm_up), once per process. Do that here, outside the clocks: otherwise the
    # first timed mission under each channel also pays a second mission (every nominal
    # mission here, as there is one per core condition), which doubled the numbers.
    warm_up = getattr(engine, "warm_up", None)
    if warm_up is not None:
        for channel in dict.fromkeys(channel for _, channel in jobs):
            warm_up(TrialSpec(jobs[0][0], setting, channel, timing=True))
    wall, cpu, alloc, calls, completed, digest = [], [], [], [], 0, hashlib.sha256()
    for scenario, channel in jobs:
        w0, c0 = time.perf_counter(), time.process_time()
        record = run_trial(TrialSpec(scenario, setting, channel, timing=True)).record
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
        alloc.append(record["alloc_time_s"])
        calls.append(record["alloc_calls"])
        completed += bool(record["completed"])
        digest.update(repr(sorted((k, v) for k, v in record.items() if k not in UNTIMED_FREE)).encode())
        if record["termination"] == "error":
            raise RuntimeError(f"{setting_key(setting)}: {record['error']}")
    return dict(mean_ms=statistics.mean(wall) * 1e3, median_ms=statistics.median(wall) * 1e3,
                cpu_ms=statistics.mean(cpu) * 1e3, alloc_ms=statistics.mean(alloc) * 1e3,
                calls=statistics.mean(calls), completed=completed, n=len(jobs), digest=digest.hexdigest()[:16])


def measure(n_nominal: int, n_large: int, only: list[str] | None) -> dict:
    import mrtabench
    from mrtabench.scenarios import generate_scenarios, nominal_scenarios
    channels = core_conditions()
    nominal = [(s, channels[i % len(channels)]) for i, s in enumerate(nominal_scenarios(n_nominal).scenarios)]
    large = [(s, "ideal") for s in generate_scenarios(*LARGE[:3], n_large, LARGE[3]).scenarios] if n_large else []
    out = dict(source=str(Path(mrtabench.__file__).parent), load_before=os.getloadavg()[0], settings={})
    for name, objective in SETTINGS:
        setting = make_setting(name, objective)
        key = setting_key(setting)
        if only and name not in only and key not in only:
            continue
        entry = {"nominal": time_missions(setting, nominal)}
        if large:
            entry["large"] = time_missions(setting, large)
        out["settings"][key] = entry
        print(f"  measured {key} ({out['source']})", file=sys.stderr, flush=True)
    out["load_after"] = os.getloadavg()[0]
    return out


def start_revision(rev: str, args):
    """Start this script against the source of ``rev`` (a temporary worktree); see :func:`finish_revision`."""
    repo = Path(__file__).resolve().parent.parent
    tmp = Path(tempfile.mkdtemp(prefix="bench_speed_"))
    tree = tmp / "tree"
    subprocess.run(["git", "-C", str(repo), "worktree", "add", "--detach", str(tree), rev], check=True,
                   capture_output=True)
    out_json = tmp / "before.json"
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    command = [sys.executable, str(Path(__file__).resolve()), "--nominal", str(args.nominal),
               "--large", str(args.large), "--json", str(out_json), "--quiet"]
    if args.only:
        command += ["--only", *args.only]
    return subprocess.Popen(command, env=env, cwd=str(tmp)), repo, tree, out_json, rev


def finish_revision(handle) -> dict:
    process, repo, tree, out_json, rev = handle
    try:
        if process.wait() != 0:
            raise RuntimeError(f"timing revision {rev} failed (exit status {process.returncode})")
        result = json.loads(out_json.read_text())
        result["revision"] = rev
        return result
    finally:
        subprocess.run(["git", "-C", str(repo), "worktree", "remove", "--force", str(tree)], capture_output=True)


def run_revision(rev: str, args) -> dict:
    """Run this script against the source of ``rev`` in a temporary worktree."""
    return finish_revision(start_revision(rev, args))


def core_minutes(result: dict, workers: int) -> float:
    return sum(e["nominal"]["mean_ms"] for e in result["settings"].values()) * CORE_PER_SETTING / 1e3 / 60 / workers


def print_table(results: list[tuple[str, dict]], workers: int) -> None:
    for workload in ("nominal", "large"):
        if not any(workload in e for _, r in results for e in r["settings"].values()):
            continue
        first = next(iter(results[0][1]["settings"].values()))[workload]
        title = ("nominal 19x19/4/10 over the 25 core conditions" if workload == "nominal"
                 else "19x19/16/100 ideal")
        print(f"\n{title} (n={first['n']} per setting): ms per mission")
        print(f"{'setting':<14}" + "".join(f"{label:>44}" for label, _ in results))
        print(f"{'':<14}" + f"{'mean':>10}{'median':>9}{'cpu':>9}{'alloc':>9}{'calls':>7}" * len(results))
        for key in results[-1][1]["settings"]:
            row = f"{key:<14}"
            for _, result in results:
                e = result["settings"].get(key, {}).get(workload)
                row += (f"{e['mean_ms']:>10.2f}{e['median_ms']:>9.2f}{e['cpu_ms']:>9.2f}{e['alloc_ms']:>9.2f}"
                        f"{e['calls']:>7.1f}" if e else f"{'-':>44}")
            print(row)
    if len(results) == 2:
        before, after = (r["settings"] for _, r in results)
        moved = [f"{key}/{w}" for key in after for w in after[key]
                 if key in before and w in before[key] and before[key][w]["digest"] != after[key][w]["digest"]]
        print("\nrecords (all columns but alloc_time_s and labels): "
              + ("identical before and after" if not moved else "DIFFER for " + ", ".join(moved)))
    for label, result in results:
        print(f"{label}: full core (112,500 sims) about {core_minutes(result, workers):.1f} min with {workers} "
              f"workers (from the nominal means); load average {result['load_before']:.2f} -> "
              f"{result['load_after']:.2f}; source {result['source']}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nominal", type=int, default=100, help="nominal scenarios per setting")
    parser.add_argument("--large", type=int, default=3, help="16x100 layouts per setting (0: skip)")
    parser.add_argument("--before", default=None, help="also time git revision REV (before)")
    parser.add_argument("--concurrent", action="store_true",
                        help="time --before at the same time as this tree (one process each), so a "
                             "shared machine's changing load hits both alike; needs 2 free cores to mean CPU time")
    parser.add_argument("--only", nargs="*", default=None, help="algorithms or setting keys to time")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--quiet", action="store_true", help="write JSON only (used for --before)")
    args = parser.parse_args(argv)
    results = []
    if args.before and args.concurrent:  # both under the same machine load (one process each)
        handle = start_revision(args.before, args)
        after = measure(args.nominal, args.large, args.only)
        results.append((f"before {args.before}", finish_revision(handle)))
    else:
        if args.before:
            results.append((f"before {args.before}", run_revision(args.before, args)))
        after = measure(args.nominal, args.large, args.only)
    if args.quiet:
        args.json.write_text(json.dumps(after, indent=1))
        return 0
    results.append(("after (this tree)", after))
    print(f"cpu count {os.cpu_count()}")
    print_table(results, args.workers)
    if args.json:
        args.json.write_text(json.dumps(dict(results), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
