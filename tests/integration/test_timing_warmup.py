"""Timing excludes compilation: a timed trial warms its compiled paths first.

See docs/design.md, "Records".

Run in fresh interpreters, because compiled code is loaded once per process.
"""

import json
import subprocess
import sys

import pytest

_COMPILES = r"""
import json, sys, time, types
import numba
import mrtabench.sim.engine as engine
from mrtabench.allocators import resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial

def signatures():
    out = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("mrtabench"):
            for attr, value in vars(module).items():
                if isinstance(value, numba.core.dispatcher.Dispatcher):
                    out[f"{name}.{attr}"] = len(value.signatures)
    return out

at_first_tick = []

def clock():  # the trial's allocator clock: note what is compiled when it first ticks
    if not at_first_tick:
        at_first_tick.append(signatures())
    return time.perf_counter()

engine.time = types.SimpleNamespace(perf_counter=clock)
spec = TrialSpec(nominal_scenarios(1).scenarios[0], resolve_setting("dga", "minmax"), timing=True)
cold = signatures()
run_trial(spec)
print(json.dumps({"cold": sum(cold.values()), "warm": at_first_tick[0], "after": signatures()}))
"""

_RATIO = r"""
import json
from mrtabench.allocators import resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial

spec = TrialSpec(nominal_scenarios(1).scenarios[0], resolve_setting("dga", "minmax"), timing=True)
times = [run_trial(spec).record["alloc_time_s"] for _ in range(4)]
print(json.dumps(times))
"""


def _fresh(code):
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_timed_trial_compiles_nothing_inside_the_clock():
    out = _fresh(_COMPILES)
    assert sum(out["warm"].values()) > out["cold"]      # compiled code was loaded before the clock ran
    assert out["after"] == out["warm"]                  # and none while it ran


@pytest.mark.slow
def test_fresh_process_timing_matches_a_warm_repeat():
    """Without the warm-up the first trial booked ~5x its repeat (224 vs 43 ms)."""
    first, *repeats = _fresh(_RATIO)
    warm = sorted(repeats)[1]
    assert first < 2.0 * warm, (first, repeats)
