"""Hand-driving helpers for the consensus allocator tests (ACBBA, PI, HIPC, CBAA)."""

from __future__ import annotations

import numpy as np

from mrtabench.allocators import get_allocator
from mrtabench.allocators.base import make_view


def view(robot_id, cell, targets, peers=None, n_robots=2, quarantined=(), grid=19, start=None):
    """A :class:`RobotView` with ``targets`` active and all but ``quarantined`` valid."""
    targets = tuple(sorted(targets))
    quarantined = tuple(sorted(quarantined))
    return make_view(robot_id=robot_id, n_robots=n_robots, grid_size=grid, time_s=0.0, cell=cell,
                     heading=1, start_cell=start or cell, active_targets=targets, quarantined=quarantined,
                     valid_targets=tuple(c for c in targets if c not in quarantined),
                     peer_positions=dict(peers or {}))


def make(name, robot_id, n_robots=2, objective="minmax", **params):
    """A set-up allocator of the registered class ``name``."""
    allocator = get_allocator(name)(**params)
    allocator.setup(robot_id, n_robots, objective, np.random.default_rng(robot_id))
    return allocator


def deliver(message, allocators, views, skip):
    """Deliver one publication to every robot except ``skip``, filtering as the shell does.

    Returns the ids whose goal was invalidated.
    """
    lost = []
    for rid, allocator in enumerate(allocators):
        if rid == skip:
            continue
        if message.cell is not None and message.cell not in views[rid].active_targets and not message.is_release:
            continue
        if allocator.receive(message, views[rid]):
            lost.append(rid)
    return lost


def exchange(allocators, views, max_rounds=60):
    """Plan every robot, then pass flushed messages around until the team is quiet.

    Robots that lose their goal, or have none, plan again each round (the shell's
    re-plan and idle wakes). Raises AssertionError if the exchange does not settle.
    Returns ``(goals, rounds, publications)``.
    """
    goals = {rid: a.plan(views[rid]) for rid, a in enumerate(allocators)}
    publications = 0
    for rounds in range(max_rounds):
        outgoing = [(rid, m) for rid, a in enumerate(allocators) for m in a.flush(views[rid])]
        if not outgoing:
            return goals, rounds, publications
        publications += len(outgoing)
        replan = set()
        for sender, message in outgoing:
            replan.update(deliver(message, allocators, views, sender))
        replan.update(rid for rid, goal in goals.items() if goal is None)
        for rid in sorted(replan):
            goals[rid] = allocators[rid].plan(views[rid])
    raise AssertionError(f"exchange did not settle within {max_rounds} rounds")
