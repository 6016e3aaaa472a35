"""Runtime of the exact references on the 500 nominal scenarios (issue 8), and how close
the heuristic path (forced with ``exact_limit=0``) comes to the optimum (its
lower bound solving 8 of the 10 targets exactly).

Usage: ``python bench/bench_reference.py [--trials 500] [--heuristic 100]``
"""

from __future__ import annotations

import argparse
import statistics
import time

from mrtabench.reference import solve_references
from mrtabench.scenarios import nominal_scenarios


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--trials", type=int, default=500)
    parser.add_argument("--heuristic", type=int, default=100, help="scenarios also solved by the heuristic")
    args = parser.parse_args()
    scenarios = nominal_scenarios(args.trials).scenarios
    clock = time.perf_counter()
    solve_references(scenarios[0].starts, scenarios[0].targets)
    first_s = time.perf_counter() - clock
    times, exact = [], []
    clock = time.perf_counter()
    for s in scenarios:
        start = time.perf_counter()
        exact.append(solve_references(s.starts, s.targets))
        times.append(time.perf_counter() - start)
    total_s = time.perf_counter() - clock
    print(f"first call (JIT compile or cache load): {first_s:.3f} s")
    print(f"exact, both objectives, {len(scenarios)} nominal scenarios: total {total_s:.3f} s; "
          f"per scenario mean {1e3 * statistics.mean(times):.2f} ms, median {1e3 * statistics.median(times):.2f} ms, "
          f"max {1e3 * max(times):.2f} ms")
    j_max = [r.j_max for r in exact]
    j_sum = [r.j_sum for r in exact]
    print(f"J_max* mean {statistics.mean(j_max):.2f} (min {min(j_max)}, max {max(j_max)}); "
          f"J_sum* mean {statistics.mean(j_sum):.2f} (min {min(j_sum)}, max {max(j_sum)})")
    if args.heuristic:
        subset = scenarios[:args.heuristic]
        clock = time.perf_counter()
        heur = [solve_references(s.starts, s.targets, exact_limit=0, bound_subset=8) for s in subset]
        h_s = time.perf_counter() - clock
        for objective in ("minmax", "minsum"):
            ratios = [h[objective].value / e[objective].value for h, e in zip(heur, exact)]
            bounds = [e[objective].value / h[objective].lower_bound for h, e in zip(heur, exact)]
            print(f"heuristic {objective}: optimal in {sum(r == 1 for r in ratios)}/{len(ratios)}, "
                  f"mean value/opt {statistics.mean(ratios):.4f}, max {max(ratios):.4f}; "
                  f"mean opt/lower bound {statistics.mean(bounds):.4f}, max {max(bounds):.4f}")
        print(f"heuristic + bounds on {len(subset)} scenarios: {h_s:.2f} s")


if __name__ == "__main__":
    main()
