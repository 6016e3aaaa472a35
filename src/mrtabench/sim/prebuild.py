"""Building the compiled teams ahead of their first trial: ``python -m mrtabench.sim.prebuild
[--release-lock] [TEAM...]`` (what ``mrtabench compile`` and the background build run).

It runs one small trial of each team on the compiled path, which compiles the team's loop
into Numba's disk cache, and then marks the team built (:mod:`mrtabench.sim.compiled.warm`).
It sits above the engine, which the compiled layer may not import.
"""

from __future__ import annotations

import os
import sys

from ..jit import is_built, mark_built
from .compiled.warm import TEAM_NAMES, lock_path


def _compile_one(name: str) -> None:
    """Run the engine's untimed warm-up trial of ``name`` on the compiled path (which compiles
    and caches it: the channel, the depth and the timing are values of the tables, not types,
    so one trial compiles every trial of the team; DGA's two objectives call different
    kernels). A failure raises."""
    from ..allocators import resolve_setting
    from ..scenarios import nominal_scenarios
    from .engine import TrialSpec, warm_up
    scenario = nominal_scenarios(1).by_id(0)  # only its size is used: warm_up lays out its own
    for objective in ("minsum", "minmax") if name == "dga" else ("minsum",):
        warm_up(TrialSpec(scenario, resolve_setting(name, objective), "bernoulli:0.25"))


def warm(names, announce=print) -> list[str]:
    """Compile the teams ``names`` that are not warm, one after the other, saying so first;
    return the names compiled."""
    done = []
    for name in names:
        if name not in TEAM_NAMES or is_built(name):
            continue
        if announce is not None:
            announce(f"mrtabench: building {name} (up to a minute)")
        _compile_one(name)
        mark_built(name)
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
