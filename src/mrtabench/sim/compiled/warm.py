"""Compiling the loop ahead of use, once per install, and knowing whether it is compiled.

Each team's loop is compiled on its own (:mod:`.registry`) and cached on disk under the
layer's stamp (:mod:`mrtabench.jit`). Compiling one takes tens of seconds; a nominal trial on
the Python reference, which gives the same record, takes tens of milliseconds. So the
command line does not make a user wait: a trial whose team is not compiled yet runs on the
Python reference (its record says ``engine = "python"``) while one background process
compiles it (``python -m mrtabench.sim.compiled.warm TEAM...``), and later trials run
compiled. ``mrtabench compile`` and ``scripts/setup.sh`` compile every team ahead of time.

A team is *warm* when a marker named after it and the layer's digest exists beside the
cache: an edit to the layer changes the digest, so the markers of the old code no longer count.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from ...jit import layer_digest

#: The teams that can be compiled ahead: the five the loop runs whole, the loop of quiet or
#: silent Python teams (``python``) and DGA's GA kernels (``dga``).
TEAM_NAMES: tuple[str, ...] = ("cbaa", "acbba", "pi", "hipc", "dmchba", "dga")


def marker_dir() -> Path:
    """Where the markers live: beside Numba's cache (``NUMBA_CACHE_DIR``, else the package's
    ``__pycache__``, where Numba puts it by default)."""
    from numba.core import config
    base = Path(config.CACHE_DIR) if config.CACHE_DIR else Path(__file__).resolve().parent / "__pycache__"
    return base / "mrtabench-warm"


def _marker(name: str) -> Path:
    return marker_dir() / f"{name}-{layer_digest()[:16]}"


def is_warm(name: str) -> bool:
    """Whether team ``name``'s compiled code is in the cache for the current sources."""
    return _marker(name).exists()


def _lock() -> Path:
    return marker_dir() / f"building-{layer_digest()[:16]}"


def building() -> bool:
    """Whether a background build for the current sources runs now (a lock younger than 20 min)."""
    lock = _lock()
    try:
        return time.time() - lock.stat().st_mtime < 1200
    except OSError:
        return False


def start_background(names) -> bool:
    """Start one detached process compiling the teams ``names`` that are not warm, unless one
    runs already; return whether one was started. Its output goes to ``build.log`` beside
    the markers."""
    names = [n for n in names if n in TEAM_NAMES and not is_warm(n)]
    if not names or building():
        return False
    directory = marker_dir()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd = os.open(_lock(), os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:  # a stale lock (older than building() accepts): take it over
        _lock().unlink(missing_ok=True)
        return start_background(names)
    except OSError:
        return False
    os.close(fd)
    with open(directory / "build.log", "ab") as log:
        subprocess.Popen([sys.executable, "-m", "mrtabench.sim.compiled.warm", "--release-lock", *names],
                         stdout=log, stderr=log, stdin=subprocess.DEVNULL, start_new_session=True)
    return True


def _compile_one(name: str) -> None:
    """Run one small trial of ``name`` on the compiled path (which compiles and caches it: the
    channel, the depth and the timing are values of the tables, not types, so one trial
    compiles every trial of the team; DGA's two objectives call different kernels)."""
    from ...allocators import resolve_setting
    from ...scenarios import generate_scenarios
    from ..engine import TrialSpec, run_trial
    layout = generate_scenarios(19, 4, 10, 1, 7).scenarios[0]
    for objective in ("minsum", "minmax") if name == "dga" else ("minsum",):
        record = run_trial(TrialSpec(layout, resolve_setting(name, objective), "bernoulli:0.25",
                                     campaign="warm-up")).record
        if record["termination"] == "error":
            raise RuntimeError(f"compiling {name} failed: {record['error']}")


def mark_warm(name: str) -> None:
    """Record that team ``name`` is compiled for the current sources (after a compiled run)."""
    if name in TEAM_NAMES and not is_warm(name):
        try:
            marker = _marker(name)
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.write_text("compiled in a trial\n")
        except OSError:  # an unwritable cache: the kernels are compiled again next time
            pass


#: Teams whose stand-in notice this process printed (one line per team and process).
_ANNOUNCED: set[str] = set()


def ready(allocators) -> bool:
    """Whether a trial of ``allocators`` should take the compiled path now: its team is warm,
    it is not one of :data:`TEAM_NAMES` (a quiet or silent Python team compiles at once), or
    background builds are off (``MRTABENCH_BACKGROUND_BUILD=0``: compile at once, as the
    tests do). Otherwise start the background build and say once, on stderr, that the
    Python reference runs meanwhile."""
    from .registry import team_for
    team = team_for(allocators)
    if team is None or is_warm(team[0].name) or os.environ.get("MRTABENCH_BACKGROUND_BUILD", "1") == "0":
        return True
    name = team[0].name
    start_background([name])
    if name not in _ANNOUNCED:
        _ANNOUNCED.add(name)
        print(f"mrtabench: the compiled {name} loop is not built yet; this run uses the Python reference "
              f"(same records, engine=python) while it builds in the background, once per install "
              f"('mrtabench compile' builds every team now)", file=sys.stderr)
    return False


def warm(names, announce=print) -> list[str]:
    """Compile the teams ``names`` that are not warm, one after the other, saying so first;
    return the names compiled."""
    done = []
    for name in names:
        if name not in TEAM_NAMES or is_warm(name):
            continue
        if announce is not None:
            announce(f"mrtabench: compiling the {name} kernels (once per install and source change, "
                     "up to a minute each)")
        _compile_one(name)
        mark_warm(name)
        done.append(name)
    return done


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    release = "--release-lock" in args
    names = [a for a in args if a != "--release-lock"] or list(TEAM_NAMES)
    try:
        warm(names, announce=lambda line: print(line, flush=True))
    finally:
        if release:
            _lock().unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
