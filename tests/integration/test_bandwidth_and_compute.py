"""Bytes on the bus (record columns) and compute-aware timing, over the registered allocators."""

import json
import math

import pytest

from mrtabench.allocators import ALLOCATORS, AllocatorMessage, resolve_setting
from mrtabench.cli import main
from mrtabench.comms import bus as bus_module
from mrtabench.comms.bus import ALLOC
from mrtabench.comms.encoding import decode, encode, encoded_size
from mrtabench.scenarios import nominal_scenarios
from mrtabench.metrics.record import NON_BEHAVIOUR_COLUMNS
from mrtabench.sim.compute import ComputeModel, parse_compute
from mrtabench.sim.engine import TrialSpec, build_simulation, run_trial

ALGORITHMS = ALLOCATORS.names()
SCENARIOS = nominal_scenarios(6)


def spec(name, scenario_id=1, channel="bernoulli:0.2", compute="off", objective="minmax"):
    return TrialSpec(SCENARIOS[scenario_id], resolve_setting(name, objective), channel,
                     compute=parse_compute(compute))


def same_except(a, b, *columns):
    def clean(record):
        return {k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in record.items() if k not in columns}
    return clean(a) == clean(b)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_bytes_columns_equal_the_sum_of_encoded_messages(name, monkeypatch):
    seen = []

    def counting(message):
        seen.append(message)
        return encoded_size(message)

    compiled = run_trial(spec(name)).record  # a silent allocator's trial runs in the compiled loop
    monkeypatch.setattr(bus_module, "encoded_size", counting)
    # the Python shell, whose bus sizes every publication (the compiled loop sizes its state
    # and intent reports once): the same columns
    record = run_trial(spec(name), compiled=False).record
    assert record["termination"] == "all_visited", record["error"]
    assert all(compiled[k] == record[k] for k in ("m_sum", "m_alloc", "bytes_sent", "bytes_alloc", "bytes_per_step"))
    assert len(seen) == record["m_sum"]
    assert record["bytes_sent"] == sum(len(encode(m)) for m in seen)
    alloc = [m for m in seen if isinstance(m, AllocatorMessage)]
    assert len(alloc) == record["m_alloc"]
    assert record["bytes_alloc"] == sum(encoded_size(m) for m in alloc)
    assert record["bytes_per_step"] == record["bytes_sent"] / record["s_sum"]
    for message in seen:  # every message type of every allocator has a documented encoding
        assert type(decode(encode(message))) is type(message)


def test_cbaa_bytes_match_the_fixed_sizes_and_repeat():
    first, second = run_trial(spec("cbaa")).record, run_trial(spec("cbaa")).record
    assert first["bytes_sent"] == 8 * first["m_state"] + 10 * first["m_intent"] + 10 * first["m_alloc"]
    assert first["bytes_alloc"] == 10 * first["m_alloc"]
    assert same_except(first, second)


def test_dmchba_sends_no_allocator_bytes():
    record = run_trial(spec("dmchba")).record
    assert record["m_alloc"] == 0 and record["bytes_alloc"] == 0
    assert record["bytes_sent"] == 8 * record["m_state"] + 10 * record["m_intent"]


@pytest.mark.parametrize("name", ALGORITHMS)
@pytest.mark.parametrize("zero", ["modeled:0", "modeled:0,0", "measured:0"])
def test_zero_cost_reproduces_the_baseline_exactly(name, zero):
    base = run_trial(spec(name)).record
    other = run_trial(spec(name, compute=zero)).record
    assert base["compute_mode"] == "off" and other["compute_mode"] == parse_compute(zero).label
    assert other["compute_delay_s"] == 0.0
    assert same_except(base, other, "compute_mode", *NON_BEHAVIOUR_COLUMNS)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_modeled_cost_is_bit_identical_across_runs_and_delays_the_mission(name):
    model = "modeled:0.4,0.002"
    a, b = run_trial(spec(name, compute=model)).record, run_trial(spec(name, compute=model)).record
    assert a["termination"] == "all_visited", a["error"]
    assert same_except(a, b)  # NaN alloc_time_s compared as equal: no clock is read
    assert math.isnan(a["alloc_time_s"])
    assert a["compute_delay_s"] >= 0.4 * a["alloc_calls"]
    base = run_trial(spec(name)).record
    assert a["mission_time_s"] != base["mission_time_s"]


def test_base_only_cost_is_charged_once_per_call():
    record = run_trial(spec("cbaa", compute="modeled:0.25")).record
    assert record["compute_delay_s"] == pytest.approx(0.25 * record["alloc_calls"])


def test_messages_of_a_call_leave_after_the_thought():
    thinking = build_simulation(spec("cbaa", channel="ideal", compute="modeled:1.0"))
    baseline = build_simulation(spec("cbaa", channel="ideal"))
    for sim in (thinking, baseline):
        log = []
        publish = sim.bus.publish

        def logged(time_s, sender, category, message, positions, publish=publish, log=log):
            log.append((time_s, category))
            publish(time_s, sender, category, message, positions)

        sim.bus.publish = logged
        sim.log = log
        sim.run()
    first_alloc = lambda sim: min(t for t, c in sim.log if c == ALLOC)  # noqa: E731
    assert first_alloc(baseline) < 0.2  # first wakes are within 0.16 s
    assert first_alloc(thinking) >= 1.0


def test_measured_mode_reads_the_clock():
    record = run_trial(spec("cbaa", compute="measured:1000")).record
    assert record["compute_mode"] == "measured:1000"
    assert record["alloc_time_s"] > 0   # the thinking delay charges the entry point (a call), not message work
    assert record["compute_delay_s"] == pytest.approx(1000 * record["alloc_entry_time_s"])


def test_compute_model_validation():
    assert parse_compute("off") == ComputeModel()
    assert parse_compute("Modeled:0.1,0.02") == ComputeModel("modeled", base_s=0.1, per_pair_s=0.02)
    assert parse_compute("measured:20").label == "measured:20"
    for bad in ("fast", "modeled:", "modeled:a", "modeled:1,2,3", "measured:-1", "modeled:inf", "off:1"):
        with pytest.raises(ValueError):
            parse_compute(bad)
    with pytest.raises(ValueError):
        ComputeModel("sometimes")


def test_trial_command_compute_flag(capsys):
    assert main(["trial", "--algorithm", "cbaa", "--scenario-id", "1", "--compute", "modeled:0.1", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["compute_mode"] == "modeled:0.1,0" and record["compute_delay_s"] > 0
    assert record["bytes_sent"] > 0 and record["bytes_per_step"] > 0
    assert main(["trial", "--algorithm", "cbaa", "--scenario-id", "1", "--compute", "turbo"]) == 2
    assert "compute model" in capsys.readouterr().err
