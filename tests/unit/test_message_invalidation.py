"""A goal lost to an allocator message does not cancel the current cycle.

See docs/benchmark.md, "Event loop".
"""

import numpy as np
import pytest

from mrtabench.allocators import Allocator, AllocatorMessage
from mrtabench.comms.bus import Bus
from mrtabench.comms.channel import parse_channel
from mrtabench.geometry import NORTH, SOUTH
from mrtabench.sim.config import ShellConfig
from mrtabench.sim.shell import Simulation


class Revoking(Allocator):
    """Robot 0 goes for the first valid cell; robot 1's first flush revokes robot 0's goal."""

    name = "test_revoking"

    def setup(self, robot_id, n_robots, objective, rng):
        super().setup(robot_id, n_robots, objective, rng)
        self.sent = False

    def plan(self, view):
        return view.valid_targets[0] if self.robot_id == 0 else None

    def flush(self, view):
        if self.robot_id == 1 and not self.sent:
            self.sent = True
            return [AllocatorMessage(1, None)]
        return ()

    def receive(self, message, view):
        return self.robot_id == 0


class Calls:
    def __init__(self):
        self.calls, self.moves = [], []

    def allocator_call(self, t, robot, goal, elapsed, route):
        self.calls.append((t, robot))

    def moved(self, t, robot, cell, heading, first, is_target):
        self.moves.append((t, robot, cell))

    def __getattr__(self, name):
        return lambda *args, **kwargs: None


def run(cancels):
    streams = [np.random.Generator(np.random.PCG64(k)) for k in range(5)]
    loss = parse_channel("ideal").build()
    loss.bind(2, streams[2])
    allocators = []
    for rid in range(2):
        allocator = Revoking()
        allocator.setup(rid, 2, "minmax", streams[3 + rid])
        allocators.append(allocator)
    tracer = Calls()
    # robot 0 faces north, its target lies south: a reversal (two quarter turns) precedes the move
    sim = Simulation(6, [(2, 3), (5, 5)], [NORTH, SOUTH], [(2, 0)], allocators, Bus(2, loss, streams[1]),
                     streams[0], ShellConfig(message_cancels_cycle=cancels), tracer=tracer)
    sim.run(first_wakes_s=[0.0, 0.01])
    first_move = next(t for t, robot, _ in tracer.moves if robot == 0)
    calls_before = [t for t, robot in tracer.calls if robot == 0 and t < first_move]
    calls_after = [t for t, robot in tracer.calls if robot == 0 and t > first_move]
    return first_move, calls_before, calls_after


def test_pending_turn_and_move_survive_a_message_invalidation():
    first_move, calls_before, calls_after = run(cancels=False)
    assert calls_before == [0.0]                    # the revoked cycle was not re-planned
    assert first_move == pytest.approx(0.3 + 0.3 + 0.1)   # turn, turn, settle, move
    assert calls_after[0] > first_move + 1.4        # re-plan at the next planning wake


def test_named_option_cancels_the_cycle():
    first_move, calls_before, _ = run(cancels=True)
    assert calls_before[0] == 0.0 and len(calls_before) == 2   # re-planned at its next wake
