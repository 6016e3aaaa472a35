"""The compiled layer's one decorator, :func:`kernel`, and its one disk-cache key.

Numba's disk cache (``cache=True``) keys a compiled function on its own source file's
modification time and size. A kernel that calls kernels of another module, or freezes a
constant imported from one, keeps running its old machine code after an edit there. So
every kernel of the compiled layer is cached under one stamp instead: a digest of every
file of the layer (:data:`LAYER`) and of every ``mrtabench`` module those files import
(constants and functions are read from there). An edit to any of them recompiles the whole
layer on next use; nothing stale can run.

:func:`kernel` is ``numba.njit(cache=True, ...)`` with that stamp. It installs the cache on
the dispatcher it returns (no global Numba setting is changed).
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

from numba import njit
from numba.core.caching import CompileResultCacheImpl, FunctionCache

from .source_graph import PACKAGE_ROOT, imported_modules, module_file

#: The compiled layer, relative to the package: packages (every ``.py`` below) and modules.
LAYER: tuple[str, ...] = ("sim/compiled", "allocators/dga/kernels", "sim/planner_fast.py", "jit.py")


def _layer_files() -> list[Path]:
    files = []
    for entry in LAYER:
        path = PACKAGE_ROOT / entry
        files.extend(sorted(path.rglob("*.py")) if path.is_dir() else [path] if path.exists() else [])
    return files


def _compiles(path: Path) -> bool:
    """Whether a layer file holds compiled code (kernels, overloads, intrinsics), whose
    machine code the cache keeps; the layer's plain Python (the driver) is not cached."""
    text = path.read_text()
    return any(mark in text for mark in ("@kernel", "@overload", "@intrinsic", "kernel("))


@lru_cache(maxsize=1)
def covered_files() -> tuple[Path, ...]:
    """Every file the layer's cache stamp covers: the layer's files that hold compiled code
    and the modules they import."""
    files = {path for path in _layer_files() if _compiles(path)}
    for path in list(files):
        for module in imported_modules(path):
            source = module_file(module)
            if source is not None:
                files.add(source)
    return tuple(sorted(files))


@lru_cache(maxsize=1)
def layer_digest() -> str:
    """SHA-256 over the covered files' paths and contents (the cache stamp of every kernel)."""
    digest = hashlib.sha256()
    for path in covered_files():
        digest.update(str(path.relative_to(PACKAGE_ROOT)).encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


class _LayerLocator:
    """Numba's own locator for the function (where the files go), with the layer's stamp."""

    def __init__(self, inner):
        self._inner = inner

    def ensure_cache_path(self):
        return self._inner.ensure_cache_path()

    def get_cache_path(self):
        return self._inner.get_cache_path()

    def get_disambiguator(self):
        return self._inner.get_disambiguator()

    def get_source_stamp(self):
        return ("mrtabench-layer", layer_digest())


class _LayerCacheImpl(CompileResultCacheImpl):
    def __init__(self, py_func):
        super().__init__(py_func)
        self._locator = _LayerLocator(self._locator)


class _LayerCache(FunctionCache):
    _impl_class = _LayerCacheImpl


def kernel(function=None, **options):
    """``numba.njit(cache=True, **options)`` cached under the layer's one stamp
    (:func:`layer_digest`); usable bare (``@kernel``) or with options (``@kernel(_nrt=False)``)."""
    def wrap(fn):
        dispatcher = njit(cache=True, **options)(fn)
        dispatcher._cache = _LayerCache(fn)  # replaces the per-file stamp njit installed
        return dispatcher
    return wrap(function) if function is not None else wrap


# -- which groups of kernels are built ---------------------------------------------------------------
def marker_dir() -> Path:
    """Where the "built" markers live: beside Numba's cache (``NUMBA_CACHE_DIR``, else the
    package's ``__pycache__``)."""
    from numba.core import config
    base = Path(config.CACHE_DIR) if config.CACHE_DIR else PACKAGE_ROOT / "__pycache__"
    return base / "mrtabench-built"


def _marker(name: str) -> Path:
    return marker_dir() / f"{name}-{layer_digest()[:16]}"


#: Groups seen built in this process (a marker is never removed for the sources in use), so a
#: campaign worker looks for a team's marker once, not at every trial.
_BUILT: set[str] = set()


def is_built(name: str) -> bool:
    """Whether the kernels of ``name`` (a compiled team, ``dga``) are in the cache for the
    current sources: a marker named after them and the layer's digest (an edit to the
    layer makes the old markers count for nothing)."""
    if name not in _BUILT and _marker(name).exists():
        _BUILT.add(name)
    return name in _BUILT


def mark_built(name: str) -> None:
    """Record that the kernels of ``name`` are compiled for the current sources."""
    if not is_built(name):
        try:
            marker = _marker(name)
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.write_text("built\n")
        except OSError:  # an unwritable cache: they are compiled again next time anyway
            pass


#: Groups this process has checked (:func:`first_compile_notice`): one look, one line, per process.
_NOTICED: set[str] = set()


def first_compile_notice(name: str, what: str, mark: bool = True) -> None:
    """Before the first use of ``name``'s kernels in a process: if they are not built, say on
    stderr that they compile now, once per install, and (``mark``) mark them built; a caller
    that marks them itself once they are (:mod:`mrtabench.sim.compiled.warm`) passes ``False``."""
    if name in _NOTICED:
        return
    _NOTICED.add(name)
    if not is_built(name):
        import sys
        print(f"mrtabench: compiling {what} (once per install and source change; 'mrtabench compile' "
              "does it ahead of time)", file=sys.stderr)
        if mark:
            mark_built(name)
