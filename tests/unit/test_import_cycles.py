"""The package's import graph has no cycle, between files or between packages.

Imports are read with :mod:`ast` (nothing is executed). An import inside a function body
counts too: a lazy import still couples the two modules. ``TYPE_CHECKING`` blocks are
skipped (they never run).
"""

import ast
from pathlib import Path

import mrtabench

ROOT = Path(mrtabench.__file__).parent
PACKAGE = "mrtabench"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in ROOT.rglob("*.py")}


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """Modules of the package that ``name`` imports (resolved to existing modules)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    out: set[str] = set()
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            skip.update(id(n) for n in ast.walk(node))
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                prefix = base[: len(base) - (node.level - 1)]
                module = ".".join(prefix + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            targets = [f"{module}.{a.name}" for a in node.names] + [module]
        for target in targets:
            if not target.startswith(PACKAGE):
                continue
            while target and target not in known:
                target = target.rpartition(".")[0]
            # A module's own parent packages are imported before it whatever it says: not an edge.
            if target and target != name and not name.startswith(target + "."):
                out.add(target)
    return out


def _graph():
    modules = _modules()
    known = set(modules)
    return {name: _imports(name, path, known) for name, path in modules.items()}


def _package_of(module: str, graph) -> str:
    """The subpackage a module belongs to (``mrtabench.campaigns``); top-level files are their own."""
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else module


def _find_cycle(graph: dict[str, set[str]]):
    """One cycle as a list of nodes, or None (iterative DFS, deterministic order)."""
    state: dict[str, int] = {}
    for start in sorted(graph):
        if state.get(start):
            continue
        stack = [(start, iter(sorted(graph[start])))]
        path = [start]
        state[start] = 1
        while stack:
            node, children = stack[-1]
            child = next(children, None)
            if child is None:
                state[node] = 2
                stack.pop()
                path.pop()
                continue
            if state.get(child) == 1:
                return path[path.index(child):] + [child]
            if not state.get(child):
                state[child] = 1
                path.append(child)
                stack.append((child, iter(sorted(graph.get(child, ())))))
    return None


def _package_graph(graph):
    packages: dict[str, set[str]] = {}
    for module, deps in graph.items():
        src = _package_of(module, graph)
        packages.setdefault(src, set())
        for dep in deps:
            dst = _package_of(dep, graph)
            if dst != src and dst != PACKAGE:  # the top-level package's __init__ is the front door
                packages[src].add(dst)
    return packages


def test_the_graph_is_read():
    graph = _graph()
    assert "mrtabench.sim.engine" in graph["mrtabench.campaigns.async_kind"] or \
        "mrtabench.sim.spec" in graph["mrtabench.campaigns.async_kind"]
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_between_files():
    cycle = _find_cycle(_graph())
    assert cycle is None, "import cycle between files: " + " -> ".join(cycle)


def test_no_import_cycle_between_packages():
    cycle = _find_cycle(_package_graph(_graph()))
    assert cycle is None, "import cycle between packages: " + " -> ".join(cycle)
