"""Time the analysis and the report on a synthetic campaign of core size.

Synthetic records (``mrtabench.analysis.synthetic``) with the core campaign's design:
nine settings x 500 scenarios x (ideal + 24 degraded conditions) = 112,500 records.
Usage::

    python bench/bench_analysis.py                  # core size, 10,000 resamples
    python bench/bench_analysis.py --scenarios 100 --n-boot 2000 --report /tmp/r.html
"""

from __future__ import annotations

import argparse
import resource
import time

from mrtabench.analysis.config import AnalysisConfig
from mrtabench.analysis.run import analyse
from mrtabench.analysis.synthetic import synthetic_prealloc, synthetic_trials


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=500)
    parser.add_argument("--n-boot", type=int, default=10_000)
    parser.add_argument("--report", default=None, help="also write the report here and time it")
    args = parser.parse_args()
    t0 = time.perf_counter()
    trials = synthetic_trials(n_scenarios=args.scenarios, families=("bernoulli", "gilbert_elliott", "rayleigh"),
                              slopes={"hipc": 0.004, "dga": -0.002}, factors={"pi": 1.05}, noise_sd=0.1)
    prealloc = synthetic_prealloc(n_scenarios=100)
    t1 = time.perf_counter()
    analysis = analyse(trials, prealloc, AnalysisConfig(n_boot=args.n_boot))
    t2 = time.perf_counter()
    stats = analysis.stats_table()
    print(f"records: {len(trials)} trials, {len(prealloc)} pre-allocation (built in {t1 - t0:.1f} s)")
    print(f"analyse: {t2 - t1:.1f} s for {len(stats)} tests, n_boot={args.n_boot}")
    if args.report:
        from mrtabench.analysis.report import build_report
        page = build_report(analysis, args.report, [{"campaign": "bench-synthetic"}])
        t3 = time.perf_counter()
        print(f"report: {t3 - t2:.1f} s ({len(page.figures)} figures, {page.n_tables} tables) -> {args.report}")
    print(f"peak RSS: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
