"""The twin guard end to end: an edited built-in allocator runs its edited Python code, a
subclass runs its own, and every record says which code ran (``engine``)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mrtabench import twins
from mrtabench.allocators import ALLOCATORS, register, resolve_setting, with_params
from mrtabench.allocators.cbaa import CBAA
from mrtabench.metrics.record import EXTRA_COLUMNS, behaviour
from mrtabench.prealloc import PreallocSpec, run_prealloc
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, error_record, run_trial

SRC = Path(twins.PACKAGE_ROOT).parent
#: The bid of CBAA's ``plan`` (the issue's edit: bid ``REWARD + distance``, the farthest target).
NEAREST_BID = "bid = REWARD - view.distance(view.cell, cell) / view.speed"
FARTHEST_BID = "bid = REWARD + view.distance(view.cell, cell) / view.speed"


def _spec(algorithm: str, scenario_id: int = 3, channel: str = "ideal", **params) -> TrialSpec:
    setting = resolve_setting(algorithm, "minmax", **params)
    return TrialSpec(nominal_scenarios(scenario_id + 1).by_id(scenario_id), setting, channel)


def _trial_in_a_copy(tmp_path: Path, edit=None) -> tuple[dict, list[str]]:
    """``mrtabench trial --algorithm cbaa --scenario-id 3 --json`` on a copy of ``src/``
    (after ``edit(copy_root)``), with its own Numba cache; returns the record and the
    non-empty stderr lines."""
    copy = tmp_path / "src"
    shutil.copytree(SRC / "mrtabench", copy / "mrtabench", ignore=shutil.ignore_patterns("__pycache__"))
    if edit is not None:
        edit(copy / "mrtabench")
    env = {**os.environ, "PYTHONPATH": str(copy), "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    command = [sys.executable, "-m", "mrtabench.cli", "trial", "--algorithm", "cbaa", "--scenario-id", "3", "--json"]
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout), [line for line in done.stderr.splitlines() if line.strip()]


def _farthest_bid(root: Path) -> None:
    path = root / "allocators" / "cbaa.py"
    text = path.read_text()
    assert text.count(NEAREST_BID) == 1, "CBAA's plan no longer bids as this test expects; update NEAREST_BID"
    path.write_text(text.replace(NEAREST_BID, FARTHEST_BID))


def test_an_edited_built_in_allocator_runs_its_python_code_and_says_so(tmp_path):
    unedited = run_trial(_spec("cbaa"), compiled=False).record  # the record the compiled twin gives too
    record, err = _trial_in_a_copy(tmp_path, _farthest_bid)
    assert record["engine"] == "python" and record["termination"] != "error"
    assert (record["s_sum"], record["m_alloc"]) != (unedited["s_sum"], unedited["m_alloc"])
    assert len(err) == 1, err
    assert err[0].startswith("mrtabench: allocators/cbaa.py changed since the compiled CBAA twin (sim/compiled/teams/cbaa.py) "
                             "was verified; running the Python reference (record engine=python)")


def test_an_edited_copy_with_the_edit_undone_is_current_again(tmp_path):
    """The digests key on content, not on file times: rewriting a file unchanged keeps the twin."""
    def touch(root):
        path = root / "allocators" / "cbaa.py"
        path.write_text(path.read_text())
        path = root / "comms" / "bus.py"
        path.write_text(path.read_text())
    code = ("import sys; from mrtabench import twins; "
            "sys.exit(0 if all(twins.current(n) for n in twins.TWINS) else 1)")
    copy = tmp_path / "src"
    shutil.copytree(SRC / "mrtabench", copy / "mrtabench", ignore=shutil.ignore_patterns("__pycache__"))
    touch(copy / "mrtabench")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(copy)}, timeout=120, check=False)
    assert done.returncode == 0 and done.stderr == "", done.stderr


class NoOutbidCBAA(CBAA):
    """CBAA whose robots never outbid a peer: a cell another robot holds is never claimable."""

    name = "t_no_outbid_cbaa"

    def claimable(self, cell, bid):
        owner = self.winner.get(cell)
        return owner is None or owner == self.robot_id


@pytest.fixture
def no_outbid():
    register(NoOutbidCBAA)
    yield
    ALLOCATORS.remove(NoOutbidCBAA.name)


def test_a_subclass_of_a_built_in_runs_its_own_python_code(no_outbid, capsys):
    changed = [0, 0]
    for scenario_id in range(4):
        base = run_trial(_spec("cbaa", scenario_id, "bernoulli:0.25")).record
        sub = run_trial(_spec(NoOutbidCBAA.name, scenario_id, "bernoulli:0.25")).record
        assert sub["engine"] == "python" and sub["error"] == ""
        changed[0] += behaviour(sub) != {**behaviour(base), "algorithm": sub["algorithm"],
                                         "trial_id": sub["trial_id"], "implementation": sub["implementation"]}
        changed[1] += (sub["s_sum"], sub["m_alloc"]) != (base["s_sum"], base["m_alloc"])
    assert changed[0] >= 3 and changed[1] >= 3
    assert "changed since" not in capsys.readouterr().err  # a subclass is no stale twin: nothing to report


def test_the_engine_column_says_which_code_ran():
    assert EXTRA_COLUMNS[-1] == "engine"
    assert all(twins.current(name) for name in ("shell", "cbaa", "dga")), "stale digests: see tests/unit/test_twins.py"
    cbaa = _spec("cbaa")
    compiled, python = run_trial(cbaa).record, run_trial(cbaa, compiled=False).record
    assert (compiled["engine"], python["engine"]) == ("compiled", "python")
    assert behaviour(compiled) == behaviour(python)
    dga = _spec("dga", generations=6)
    reference = TrialSpec(dga.scenario, with_params(dga.setting, {"backend": "reference"}), dga.channel)
    assert run_trial(dga).record["engine"] == "kernels"
    assert run_trial(reference).record["engine"] == "python"  # explicit reference backend: Python operators
    assert error_record(cbaa, "RuntimeError: boom")["engine"] == ""  # no engine was chosen


def test_a_stale_twin_runs_the_python_reference_with_the_same_behaviour(monkeypatch):
    """With a digest stale (faked here), CBAA runs in the Python shell and DGA's fast backend
    runs the reference operators; the records are the twins' but for ``engine``."""
    cbaa, dga = _spec("cbaa", 1, "bernoulli:0.25"), _spec("dga", 1, "bernoulli:0.25", generations=6)
    verified = [run_trial(cbaa).record, run_trial(dga).record]
    monkeypatch.setattr(twins, "current", lambda name: name not in ("cbaa", "dga"))
    stale = [run_trial(cbaa).record, run_trial(dga).record]
    assert [r["engine"] for r in verified] == ["compiled", "kernels"]
    assert [r["engine"] for r in stale] == ["python", "python"]
    assert [behaviour(r) for r in verified] == [behaviour(r) for r in stale]
    monkeypatch.setattr(twins, "current", lambda name: name != "shell")
    assert run_trial(cbaa).record["engine"] == "python"  # the team is verified, the loop is not


def test_prealloc_records_say_which_code_ran():
    scenario = nominal_scenarios(1).by_id(0)
    record = run_prealloc(PreallocSpec(scenario, resolve_setting("cbaa", "minmax")))
    assert record["engine"] == "python" and record["termination"] != "error"


def test_a_learning_session_records_its_engine():
    from mrtabench.envs import AllocationSession
    scenario = nominal_scenarios(1).by_id(0)
    for compiled, engine in ((True, "compiled"), (False, "python")):
        session = AllocationSession(scenario, "ideal", compiled=compiled)
        while not session.done:
            session.decide(int(np.flatnonzero(session.observation["action_mask"])[0]))
        assert session.record().record["engine"] == engine
