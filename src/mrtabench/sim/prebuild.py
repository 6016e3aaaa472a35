"""Building the compiled teams ahead of their first trial: ``python -m mrtabench.sim.prebuild
[--release-lock] [TEAM...]`` (what ``mrtabench compile`` and the background build run).

It runs one small trial of each team on the compiled path, which compiles the team's loop
into Numba's disk cache, and then marks the team built (:mod:`mrtabench.sim.compiled.warm`).
It sits above the engine, which the compiled layer may not import.
"""

from __future__ import annotations

import os
import sys

from .compiled.warm import TEAM_NAMES, is_warm, lock_path, mark_warm


def _compile_one(name: str) -> None:
    """Run one small trial of ``name`` on the compiled path (which compiles and caches it: the
    channel, the depth and the timing are values of the tables, not types, so one trial
    compiles every trial of the team; DGA's two objectives call different kernels)."""
    from ..allocators import resolve_setting
    from ..scenarios import generate_scenarios
    from .engine import TrialSpec, run_trial
    layout = generate_scenarios(19, 4, 10, 1, 7).scenarios[0]
    for objective in ("minsum", "minmax") if name == "dga" else ("minsum",):
        record = run_trial(TrialSpec(layout, resolve_setting(name, objective), "bernoulli:0.25",
                                     campaign="warm-up")).record
        if record["termination"] == "error":
            raise RuntimeError(f"compiling {name} failed: {record['error']}")


def warm(names, announce=print) -> list[str]:
    """Compile the teams ``names`` that are not warm, one after the other, saying so first;
    return the names compiled."""
    done = []
    for name in names:
        if name not in TEAM_NAMES or is_warm(name):
            continue
        if announce is not None:
            announce(f"mrtabench: building {name} (up to a minute)")
        _compile_one(name)
        mark_warm(name)
        done.append(name)
    return done


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    release = "--release-lock" in args  # the background build (warm.start_background)
    names = [a for a in args if a != "--release-lock"] or list(TEAM_NAMES)
    try:
        if release and "dga" in names:  # campaign workers wait for these: build them at full speed
            warm(["dga"], announce=lambda line: print(line, flush=True))
        if release:
            os.nice(10)  # the trials running meanwhile on the Python stand-in go first
        warm(names, announce=lambda line: print(line, flush=True))
    finally:
        if release:
            lock_path().unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
