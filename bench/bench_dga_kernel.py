"""DGA's GA kernel before and after, interleaved in one process (issue 17).

Timing on a shared 2-core machine drifts by 30-50 % from minute to minute, so two
separate runs cannot tell a 20 % change from noise. This bench loads ``dga/fast.py`` of
git revision ``REV`` beside the working tree's and alternates between them:

* **kernel**: the ``fast.finish`` calls (random fill plus 25 generations) of ``N`` nominal
  DGA missions are captured once, checked to give identical outputs with both kernels,
  then replayed through each kernel in turn, ``--rounds`` times;
* **mission**: the same missions (ideal channel; nominal, or 16 x 100 with ``--large``) run whole, with DGA's search using the one
  kernel or the other (``search.fast`` swapped), alternating batches.

Both print the per-round times and their best and median. The ``before`` module is
imported as ``mrtabench.allocators.dga._fast_before``, so its relative imports
(``.ops``) resolve to the working tree: this compares kernels whose ``ops`` constants
agree, which is the case for every revision since the kernels were written. The first
run compiles the ``before`` kernel (~20 s; cached under a temporary directory).

Usage::

    python bench/bench_dga_kernel.py --before a7d9d30 [--objective minmax] [--missions 20] [--rounds 5]
    python bench/bench_dga_kernel.py --before a7d9d30 --large --missions 1 --rounds 3
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import mrtabench.allocators.dga as dga_package
from mrtabench.allocators import resolve_setting
from mrtabench.allocators.dga import fast as fast_now
from mrtabench.allocators.dga import search
from mrtabench.scenarios import generate_scenarios, nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial

KERNEL_PATH = "src/mrtabench/allocators/dga/fast.py"
#: ``--large``: bench_speed.py's large cell (19x19, 16 robots, 100 targets) and its layout seed.
LARGE = (19, 16, 100, 20261216)


def load_revision_kernel(rev: str, workdir: Path):
    """``dga/fast.py`` of ``rev`` as a module beside the working tree's."""
    root = Path(dga_package.__file__).resolve().parents[3]
    source = subprocess.run(["git", "-C", str(root), "show", f"{rev}:{KERNEL_PATH}"], check=True,
                            capture_output=True, text=True).stdout
    path = workdir / "fast_before.py"
    path.write_text(source)
    name = f"{dga_package.__name__}._fast_before"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


class WithFallback:
    """A revision's kernel module whose functions added after it (issue 17's
    ``challenge_bounded_into``, ``prepare_batches``, ``greedy_seed_by_slot``) come from the
    working tree's, so the mission mode runs whatever the search calls."""

    def __init__(self, module):
        self.module = module

    def __getattr__(self, name):
        return getattr(self.module, name) if hasattr(self.module, name) else getattr(fast_now, name)


def missions(objective: str, n: int, large: bool = False) -> list[TrialSpec]:
    setting = resolve_setting("dga", objective)
    scenarios = generate_scenarios(*LARGE[:3], n, LARGE[3]) if large else nominal_scenarios(n)
    return [TrialSpec(s, setting, "ideal") for s in scenarios.scenarios]


def capture_finish_calls(specs) -> list[tuple]:
    """The arguments of every ``fast.finish`` call the missions make (copied)."""
    calls = []

    class Recorder:
        def __getattr__(self, name):
            return getattr(fast_now, name)

        @staticmethod
        def finish(*args):
            calls.append(tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args))
            return fast_now.finish(*args)

    search.fast = Recorder()
    try:
        for spec in specs:
            run_trial(spec)
    finally:
        search.fast = fast_now
    return calls


def same_outputs(kernels, calls) -> bool:
    for args in calls:
        outs = [k.finish(*args) for k in kernels]
        if not all(np.array_equal(a, b) for a, b in zip(outs[0], outs[1])):
            return False
    return True


def alternate(labels, run_once, rounds: int) -> dict[str, list[float]]:
    """``run_once(label)`` seconds, the labels in turn (the order flips every round)."""
    times = {label: [] for label in labels}
    for r in range(rounds):
        for label in (labels if r % 2 == 0 else labels[::-1]):
            times[label].append(run_once(label))
    return times


def report(title: str, times: dict[str, list[float]], unit: str) -> None:
    print(title)
    for label, values in times.items():
        print(f"  {label:7s} " + " ".join(f"{v:8.1f}" for v in values)
              + f"   best {min(values):8.1f}  median {statistics.median(values):8.1f} {unit}")
    before, after = (min(v) for v in times.values())
    print(f"  after / before (best): {after / before:.2f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--before", required=True, help="git revision whose dga/fast.py is the 'before' kernel")
    parser.add_argument("--objective", default="minmax", choices=("minmax", "minsum"))
    parser.add_argument("--missions", type=int, default=20, help="nominal missions (default 20)")
    parser.add_argument("--rounds", type=int, default=5, help="alternations (default 5)")
    parser.add_argument("--large", action="store_true",
                        help="16 robots x 100 targets on 19x19 (bench_speed.py's large cell) instead of nominal")
    args = parser.parse_args(argv)
    if args.missions < 1 or args.rounds < 1:
        parser.error("--missions and --rounds must be >= 1")
    with tempfile.TemporaryDirectory() as tmp:
        try:
            before = load_revision_kernel(args.before, Path(tmp))
        except subprocess.CalledProcessError as exc:
            print(f"bench_dga_kernel: cannot read {KERNEL_PATH} at {args.before!r}: {exc.stderr.strip()}",
                  file=sys.stderr)
            return 2
        kernels = {"before": WithFallback(before), "after": fast_now}
        specs = missions(args.objective, args.missions, args.large)
        workload = "16x100" if args.large else "nominal"
        calls = capture_finish_calls(specs)
        identical = same_outputs(list(kernels.values()), calls)
        print(f"dga/{args.objective}: {len(calls)} finish calls from {len(specs)} {workload} missions; "
              f"outputs {'identical' if identical else 'DIFFER'} before and after")

        def replay(label):
            kernel, t0 = kernels[label], time.perf_counter()
            for call in calls:
                kernel.finish(*call)
            return (time.perf_counter() - t0) / len(calls) * 1e6

        report("kernel: us per finish call", alternate(list(kernels), replay, args.rounds), "us")

        for kernel in kernels.values():  # compile (or load) every kernel the missions use, untimed
            search.fast = kernel
            run_trial(specs[0])
        search.fast = fast_now

        def mission(label):
            search.fast = kernels[label]
            t0 = time.process_time()
            try:
                for spec in specs:
                    run_trial(spec)
            finally:
                search.fast = fast_now
            return (time.process_time() - t0) / len(specs) * 1e3

        report(f"mission: CPU ms per {workload} mission", alternate(list(kernels), mission, args.rounds), "ms")
    return 0 if identical else 1


if __name__ == "__main__":
    sys.exit(main())
