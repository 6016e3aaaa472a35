"""Which ``mrtabench`` source files a source file imports, read with :mod:`ast` (nothing is imported).

Two guards over source text use it: the compiled layer's disk-cache stamp
(:mod:`mrtabench.jit`: every module the layer imports) and the twin guard
(:mod:`mrtabench.twins`: every module a Python reference's rules read). Both need the
same reading of absolute and relative ``from`` imports; each decides what to follow.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent
PACKAGE = "mrtabench"


def module_file(module: str) -> Path | None:
    """The source file of ``mrtabench.<...>`` (a module or a package's ``__init__``), if any."""
    parts = module.split(".")[1:]
    base = PACKAGE_ROOT.joinpath(*parts) if parts else PACKAGE_ROOT
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def package_path(path: Path) -> str:
    """``path`` relative to the package, with ``/`` (``"allocators/cbaa.py"``): how files are named."""
    return path.resolve().relative_to(PACKAGE_ROOT).as_posix()


def import_statements(path: Path) -> list[tuple[str, tuple[str, ...]]]:
    """Every ``mrtabench`` import of a file, anywhere in it (function bodies too), as
    ``(module, names)``: ``from P import a, b`` (``P`` absolute or relative) is
    ``(P, ("a", "b"))``, ``import mrtabench.x`` is ``("mrtabench.x", ())``."""
    relative = path.resolve().relative_to(PACKAGE_ROOT).with_suffix("")
    package = [PACKAGE, *relative.parts[:-1]]  # a package's __init__ is in its own package
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name == PACKAGE or name.startswith(PACKAGE + "."):
                found.append((name, tuple(alias.name for alias in node.names)))
        elif isinstance(node, ast.Import):
            found.extend((alias.name, ()) for alias in node.names
                         if alias.name == PACKAGE or alias.name.startswith(PACKAGE + "."))
    return found


def imported_modules(path: Path) -> set[str]:
    """The modules a file imports, each ``from P import a`` counted as ``P`` *and* ``P.a``
    (``a`` may be a submodule), one level deep: the wide reading, for the cache stamp."""
    found = set()
    for module, names in import_statements(path):
        found.add(module)
        found.update(f"{module}.{name}" for name in names)
    return found


def providing_modules(path: Path) -> set[str]:
    """The modules a file reads names from, one level deep: ``from P import a`` is ``P.a``
    when that is a module (``from . import fast``), else ``P`` (where ``a`` is defined or
    re-exported). Unlike :func:`imported_modules` a package's ``__init__`` counts only
    when a name is taken from it, so ``from . import ops`` does not pull in its siblings."""
    found = set()
    for module, names in import_statements(path):
        if not names:
            found.add(module)
        for name in names:
            found.add(f"{module}.{name}" if module_file(f"{module}.{name}") is not None else module)
    return found
