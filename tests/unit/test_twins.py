"""The twin registry and its digests (mrtabench.twins): each check names what to do when it fails."""

from __future__ import annotations

import importlib.util
import inspect
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest

from mrtabench import twins
from mrtabench.source_graph import PACKAGE_ROOT, import_statements, providing_modules

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def fresh_guard():
    """Forget the memoized verdicts and stored digests before and after (the test fakes them)."""
    twins.current.cache_clear()
    twins._stored.cache_clear()
    yield
    twins.current.cache_clear()
    twins._stored.cache_clear()


@pytest.mark.parametrize("name", list(twins.TWINS))
def test_every_stored_digest_is_current(name):
    twin = twins.TWINS[name]
    try:
        stored = twins.read_stored()
    except ValueError as exc:
        stored = str(exc)
    problem = twins.staleness(name, stored)
    assert problem is None, (f"{problem}. Run {twin.test}; only when it passes, record the twin as verified "
                             f"with: python scripts/refresh_twins.py {name}")


@pytest.mark.parametrize("name", list(twins.TWINS))
def test_the_registry_names_a_reference_compiled_files_and_a_test_that_exist(name):
    twin = twins.TWINS[name]
    assert twin.name == name
    reference = twin.load()
    if ":" in twin.mirrors:
        assert inspect.isclass(reference) and reference.__module__ == twin.module
    for path in twin.compiled:
        target = PACKAGE_ROOT / path  # a module, or a package of kernels (DGA's)
        assert target.is_file() or (target / "__init__.py").is_file(), f"{name}: compiled file {path} is missing"
        assert twins._compiled_layer(path), f"{name}: {path} is not in twins.COMPILED_LAYER"
    assert (REPO / twin.test).is_file(), f"{name}: equivalence test {twin.test} is missing"
    sources = twins.sources(twin)
    assert twins.package_path(Path(inspect.getsourcefile(importlib.import_module(twin.module)))) in sources
    assert not any(twins._compiled_layer(s) for s in sources)  # the twin is never its own reference


def test_the_sources_follow_the_references_imports_within_their_area():
    by_name = {name: twins.sources(twin) for name, twin in twins.TWINS.items()}
    assert {"allocators/cbaa.py", "allocators/bidding.py", "allocators/base.py"} <= set(by_name["cbaa"])
    assert "allocators/prediction.py" in by_name["hipc"] and "allocators/prediction.py" not in by_name["cbaa"]
    assert by_name["dga"] == ("allocators/dga/ops.py",)
    assert {"sim/shell.py", "sim/events.py", "comms/bus.py", "comms/models.py"} <= set(by_name["shell"])
    for name, sources in by_name.items():
        assert "allocators/__init__.py" not in sources  # `from .x import` does not pull in every allocator
        assert not any(s.startswith(("geometry", "maps/", "metrics/")) for s in sources), name
        if name != "shell":
            assert all(s.startswith("allocators/") for s in sources), name


def test_from_package_import_submodule_counts_the_submodule_not_the_package():
    search = PACKAGE_ROOT / "allocators" / "dga" / "search.py"
    assert ("mrtabench.allocators.dga", ("fast", "ops")) in import_statements(search)
    found = providing_modules(search)
    assert {"mrtabench.allocators.dga.fast", "mrtabench.allocators.dga.ops", "mrtabench.twins"} <= found
    assert "mrtabench.allocators.dga" not in found


def _stored_with(name, path, sha):
    stored = twins.read_stored()
    entry = dict(stored[name])
    entry["files"] = {**entry["files"], path: sha}
    entry["digest"] = twins.twin_digest(entry["files"])
    return {**stored, name: entry}


def test_a_changed_source_is_named_with_the_twin_it_invalidates():
    problem = twins.staleness("cbaa", _stored_with("cbaa", "allocators/bidding.py", "0" * 64))
    assert problem == ("allocators/bidding.py changed since the compiled CBAA twin (sim/compiled/teams/cbaa.py) was verified")
    assert twins.staleness("acbba", _stored_with("cbaa", "allocators/bidding.py", "0" * 64)) is None
    problem = twins.staleness("dga", _stored_with("dga", "allocators/dga/old.py", "0" * 64))
    assert problem.startswith("allocators/dga/old.py (no longer imported) changed since the compiled DGA GA twin")


def test_a_missing_or_damaged_digest_file_is_stale_with_its_reason(tmp_path):
    with pytest.raises(ValueError, match="twin_digests.json is missing"):
        twins.read_stored(tmp_path / "twin_digests.json")
    (tmp_path / "twin_digests.json").write_text("{not json")
    with pytest.raises(ValueError, match="is unreadable"):
        twins.read_stored(tmp_path / "twin_digests.json")
    (tmp_path / "twin_digests.json").write_text('{"format": 99, "twins": {}}')
    with pytest.raises(ValueError, match="not a format-1 digest file"):
        twins.read_stored(tmp_path / "twin_digests.json")
    problem = twins.staleness("pi", "twin_digests.json is missing")
    assert problem == ("twin_digests.json is missing, so the compiled PI twin (sim/compiled/teams/pi.py) cannot be checked "
                       "against its Python reference")
    assert "holds no digest of the compiled shell loop twin" in twins.staleness("shell", {})


def test_a_stale_twin_is_reported_once_per_process_on_stderr(fresh_guard, monkeypatch, capsys):
    stale = _stored_with("hipc", "allocators/hipc.py", "0" * 64)
    monkeypatch.setattr(twins, "_stored", lru_cache(maxsize=1)(lambda: stale))  # as the real one, clearable
    assert twins.current("hipc") is False and twins.current("hipc") is False
    lines = capsys.readouterr().err.splitlines()
    assert lines == [("mrtabench: allocators/hipc.py changed since the compiled HIPC twin (sim/compiled/teams/hipc.py) was verified; "
                      "running the Python reference (record engine=python); see docs/architecture.md, "
                      "\"Changing a built-in allocator\"")]


def test_refresh_writes_digests_that_read_back_current(tmp_path):
    path = tmp_path / "twin_digests.json"
    assert twins.refresh(["cbaa"], path) == ["cbaa"]  # no file yet: every named twin changes
    stored = twins.read_stored(path)
    assert set(stored) == {"cbaa"} and twins.staleness("cbaa", stored) is None
    assert twins.staleness("pi", stored) is not None
    assert twins.refresh(None, path) == [n for n in twins.TWINS if n != "cbaa"]
    assert all(twins.staleness(n, twins.read_stored(path)) is None for n in twins.TWINS)
    with pytest.raises(ValueError, match="unknown twin"):
        twins.refresh(["cbba"], path)


def _script():
    spec = importlib.util.spec_from_file_location("refresh_twins", REPO / "scripts" / "refresh_twins.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_refresh_script_checks_and_says_to_run_the_equivalence_test_first(monkeypatch, capsys):
    script = _script()
    assert "ONLY AFTER THE TWIN'S EQUIVALENCE TEST PASSES" in script.__doc__
    if twins.PACKAGE_ROOT.resolve() != script.SOURCE_ROOT:
        pytest.skip("mrtabench is imported from outside this checkout")
    assert script.main(["--check"]) == 0
    stale = _stored_with("pi", "allocators/pi.py", "0" * 64)
    monkeypatch.setattr(twins, "read_stored", lambda: stale)
    assert script.main(["--check", "pi", "cbaa"]) == 1
    out = capsys.readouterr().out
    assert "pi: stale: allocators/pi.py changed" in out and "run tests/integration/test_compiled_consensus.py" in out
    assert "cbaa" not in out
    with pytest.raises(SystemExit) as exit_:
        script.main(["nope"])
    assert exit_.value.code == 2 and "unknown twin(s) nope" in capsys.readouterr().err


def test_importing_the_guard_imports_neither_the_simulator_nor_the_allocators():
    code = "import sys, mrtabench.twins; print(sorted(m for m in sys.modules if m.startswith('mrtabench')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == str(sorted(["mrtabench", "mrtabench.source_graph", "mrtabench.twins"]))


def test_python_engine_reads_the_allocators_declared_engine():
    class Plain:
        pass

    class Kernels:
        engine = twins.KERNELS

    assert twins.python_engine([Plain(), Plain()]) == twins.PYTHON
    assert twins.python_engine([Plain(), Kernels()]) == twins.KERNELS
    assert twins.ENGINES == ("compiled", "kernels", "python")
