"""The compiled twins of Python rules, and the guard that runs a twin only while it is verified.

Trials of the exact CBAA, ACBBA, PI, HIPC and DMCHBA classes, and the robot shell of
quiet teams, run compiled re-implementations (:mod:`mrtabench.sim.compiled`), and DGA's GA
runs Numba kernels (:mod:`mrtabench.allocators.dga.fast`). An equivalence test checks
each twin against its Python reference. An edit to the reference after that check would
otherwise change nothing that runs, silently. So each :class:`Twin` names its reference
and the reference's *sources* (the mirrored module and, transitively, the modules of its
own area it imports), and ``twin_digests.json`` holds the SHA-256 of those sources as
they were when the equivalence test last passed. :func:`current` compares; while a twin's
digest does not match, the trial runs the Python reference, says so once on stderr, and
its record says ``engine = "python"``.

Refresh the digests with ``scripts/refresh_twins.py``, only after the twin's equivalence
test passes. Nothing here imports the simulator or the allocators: references are
``"module:Class"`` strings, read as files.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import sys
from dataclasses import dataclass
from functools import cache, lru_cache
from pathlib import Path

from .source_graph import PACKAGE, PACKAGE_ROOT, module_file, package_path, providing_modules

#: Values of the records' ``engine`` column: which code ran the trial.
COMPILED = "compiled"  #: the compiled shell loop (with or without a compiled team)
KERNELS = "kernels"    #: the Python shell, with DGA's compiled GA kernels
PYTHON = "python"      #: the Python shell and Python allocators only
ENGINES = (COMPILED, KERNELS, PYTHON)

DIGEST_FILE = PACKAGE_ROOT / "twin_digests.json"
DIGEST_FORMAT = 1
DOC = 'docs/architecture.md, "Changing a built-in allocator"'
#: An allocator reference's sources: the modules of the allocators package it imports.
ALLOCATOR_AREA: tuple[str, ...] = ("mrtabench.allocators",)
#: The shell reference's sources: the modules of the simulator and the bus it imports.
SHELL_AREA: tuple[str, ...] = ("mrtabench.sim", "mrtabench.comms")
#: The compiled layer (package-relative files and folders): never a reference's source.
COMPILED_LAYER: tuple[str, ...] = ("sim/compiled", "sim/engine.py", "allocators/dga/fast.py", "allocators/dga/kernels")


@dataclass(frozen=True)
class Twin:
    """A compiled re-implementation of a Python reference.

    Attributes:
        name: registry key (``"cbaa"``); the digest file's key too.
        mirrors: the reference, ``"module:Class"`` or a module (``"mrtabench.allocators.dga.ops"``).
        compiled: the twin's files, relative to the package (``("sim/compiled/teams/cbaa.py",)``).
        test: the equivalence test that checks the twin against the reference (relative
            to the repository).
        within: packages whose modules, imported by the reference, count as its sources.
        label: how messages name the twin (default: the mirrored class).
    """

    name: str
    mirrors: str
    compiled: tuple[str, ...]
    test: str
    within: tuple[str, ...] = ALLOCATOR_AREA
    label: str = ""

    @property
    def module(self) -> str:
        return self.mirrors.partition(":")[0]

    @property
    def title(self) -> str:
        return self.label or self.mirrors.rpartition(":")[2] or self.module.rpartition(".")[2]

    def load(self):
        """The reference itself (imports it): the class, or the module."""
        module, _, attribute = self.mirrors.partition(":")
        loaded = importlib.import_module(module)
        return getattr(loaded, attribute) if attribute else loaded


_TEAMS = "tests/integration/test_compiled_consensus.py"
TWINS: dict[str, Twin] = {twin.name: twin for twin in (
    Twin("shell", "mrtabench.sim.shell:Simulation", ("sim/compiled/loop.py", "sim/compiled/bus.py"), "tests/integration/test_compiled_core.py",
         within=SHELL_AREA, label="shell loop"),
    Twin("cbaa", "mrtabench.allocators.cbaa:CBAA", ("sim/compiled/teams/cbaa.py",), _TEAMS),
    Twin("acbba", "mrtabench.allocators.acbba:ACBBA", ("sim/compiled/teams/acbba.py",), _TEAMS),
    Twin("pi", "mrtabench.allocators.pi:PI", ("sim/compiled/teams/pi.py",), _TEAMS),
    Twin("hipc", "mrtabench.allocators.hipc:HIPC", ("sim/compiled/teams/hipc.py",), _TEAMS),
    Twin("dmchba", "mrtabench.allocators.dmchba:DMCHBA", ("sim/compiled/teams/dmchba.py",), _TEAMS),
    Twin("dga", "mrtabench.allocators.dga.ops", ("allocators/dga/kernels",), "tests/unit/test_dga_fast_equivalence.py",
         label="DGA GA"),
)}


def _compiled_layer(path: str) -> bool:
    return any(path == entry or path.startswith(entry + "/") for entry in COMPILED_LAYER)


def _within(module: str, areas: tuple[str, ...]) -> bool:
    return any(module == area or module.startswith(area + ".") for area in areas)


def sources(twin: Twin) -> tuple[str, ...]:
    """The reference's source files (package-relative, sorted): the mirrored module's file
    and, transitively, the modules of ``twin.within`` it reads names from (a package's
    ``__init__`` only when a name is taken from it), the compiled layer left out."""
    first = module_file(twin.module)
    if first is None:
        raise ValueError(f"twin {twin.name!r}: no source file for {twin.module!r}")
    seen: dict[str, Path] = {package_path(first): first}
    todo = [first]
    while todo:
        for module in sorted(providing_modules(todo.pop())):
            if not _within(module, twin.within):
                continue
            path = module_file(module)
            if path is None:
                continue
            name = package_path(path)
            if name not in seen and not _compiled_layer(name):
                seen[name] = path
                todo.append(path)
    return tuple(sorted(seen))


def file_digest(name: str) -> str:
    return hashlib.sha256((PACKAGE_ROOT / name).read_bytes()).hexdigest()


def twin_digest(files: dict[str, str]) -> str:
    """One SHA-256 over a twin's ``{path: file digest}`` (paths sorted)."""
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(f"{name}\0{files[name]}\0".encode())
    return digest.hexdigest()


def compute(name: str) -> dict:
    """A twin's digests now: ``{"digest": ..., "files": {path: sha256}}``."""
    files = {path: file_digest(path) for path in sources(TWINS[name])}
    return {"digest": twin_digest(files), "files": files}


def read_stored(path: Path = DIGEST_FILE) -> dict:
    """The digest file's twins (``{name: {"digest", "files"}}``); ``ValueError`` naming the
    problem when it is missing, unreadable or not in this format."""
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{path.name} is missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path.name} is unreadable ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != DIGEST_FORMAT or not isinstance(data.get("twins"), dict):
        raise ValueError(f"{path.name} is not a format-{DIGEST_FORMAT} digest file")
    return data["twins"]


@lru_cache(maxsize=1)
def _stored() -> dict | str:
    try:
        return read_stored()
    except ValueError as exc:
        return str(exc)


def _changed(stored: dict, now: dict) -> list[str]:
    old, new = stored.get("files") or {}, now["files"]
    out = [name for name in sorted(new) if name in old and old[name] != new[name]]
    out += [f"{name} (newly imported)" for name in sorted(set(new) - set(old))]
    out += [f"{name} (no longer imported)" for name in sorted(set(old) - set(new))]
    return out


def staleness(name: str, stored: dict | str | None = None) -> str | None:
    """Why twin ``name`` may not run (``None``: its sources are the ones it was verified
    against). ``stored``: the digest file's twins, or the text of its problem (default:
    the installed file)."""
    twin = TWINS[name]
    stored = _stored() if stored is None else stored
    what = f"the compiled {twin.title} twin ({', '.join(twin.compiled)})"
    if isinstance(stored, str):
        return f"{stored}, so {what} cannot be checked against its Python reference"
    entry = stored.get(name)
    if not isinstance(entry, dict):
        return f"{DIGEST_FILE.name} holds no digest of {what}"
    try:
        now = compute(name)
    except (OSError, SyntaxError, ValueError) as exc:
        return f"the sources of {twin.mirrors} cannot be read ({exc}), so {what} cannot be checked"
    if now["digest"] == entry.get("digest"):
        return None
    changed = _changed(entry, now) or [f"{DIGEST_FILE.name}'s entry for {name!r}"]
    return f"{', '.join(changed)} changed since {what} was verified"


@cache
def current(name: str) -> bool:
    """Whether twin ``name`` may run: its reference's sources match the stored digest.

    Memoized per process; when they do not match, one line on stderr (once per process
    and twin) names the file(s) and the reason, and the caller runs the Python reference.
    """
    problem = staleness(name)
    if problem is None:
        return True
    print(f"{PACKAGE}: {problem}; running the Python reference (record engine={PYTHON}); see {DOC}",
          file=sys.stderr)
    return False


def python_engine(allocators) -> str:
    """The ``engine`` of a trial the Python shell ran: :data:`KERNELS` when an allocator
    reports that compiled kernels ran its rules (its ``engine`` attribute, as DGA's), else
    :data:`PYTHON`."""
    return KERNELS if any(getattr(a, "engine", PYTHON) == KERNELS for a in allocators) else PYTHON


def refresh(names=None, path: Path = DIGEST_FILE) -> list[str]:
    """Recompute the digests of ``names`` (default: every twin), keep the others' stored
    ones, write the file; return the twins whose digest changed. Run it only after the
    twins' equivalence tests pass (``scripts/refresh_twins.py``)."""
    names = list(TWINS) if names is None else list(names)
    unknown = [n for n in names if n not in TWINS]
    if unknown:
        raise ValueError(f"unknown twin(s) {unknown}; known: {', '.join(TWINS)}")
    try:
        stored = read_stored(path)
    except ValueError:
        stored = {}
    twins = {name: stored[name] for name in TWINS if name in stored and name not in names}
    changed = []
    for name in names:
        now = compute(name)
        if (stored.get(name) or {}).get("digest") != now["digest"]:
            changed.append(name)
        twins[name] = now
    data = {"format": DIGEST_FORMAT,
            "about": "SHA-256 of each compiled twin's Python reference sources when its equivalence test last "
                     "passed; written by scripts/refresh_twins.py (mrtabench.twins)",
            "twins": {name: twins[name] for name in TWINS if name in twins}}
    path.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    return changed


__all__ = ["COMPILED", "ENGINES", "KERNELS", "PYTHON", "TWINS", "Twin", "compute", "current", "python_engine",
           "read_stored", "refresh", "sources", "staleness"]
