"""Hand-made races for the collision-intent layer (docs/benchmark.md, "Collision safety")."""

import numpy as np

from mrtabench.allocators import Allocator
from mrtabench.comms.bus import Bus
from mrtabench.comms.channel import parse_channel
from mrtabench.metrics.record import without_timing
from mrtabench.geometry import EAST, WEST, manhattan
from mrtabench.sim.shell import Simulation


class Nearest(Allocator):
    name = "test_nearest"

    def plan(self, view):
        if not view.valid_targets:
            return None
        return min(view.valid_targets, key=lambda c: (manhattan(view.cell, c), c))


def make_sim(starts, headings, targets, tracer=None, channel="ideal", g=5):
    n = len(starts)
    streams = [np.random.Generator(np.random.PCG64(k)) for k in range(3 + n)]
    loss = parse_channel(channel).build()
    loss.bind(n, streams[2])
    bus = Bus(n, loss, streams[1], observer=None)
    allocators = []
    for rid in range(n):
        a = Nearest()
        a.setup(rid, n, "minmax", streams[3 + rid])
        allocators.append(a)
    return Simulation(g, starts, headings, targets, allocators, bus, streams[0], tracer=tracer)


def first_entry(tracer, cell):
    return next((t, r) for t, r, c in tracer.entries if c == cell)


def test_same_cell_race_both_back_off(safety_tracer):
    starts = [(0, 2), (2, 2)]
    tracer = safety_tracer(starts)
    sim = make_sim(starts, [EAST, WEST], [(1, 2), (4, 0), (4, 4)], tracer)
    assert sim.run(first_wakes_s=[0.0, 0.01]) == "all_visited"
    # both announced (1, 2); each saw the other's intent at move time and backed off
    early = [(robot, cell) for t, robot, cell in tracer.collisions if t < 0.2]
    assert sorted(early) == [(0, (1, 2)), (1, (1, 2))]
    t, _ = first_entry(tracer, (1, 2))
    assert t > 0.3
    assert tracer.violations == []


def test_later_announcer_is_blocked_earlier_one_moves(safety_tracer):
    starts = [(0, 2), (2, 2)]
    tracer = safety_tracer(starts)
    sim = make_sim(starts, [EAST, WEST], [(1, 2), (4, 4)], tracer)
    sim.run(first_wakes_s=[0.0, 0.08])
    t, robot = first_entry(tracer, (1, 2))
    assert robot == 0 and abs(t - 0.1) < 1e-9
    assert tracer.collisions[0] == (0.08, 1, (1, 2))  # plan-time block from robot 0's intent
    assert not [c for c in tracer.collisions if c[1] == 0 and c[0] < 1.0]
    assert tracer.violations == []


def test_occupied_cell_protected_by_initial_intent_even_without_state_reports(safety_tracer):
    # Robot 0 plans at t=0 before any report arrived and state reports are all lost:
    # only robot 1's initial intent (which bypasses loss) protects its cell.
    starts = [(0, 2), (1, 2)]
    tracer = safety_tracer(starts)
    sim = make_sim(starts, [EAST, EAST], [(2, 2), (4, 0)], tracer, channel="bernoulli:1.0")
    sim.robots[1].phase = 99  # robot 1 never acts: it just sits on (1, 2)
    sim.act = (lambda original: (lambda robot: 10.0 if robot.rid == 1 else original(robot)))(sim.act)
    sim.cfg = type(sim.cfg)(max_events=60)
    sim.run(first_wakes_s=[0.0, 0.0])
    assert all(cell != (1, 2) for _, _, cell in tracer.entries)
    assert sim.recorder.collision_preventions[0] >= 1
    assert tracer.violations == []


def test_cell_left_is_protected_during_motion(safety_tracer):
    # Robot 0 moves east out of (1, 2); robot 1 right behind wants to follow into it.
    starts = [(1, 2), (0, 2)]
    tracer = safety_tracer(starts)
    sim = make_sim(starts, [EAST, EAST], [(3, 2), (2, 2)], tracer, g=6)
    sim.run(first_wakes_s=[0.0, 0.05])
    assert tracer.violations == []
    t0 = first_entry(tracer, (2, 2))
    follow = [t for t, r, c in tracer.entries if r == 1 and c == (1, 2)]
    assert not follow or follow[0] - t0[0] >= 1.5


def test_strict_perception_reading_is_safe_and_deterministic(safety_tracer):
    from mrtabench.allocators import resolve_setting
    from mrtabench.scenarios import nominal_scenarios
    from mrtabench.sim.config import ShellConfig
    from mrtabench.sim.engine import TrialSpec, build_simulation, run_trial

    scenario = nominal_scenarios(3).by_id(2)
    spec = TrialSpec(scenario, resolve_setting("cbaa"), "bernoulli:0.3", shell=ShellConfig(sense_at_rest=False))
    tracer = safety_tracer(scenario.starts)
    assert build_simulation(spec, tracer).run() == "all_visited"
    assert tracer.violations == []
    a, b = run_trial(spec).record, run_trial(spec).record
    assert without_timing(a) == without_timing(b)
