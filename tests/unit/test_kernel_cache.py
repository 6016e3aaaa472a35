"""The compiled layer's disk cache has one stamp (mrtabench.jit): an edit to any module its
kernels read recompiles them, even when the kernel's own file did not change."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import mrtabench
from mrtabench.jit import covered_files, layer_digest

PACKAGE = Path(mrtabench.__file__).resolve().parent
#: A kernel of sim/compiled/teams/common.py that freezes EPS from allocators/base.py.
PROBE = ("from mrtabench.sim.compiled.teams.common import outbids\n"
         "print(outbids(1.0, 0, 1.0 + 1e-7, 1), outbids.stats.cache_hits.total())\n")


def _probe(copy: Path, cache: Path) -> list[str]:
    env = {**os.environ, "PYTHONPATH": str(copy), "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_an_edited_constant_in_an_imported_module_recompiles_the_kernel(tmp_path):
    copy, cache = tmp_path / "src", tmp_path / "cache"
    shutil.copytree(PACKAGE, copy / "mrtabench", ignore=shutil.ignore_patterns("__pycache__"))
    assert _probe(copy, cache) == ["False", "0"]  # 1e-7 apart is no tie at EPS = 1e-9: compiled
    assert _probe(copy, cache) == ["False", "1"]  # unchanged sources: loaded from the cache
    base = copy / "mrtabench" / "allocators" / "base.py"
    text = base.read_text()
    assert "\nEPS = 1e-9" in text
    base.write_text(text.replace("\nEPS = 1e-9", "\nEPS = 1e-6", 1))  # now a tie: the lower id wins
    assert _probe(copy, cache) == ["True", "0"]  # recompiled, not the stale machine code


def test_the_stamp_covers_the_layer_and_what_it_imports():
    names = {str(p.relative_to(PACKAGE)) for p in covered_files()}
    assert {"sim/compiled/loop.py", "sim/compiled/teams/cbaa.py", "sim/planner_fast.py",
            "allocators/dga/kernels/evolution.py"} <= names
    assert {"allocators/base.py", "allocators/hipc.py", "sim/robot.py"} <= names  # constants read by kernels
    assert "sim/engine.py" not in names  # plain Python: an edit there recompiles nothing
    assert len(layer_digest()) == 64
