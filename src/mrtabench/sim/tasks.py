"""Task releases and the operator's announcements (docs/dynamic_hetero.md).

A :class:`TaskSchedule` is the ground truth of when each target becomes a task and
which robots may serve it; it is built once per trial from the scenario. In the
``instant`` announcement mode every robot that may serve a target learns of it at its
release. In the ``bus`` mode an :class:`Announcer` (the operator node, id ``N``)
publishes each release through its own copy of the trial's loss model, so each robot
may miss it; the operator repeats the announcement of every released, not yet visited
target every ``repeat_s`` seconds (it watches the field, so it stops once the target
was visited), and a robot also learns of a target from any allocator message about it.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from ..geometry import Cell

ANNOUNCE_MODES = ("instant", "bus")


@dataclass(frozen=True, slots=True)
class Announcement:
    """The operator's message: target ``cell`` was released at ``release_s``."""

    sender: int
    cell: Cell
    release_s: float


class TaskSchedule:
    """Release times and service rights of one trial's targets.

    Args:
        targets: target cells in scenario order.
        release_s: per-target release times (``()``: all 0).
        serves: per robot, the target indices it may serve (``None``: every robot all).
    """

    def __init__(self, targets: tuple[Cell, ...], n_robots: int, release_s=(), serves=None):
        self.targets = targets
        self.release_s = tuple(float(t) for t in release_s) if release_s else (0.0,) * len(targets)
        self.serves = None if serves is None else [frozenset(s) for s in serves]
        order = sorted((t, k) for k, t in enumerate(self.release_s) if t > 0.0)
        self.pending: list[tuple[float, int]] = order[::-1]  # popped from the end
        self.released = [t <= 0.0 for t in self.release_s]
        self.n_robots = n_robots

    @property
    def dynamic(self) -> bool:
        return bool(self.pending) or not all(self.released)

    @property
    def next_release_s(self) -> float:
        return self.pending[-1][0] if self.pending else float("inf")

    def pop_due(self, now_s: float) -> list[int]:
        """Mark every target released by ``now_s`` and return their indices (release order)."""
        out = []
        while self.pending and self.pending[-1][0] <= now_s:
            k = self.pending.pop()[1]
            self.released[k] = True
            out.append(k)
        return out

    def can_serve(self, robot: int, k: int) -> bool:
        return self.serves is None or k in self.serves[robot]

    def initial(self, robot: int) -> list[Cell]:
        """The targets a robot knows at time 0: released at 0 and serviceable."""
        return [c for k, c in enumerate(self.targets) if self.released[k] and self.can_serve(robot, k)]


class Announcer:
    """The operator node: publishes releases through a lossy channel and repeats them.

    Args:
        n_robots: team size (the operator is node ``n_robots`` of its loss model).
        loss_model: a fresh loss model of the trial's channel, bound to ``n_robots + 1`` nodes.
        rng: the operator's own stream (delay jitter).
        cell: the operator's position (for distance-based models): the grid centre.
        repeat_s: repeat period of every released, unvisited target.
    """

    def __init__(self, n_robots: int, loss_model, rng: np.random.Generator, cell: Cell,
                 delay_s: float, jitter_s: float, repeat_s: float):
        self.n = n_robots
        self.loss = loss_model
        self.rng = rng
        self.cell = cell
        self.delay_s, self.jitter_s, self.repeat_s = delay_s, jitter_s, repeat_s
        self.queue: list[tuple[float, int, int, int]] = []  # (arrival, seq, receiver, target)
        self.repeats: list[tuple[float, int]] = []  # (next announcement, target)
        self.seq = 0
        self.published = 0
        self.delivered = 0
        self.dropped = 0

    def publish(self, now_s: float, k: int, positions) -> None:
        self.published += 1
        for receiver in range(self.n):
            if not self.loss.deliver(self.n, receiver, self.cell, positions[receiver]):
                self.dropped += 1
                continue
            self.seq += 1
            delay = self.delay_s + self.jitter_s * (2.0 * float(self.rng.random()) - 1.0)
            heapq.heappush(self.queue, (now_s + delay, self.seq, receiver, k))
        heapq.heappush(self.repeats, (now_s + self.repeat_s, k))

    def step(self, now_s: float, visited, positions) -> list[tuple[int, int]]:
        """Repeat due announcements of unvisited targets; return ``(receiver, target)`` arrivals due."""
        while self.repeats and self.repeats[0][0] <= now_s:
            when, k = heapq.heappop(self.repeats)
            if not visited(k):
                self.publish(when, k, positions)
        out = []
        while self.queue and self.queue[0][0] <= now_s:
            _, _, receiver, k = heapq.heappop(self.queue)
            self.delivered += 1
            out.append((receiver, k))
        return out
