"""The front door: ``import mrtabench`` is light, and one import runs a trial."""

import subprocess
import sys

import pytest


def test_import_is_lazy_and_one_import_runs_a_trial():
    code = ("import sys, mrtabench; heavy = [m for m in ('mrtabench.sim.engine', 'pandas', 'numpy') "
            "if m in sys.modules]; assert not heavy, heavy; "
            "r = mrtabench.trial('cbaa', 'bernoulli:0.25', scenario_id=3).record; "
            "assert r['completed'] and r['implementation'] == 'cbaa/3' and r['comm_level'] == 0.25, r; "
            "print(r['s_max'])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) > 0


def test_front_door_matches_the_spec_path_and_validates():
    import mrtabench
    from mrtabench.metrics.record import without_timing
    from mrtabench.scenarios import nominal_scenarios
    direct = mrtabench.run_trial(mrtabench.TrialSpec(nominal_scenarios(4).by_id(3),
                                                     mrtabench.resolve_setting("pi", "minsum", depth=3),
                                                     mrtabench.parse_channel("gilbert_elliott:0.3"))).record
    door = mrtabench.trial("pi", "gilbert_elliott:0.3", scenario_id=3, objective="minsum", depth=3).record
    assert without_timing(door) == without_timing(direct)
    with pytest.raises(ValueError, match="depth must be an integer"):
        mrtabench.trial("pi", depth=0)
    with pytest.raises(ValueError, match="did you mean"):
        mrtabench.trial("cbaa", "bernouli:0.2")
    with pytest.raises(AttributeError):
        mrtabench.no_such_call
