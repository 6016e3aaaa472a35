"""Median wall (and CPU) time per nominal trial for ACBBA, PI and HIPC (issue 3).

Each setting (ACBBA shared; PI and HIPC with MinMax and MinSum depths) runs the first
N nominal scenarios (19x19, 4 robots, 10 targets) under ideal and Bernoulli 0.25.
Target: median under 15 ms per trial on the 2-core reference machine. CPU time is
reported beside wall time because a shared machine inflates wall time.

Usage: python bench/bench_consensus.py [N_SCENARIOS=100] [--profile SETTING]
    --profile acbba/minmax prints the cProfile top functions of that setting's runs.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

from mrtabench.allocators import get_allocator, resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial
from trial_timing import median_ms

METHODS = ("acbba", "pi", "hipc")
CHANNELS = ("ideal", "bernoulli:0.25")
TARGET_MS = 15.0


def settings():
    for name in METHODS:
        for objective in (("minmax", "minsum") if get_allocator(name).objective_specific else ("minmax",)):
            yield resolve_setting(name, objective)


def bench_setting(setting, scenarios) -> dict[str, tuple[float, float]]:
    return median_ms(setting, scenarios, CHANNELS)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n", nargs="?", type=int, default=100)
    parser.add_argument("--profile", default=None, help="NAME/OBJECTIVE to profile, e.g. hipc/minsum")
    args = parser.parse_args()
    scenarios = nominal_scenarios(max(args.n, 1)).scenarios[:args.n]
    if args.profile:
        name, _, objective = args.profile.partition("/")
        setting = resolve_setting(name, objective or "minmax")
        profiler = cProfile.Profile()
        profiler.enable()
        for channel in CHANNELS:
            for scenario in scenarios:
                run_trial(TrialSpec(scenario, setting, channel))
        profiler.disable()
        pstats.Stats(profiler).sort_stats("tottime").print_stats(20)
        return
    worst = 0.0
    for setting in settings():
        for channel, (wall_ms, cpu_ms) in bench_setting(setting, scenarios).items():
            worst = max(worst, wall_ms)
            print(f"{setting.name:<6}{setting.record_objective:<8}depth={setting.param_dict['depth']:<3}"
                  f"{channel:<16}median wall {wall_ms:6.2f} ms  median cpu {cpu_ms:6.2f} ms  (n={args.n})",
                  flush=True)
    verdict = "meets" if worst < TARGET_MS else "misses"
    print(f"worst median wall {worst:.2f} ms: {verdict} the {TARGET_MS:.0f} ms target")


if __name__ == "__main__":
    main()
