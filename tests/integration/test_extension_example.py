"""The documented extension example registers, passes conformance and runs in a trial."""

import importlib.util
import sys
from pathlib import Path

import pytest

from mrtabench.allocators import ALLOCATORS, resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial
from mrtabench.testing import check_allocator

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "greedy_nearest.py"


@pytest.fixture
def greedy():
    spec = importlib.util.spec_from_file_location("greedy_nearest_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # pickling needs the module importable by name
    spec.loader.exec_module(module)
    yield module
    ALLOCATORS.remove("greedy_nearest")
    sys.modules.pop(spec.name, None)


def test_greedy_nearest_passes_conformance_and_completes(greedy):
    check_allocator("greedy_nearest")
    setting = resolve_setting("greedy_nearest")
    assert setting.record_objective == "shared"
    for scenario in nominal_scenarios(5).scenarios:
        record = run_trial(TrialSpec(scenario, setting, "bernoulli:0.25")).record
        assert record["completed"] and record["m_alloc"] > 0
