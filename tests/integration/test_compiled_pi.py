"""PI in the compiled shell loop (:mod:`mrtabench.sim.core`) gives the Python shell's trials.

:class:`~mrtabench.allocators.pi.PI` on the Python :class:`~mrtabench.sim.shell.Simulation` is
the reference. ``run_trial`` runs a PI team with the published merge (both of our options
off) and a depth up to ``core.MAX_LIST`` in the compiled loop, its claim tables, paths and
snapshot records included; the record, robot and target tables must be the Python shell's
(the timing columns aside).
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from mrtabench.allocators import resolve_setting
from mrtabench.allocators.pi import PI
from mrtabench.scenarios import generate_scenarios, nominal_scenarios
from mrtabench.sim import core
from mrtabench.sim.config import ShellConfig
from mrtabench.sim.engine import TrialSpec, build_simulation, run_trial

from .test_compiled_cbaa import SHELLS, _pair
from .test_compiled_core import CHANNELS, _compiled_trial, _differences

#: Both objectives' defaults (depths 2 and 5), then depths 1 and 8.
VARIANTS = (("minmax", {}), ("minsum", {}), ("minmax", {"depth": 1}), ("minsum", {"depth": 8}))


@pytest.mark.parametrize("channel", CHANNELS)
def test_pi_trials_give_the_python_shells_records(channel):
    """Nominal and 8-robot layouts, three shell variants, four depths over both objectives."""
    totals = dict.fromkeys(("collision_preventions", "stall_recoveries", "quarantines", "m_alloc",
                            "copies_dropped"), 0)
    scenarios = nominal_scenarios(6).scenarios + generate_scenarios(12, 8, 20, 2, 31).scenarios
    traffic = {}
    for scenario in scenarios:
        for shell in SHELLS:
            for objective, variant in VARIANTS:
                spec = TrialSpec(scenario, resolve_setting("pi", objective, **variant), channel, shell=shell)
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


def test_large_pi_teams_event_caps_and_stagnation_give_the_python_shells_records():
    shells = (ShellConfig(), replace(ShellConfig(), max_events=300), replace(ShellConfig(), max_stagnant_events=5))
    terminations = set()
    for scenario in generate_scenarios(19, 16, 60, 1, 5).scenarios + generate_scenarios(12, 8, 20, 2, 31).scenarios:
        for shell in shells:
            for objective in ("minmax", "minsum"):
                reference, fast = _pair(TrialSpec(scenario, resolve_setting("pi", objective), "bernoulli:0.3",
                                                  shell=shell))
                assert _differences(reference, fast) == {}, (scenario.scenario_id, shell, objective)
                terminations.add(reference.record["termination"])
    assert {"all_visited", "event_cap", "stagnation"} <= terminations


def test_a_started_pi_trial_is_taken_over_and_timed_trials_book_the_loops_work():
    setting = resolve_setting("pi", "minsum")
    for scenario in nominal_scenarios(4).scenarios:
        spec = TrialSpec(scenario, setting, "gilbert_elliott:0.3")
        assert _differences(run_trial(spec, compiled=False), _compiled_trial(spec, start_compiled=False)) == {}
        reference, fast = _pair(replace(spec, timing=True))
        assert _differences(reference, fast) == {}
        assert fast.record["alloc_calls"] == reference.record["alloc_calls"] > 0
        assert 0.0 < fast.record["alloc_entry_time_s"] < fast.record["alloc_time_s"] < 0.1


def test_pi_teams_the_loop_does_not_run_keep_the_python_shell():
    scenario = nominal_scenarios(1).scenarios[0]
    for option in ("deferred_rescoring", "answer_rejected"):  # ours stay in Python
        spec = TrialSpec(scenario, resolve_setting("pi", "minmax", **{option: True}), "ideal")
        assert not core.supports(build_simulation(spec), spec)
    spec = TrialSpec(scenario, resolve_setting("pi", "minmax"), "ideal")

    class Variant(PI):
        pass

    sim = build_simulation(spec)
    sim.allocators[3].__class__ = Variant
    assert not core.supports(sim, spec)
    started = build_simulation(spec)
    started.start()
    started.allocators[0].plan(started.view(started.robots[0]))
    with pytest.raises(ValueError, match="before their first call"):
        core.CompiledShell(started)
