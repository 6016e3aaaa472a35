"""Compiling the loop ahead of use, once per install, and knowing whether it is compiled.

Each team's loop is compiled on its own (:mod:`.registry`) and cached on disk under the
layer's stamp (:mod:`mrtabench.jit`). Compiling one takes tens of seconds; a nominal trial on
the Python reference, which gives the same record, takes tens of milliseconds. So the
command line does not make a user wait: a trial whose team is not compiled yet runs on the
Python reference (its record says ``engine = "python"``) while one background process
compiles it (``python -m mrtabench.sim.compiled.warm TEAM...``), and later trials run
compiled. ``mrtabench compile`` and ``scripts/setup.sh`` compile every team ahead of time.

A team is built when its marker exists (:func:`mrtabench.jit.is_built`).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from ...jit import is_built, layer_digest, marker_dir

#: What can be built ahead, in the order a build takes them: DGA's GA kernels first (a DGA
#: trial has no Python stand-in fast enough: the reference GA takes seconds a trial), then the
#: five teams the loop runs whole.
TEAM_NAMES: tuple[str, ...] = ("dga", "cbaa", "acbba", "pi", "hipc", "dmchba")


def lock_path() -> Path:
    return marker_dir() / f"building-{layer_digest()[:16]}"


def building() -> bool:
    """Whether a background build for the current sources runs now (a lock younger than 20 min)."""
    lock = lock_path()
    try:
        return time.time() - lock.stat().st_mtime < 1200
    except OSError:
        return False


def start_background(names) -> bool:
    """Start one detached process compiling the teams ``names`` that are not built, unless one
    runs already; return whether one was started. Its output goes to ``build.log`` beside
    the markers."""
    names = [n for n in names if n in TEAM_NAMES and not is_built(n)]
    if not names or building():
        return False
    directory = marker_dir()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd = os.open(lock_path(), os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:  # a stale lock (older than building() accepts): take it over
        lock_path().unlink(missing_ok=True)
        return start_background(names)
    except OSError:
        return False
    os.close(fd)
    with open(directory / "build.log", "ab") as log:
        subprocess.Popen([sys.executable, "-m", "mrtabench.sim.prebuild", "--release-lock", *names],
                         stdout=log, stderr=log, stdin=subprocess.DEVNULL, start_new_session=True)
    return True


def background_builds() -> bool:
    """Whether a cold team may wait for the background build (``MRTABENCH_BACKGROUND_BUILD=0``:
    no, it compiles at once, as the tests do)."""
    return os.environ.get("MRTABENCH_BACKGROUND_BUILD", "1") != "0"


#: Teams whose stand-in notice this process printed (one line per team and process).
_ANNOUNCED: set[str] = set()


def ready(allocators) -> bool:
    """Whether a trial of ``allocators`` should take the compiled path now: its team is built,
    it is no team the loop runs whole (a quiet or silent Python team compiles at once), or
    background builds are off (:func:`background_builds`). Otherwise start the background build and say once, on stderr, that the
    Python reference runs meanwhile."""
    from .registry import team_for
    team = team_for(allocators)
    if team is None or is_built(team[0].name) or not background_builds():
        return True
    name = team[0].name
    start_background([name])
    if name not in _ANNOUNCED:
        _ANNOUNCED.add(name)
        print(f"mrtabench: the compiled {name} loop is not built yet; this run uses the Python reference "
              f"(same records, engine=python) while it builds in the background, once per install "
              f"('mrtabench compile' builds every team now)", file=sys.stderr)
    return False


def await_build(name: str, timeout_s: float = 600.0) -> None:
    """Before a process first needs ``name``'s kernels (DGA's: they have no quick stand-in):
    if they are not built, have the one background build make them and wait for it, rather
    than compile them here too (two campaign workers compiling the same kernels at once
    took twice the time). Returns at once when they are built, or when no build runs."""
    if is_built(name) or not background_builds():
        return
    start_background([name])
    deadline = time.monotonic() + timeout_s
    while building() and not is_built(name) and time.monotonic() < deadline:
        time.sleep(0.25)
