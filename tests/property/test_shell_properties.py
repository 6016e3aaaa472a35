"""Property-based tests of the shell over random small scenarios, teams and loss levels."""

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mrtabench.allocators import ALLOCATORS, resolve_setting
from mrtabench.comms.bus import ALLOC, STATE
from mrtabench.scenarios import generate_scenarios
from mrtabench.sim.engine import TrialSpec, build_simulation, run_trial

from ..conftest import SafetyTracer

CHANNELS = st.one_of(
    st.just("ideal"),
    st.floats(0.0, 0.9).map(lambda p: f"bernoulli:{p:.3f}"),
    st.floats(0.05, 0.8).map(lambda p: f"gilbert_elliott:{p:.3f}"),
    st.floats(-60.0, -30.0).map(lambda s: f"rayleigh:{s:.2f}"),
)


@st.composite
def scenarios(draw):
    g = draw(st.integers(4, 10))
    n = draw(st.integers(1, min(4, g)))
    m = draw(st.integers(1, 8))
    trial = draw(st.integers(0, 4))
    seed = draw(st.integers(0, 2**31 - 1))
    return generate_scenarios(g, n, m, trial + 1, seed).by_id(trial)


def _check_trial(scenario, setting, channel):
    spec = TrialSpec(scenario, setting, channel)
    tracer = SafetyTracer(scenario.starts)
    sim = build_simulation(spec, tracer)
    termination = sim.run()
    assert tracer.violations == []
    bus = sim.bus
    n = scenario.n_robots
    droppable = bus.published[STATE] + bus.published[ALLOC]
    assert bus.delivered + bus.dropped + bus.in_flight_droppable() == droppable * (n - 1)
    if channel == "ideal":
        assert bus.dropped == 0
    if termination == "all_visited":
        assert all(t is not None for t in sim.recorder.first_time)
        assert sim.recorder.remaining == 0
    a = run_trial(spec).record
    b = run_trial(spec).record
    assert {k: v for k, v in a.items() if k != "alloc_time_s"} == {k: v for k, v in b.items() if k != "alloc_time_s"}
    assert a["completed"] == (termination == "all_visited")
    assert a["s_max"] <= a["s_sum"] and a["m_sum"] == a["m_state"] + a["m_intent"] + a["m_alloc"]
    if a["completed"]:
        assert not math.isnan(a["mission_time_s"]) and a["mission_time_s"] <= a["sim_time_s"] + 1e-9
    return a


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario=scenarios(), channel=CHANNELS)
def test_cbaa_random_trials_are_safe_consistent_and_reproducible(scenario, channel):
    record = _check_trial(scenario, resolve_setting("cbaa"), channel)
    assert record["termination"] in ("all_visited", "event_cap", "stagnation")
    assert record["termination"] == "all_visited"


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario=scenarios(), channel=CHANNELS, pick=st.integers(0, 100))
def test_every_registered_allocator_random_trials(scenario, channel, pick):
    names = ALLOCATORS.names()
    name = names[pick % len(names)]
    record = _check_trial(scenario, resolve_setting(name, "minmax"), channel)
    assert record["termination"] != "error", record["error"]
