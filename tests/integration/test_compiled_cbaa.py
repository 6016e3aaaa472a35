"""CBAA in the compiled shell loop (:mod:`mrtabench.sim.core`) gives the Python shell's trials.

:class:`~mrtabench.allocators.cbaa.CBAA` on the Python :class:`~mrtabench.sim.shell.Simulation`
is the reference. ``run_trial`` runs a CBAA team's static trial on the empty grid in the
compiled loop, the allocator's tables included; the record, robot and target tables must
be the Python shell's (the timing columns aside, which measure different code).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mrtabench.allocators import resolve_setting
from mrtabench.allocators.cbaa import CBAA
from mrtabench.scenarios import generate_scenarios, nominal_scenarios
from mrtabench.sim import core
from mrtabench.sim.config import ShellConfig
from mrtabench.sim.engine import TrialSpec, build_simulation, run_trial, trial_result

from .test_compiled_core import CHANNELS, _compiled_trial, _differences

SHELLS = (ShellConfig(), replace(ShellConfig(), stall_s=0.6), replace(ShellConfig(), message_cancels_cycle=True))


def _pair(spec: TrialSpec):
    """The trial in the Python shell and in the compiled loop (``run_trial`` picks the latter)."""
    sim = build_simulation(spec)
    assert core.supports(sim, spec)
    return run_trial(spec, compiled=False), run_trial(spec)


@pytest.mark.parametrize("channel", CHANNELS)
def test_cbaa_trials_give_the_python_shells_records(channel):
    """Nominal and 8-robot layouts, three shell variants, both completion-release rules."""
    totals = dict.fromkeys(("collision_preventions", "stall_recoveries", "quarantines", "m_alloc", "copies_dropped"), 0)
    rules_differ = 0
    scenarios = nominal_scenarios(10).scenarios + generate_scenarios(12, 8, 20, 2, 31).scenarios
    for scenario in scenarios:
        for shell in SHELLS:
            records = []
            for releases in (True, False):
                setting = resolve_setting("cbaa", "minmax", completion_releases=releases)
                spec = TrialSpec(scenario, setting, channel, shell=shell)
                reference, fast = _pair(spec)
                assert reference.record["error"] == "" and fast.record["error"] == ""
                assert _differences(reference, fast) == {}, (channel, scenario.scenario_id, shell, releases)
                records.append(reference.record)
                for name in totals:
                    totals[name] += reference.record[name]
            rules_differ += records[0]["m_alloc"] != records[1]["m_alloc"]
    lossy = channel != "ideal"
    heavy = channel.startswith(("bernoulli", "gilbert"))  # heavy loss: blocked goals get quarantined
    assert totals["collision_preventions"] > 0 and totals["stall_recoveries"] > 0 and totals["m_alloc"] > 0, totals
    assert (totals["copies_dropped"] > 0) == lossy and (totals["quarantines"] > 0 or not heavy), totals
    assert rules_differ > 0  # the release rule took effect, so both rules were compared


def test_large_teams_event_caps_and_stagnation_give_the_python_shells_records():
    setting = resolve_setting("cbaa", "minmax")
    shells = (ShellConfig(), replace(ShellConfig(), max_events=300), replace(ShellConfig(), max_stagnant_events=5))
    terminations = set()
    for scenario in generate_scenarios(19, 16, 60, 1, 5).scenarios + generate_scenarios(12, 8, 20, 2, 31).scenarios:
        for shell in shells:
            spec = TrialSpec(scenario, setting, "bernoulli:0.3", shell=shell)
            reference, fast = _pair(spec)
            assert _differences(reference, fast) == {}, (scenario.scenario_id, shell)
            terminations.add(reference.record["termination"])
    assert {"all_visited", "event_cap", "stagnation"} <= terminations


def test_a_started_cbaa_trial_is_taken_over_before_the_first_call():
    """The loop takes a started simulation over (state reports and intents in flight, no
    allocator state yet) and gives the same trial."""
    setting = resolve_setting("cbaa", "minmax")
    for scenario in nominal_scenarios(4).scenarios:
        spec = TrialSpec(scenario, setting, "rayleigh:-45")
        assert _differences(run_trial(spec, compiled=False), _compiled_trial(spec, start_compiled=False)) == {}


def test_a_cbaa_trial_whose_bus_queue_must_grow_gives_the_same_records():
    """Before an event whose copies might not fit, the loop returns and its bus queue doubles."""
    setting = resolve_setting("cbaa", "minmax")
    scenario = generate_scenarios(12, 8, 20, 1, 31).scenarios[0]
    spec = TrialSpec(scenario, setting, "ideal")
    sim = build_simulation(spec)
    shell = core.CompiledShell(sim, start=True)
    tables = list(shell.tables)
    size, copies = int(tables[core.K_STATE][core.S_BSIZE]), int(tables[core.K_ICFG][core.I_COPIES])
    small = size + copies + 1
    bus_i = np.ascontiguousarray(tables[core.K_BUS_I][:small])
    tables[core.K_BUS_T], tables[core.K_BUS_I], tables[core.K_BUS_F] = (
        tables[core.K_BUS_T][:small].copy(), bus_i, bus_i.view(np.float64))
    shell.tables = tuple(tables)
    assert shell.advance() == "all_visited"
    assert shell.tables[core.K_BUS_T].shape[0] >= 2 * small  # it grew
    assert _differences(run_trial(spec, compiled=False), trial_result(spec, sim)) == {}


def test_timed_cbaa_trials_book_the_loops_allocator_work():
    setting = resolve_setting("cbaa", "minmax")
    for scenario in nominal_scenarios(4).scenarios:
        spec = TrialSpec(scenario, setting, "bernoulli:0.3", timing=True)
        reference, fast = _pair(spec)
        assert _differences(reference, fast) == {}
        assert fast.record["alloc_calls"] == reference.record["alloc_calls"] > 0
        assert 0.0 < fast.record["alloc_entry_time_s"] < fast.record["alloc_time_s"] < 0.1
        per_robot = sum(row["alloc_time_s"] for row in fast.robots)
        assert per_robot == pytest.approx(fast.record["alloc_time_s"])


def test_teams_the_loop_does_not_run_as_cbaa_keep_the_python_shell():
    scenario = nominal_scenarios(1).scenarios[0]
    spec = TrialSpec(scenario, resolve_setting("cbaa", "minmax"), "ideal")

    class Variant(CBAA):  # a subclass may change the rules
        pass

    sim = build_simulation(spec)
    sim.allocators[0].__class__ = Variant
    assert not core.supports(sim, spec)
    mixed = build_simulation(spec)
    mixed.allocators[1].completion_releases = False
    assert not core.supports(mixed, spec)
    started = build_simulation(spec)
    started.start()
    started.allocators[0].plan(started.view(started.robots[0]))  # the allocator has state now
    with pytest.raises(ValueError, match="before their first call"):
        core.CompiledShell(started)
