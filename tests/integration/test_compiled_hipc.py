"""HIPC in the compiled shell loop (:mod:`mrtabench.sim.core`) gives the Python shell's trials.

:class:`~mrtabench.allocators.hipc.HIPC` on the Python :class:`~mrtabench.sim.shell.Simulation`
is the reference. ``run_trial`` runs a HIPC team with a depth up to ``core.MAX_LIST`` in the
compiled loop: claim tables, bundles, pending releases, the plan key of its idle memo and
the prediction trackers included; the record, robot and target tables must be the Python
shell's (the timing columns aside).
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from mrtabench.allocators import resolve_setting
from mrtabench.allocators.hipc import BAD_PREDICTION_LIMIT, HIPC
from mrtabench.scenarios import generate_scenarios, nominal_scenarios
from mrtabench.sim import core
from mrtabench.sim.config import ShellConfig
from mrtabench.sim.engine import TrialSpec, build_simulation, run_trial

from .test_compiled_cbaa import SHELLS, _pair
from .test_compiled_core import CHANNELS, _compiled_trial, _differences

#: Both objectives' defaults (depths 2 and 8), then depths 1 and 4.
VARIANTS = (("minmax", {}), ("minsum", {}), ("minmax", {"depth": 1}), ("minsum", {"depth": 4}))


@pytest.mark.parametrize("channel", CHANNELS)
def test_hipc_trials_give_the_python_shells_records(channel):
    """Nominal and 8-robot layouts, three shell variants, four depths over both objectives."""
    totals = dict.fromkeys(("collision_preventions", "stall_recoveries", "quarantines", "m_alloc",
                            "copies_dropped"), 0)
    scenarios = nominal_scenarios(6).scenarios + generate_scenarios(12, 8, 20, 2, 31).scenarios
    traffic = {}
    for scenario in scenarios:
        for shell in SHELLS:
            for objective, variant in VARIANTS:
                spec = TrialSpec(scenario, resolve_setting("hipc", objective, **variant), channel, shell=shell)
                reference, fast = _pair(spec)
                assert reference.record["error"] == "" and fast.record["error"] == ""
                assert _differences(reference, fast) == {}, (channel, scenario.scenario_id, shell, variant)
                for name in totals:
                    totals[name] += reference.record[name]
                key = (objective, tuple(variant.items()))
                traffic[key] = traffic.get(key, 0) + reference.record["bytes_alloc"]
    lossy = channel != "ideal"
    heavy = channel.startswith(("bernoulli", "gilbert"))  # heavy loss: blocked goals get quarantined
    assert totals["collision_preventions"] > 0 and totals["stall_recoveries"] > 0 and totals["m_alloc"] > 0, totals
    assert (totals["copies_dropped"] > 0) == lossy and (totals["quarantines"] > 0 or not heavy), totals
    assert len(set(traffic.values())) == len(VARIANTS)  # the depths made different trials


def test_large_hipc_teams_with_excluded_peers_event_caps_and_stagnation_give_the_python_shells_records():
    """16- and 8-robot teams under loss: peers leave and rejoin planning neighbourhoods (the
    check below finds bad-prediction counts at the limit in the Python reference)."""
    shells = (ShellConfig(), replace(ShellConfig(), max_events=300), replace(ShellConfig(), max_stagnant_events=5))
    terminations, excluded = set(), 0
    for scenario in generate_scenarios(19, 16, 60, 1, 5).scenarios + generate_scenarios(12, 8, 20, 2, 31).scenarios:
        for shell in shells:
            for objective in ("minmax", "minsum"):
                spec = TrialSpec(scenario, resolve_setting("hipc", objective), "bernoulli:0.3", shell=shell)
                reference, fast = _pair(spec)
                assert _differences(reference, fast) == {}, (scenario.scenario_id, shell, objective)
                terminations.add(reference.record["termination"])
                sim = build_simulation(spec)
                sim.run()
                excluded += sum(count >= BAD_PREDICTION_LIMIT for a in sim.allocators for count in a.tracker.bad.values())
    assert {"all_visited", "event_cap", "stagnation"} <= terminations
    assert excluded > 0


def test_a_started_hipc_trial_is_taken_over_and_timed_trials_book_the_loops_work():
    setting = resolve_setting("hipc", "minsum")
    for scenario in nominal_scenarios(4).scenarios:
        spec = TrialSpec(scenario, setting, "gilbert_elliott:0.3")
        assert _differences(run_trial(spec, compiled=False), _compiled_trial(spec, start_compiled=False)) == {}
        reference, fast = _pair(replace(spec, timing=True))
        assert _differences(reference, fast) == {}
        assert fast.record["alloc_calls"] == reference.record["alloc_calls"] > 0
        assert 0.0 < fast.record["alloc_entry_time_s"] < fast.record["alloc_time_s"] < 0.1


def test_hipc_teams_the_loop_does_not_run_keep_the_python_shell():
    scenario = nominal_scenarios(1).scenarios[0]
    deep = TrialSpec(scenario, resolve_setting("hipc", "minmax", depth=core.MAX_LIST + 1), "ideal")
    assert not core.supports(build_simulation(deep), deep)
    spec = TrialSpec(scenario, resolve_setting("hipc", "minmax"), "ideal")

    class Variant(HIPC):
        pass

    sim = build_simulation(spec)
    sim.allocators[1].__class__ = Variant
    assert not core.supports(sim, spec)
    started = build_simulation(spec)
    started.start()
    started.allocators[0].plan(started.view(started.robots[0]))
    with pytest.raises(ValueError, match="before their first call"):
        core.CompiledShell(started)
