"""The recorder: the single writer of a trial's ground-truth log and counters.

The engine reports facts (cell entries, publications, allocator calls, safety events);
the recorder keeps them and nothing else reads the world's completion log during a
trial, so allocators can never see it.
"""

from __future__ import annotations

from ..geometry import Cell


class Recorder:
    """Ground truth of one trial.

    Args:
        n_robots, targets: team size and target cells.
        schedule: the trial's :class:`~mrtabench.sim.tasks.TaskSchedule` when targets are
            released during the mission or robots differ in capability; an entry on a
            target counts only once it is released and by a robot that may serve it.
            ``None`` (static, homogeneous) keeps the original fast path.
    """

    def __init__(self, n_robots: int, targets: tuple[Cell, ...], schedule=None):
        self.schedule = schedule
        self.n_robots = n_robots
        self.targets = targets
        self.target_index = {cell: k for k, cell in enumerate(targets)}
        self.first_time: list[float | None] = [None] * len(targets)
        self.first_robot: list[int | None] = [None] * len(targets)
        self.duplicates_per_target = [0] * len(targets)
        self.remaining = len(targets)
        self.steps = [0] * n_robots
        self.completions = [0] * n_robots
        self.alloc_calls = [0] * n_robots
        #: All allocator-side wall time (entry point, message handling, flush, hooks): the
        #: record's ``alloc_time_s`` (docs/benchmark.md, "Metrics and the trial record").
        self.alloc_time_s = [0.0] * n_robots
        #: The entry-point (``plan``) share of it.
        self.alloc_entry_time_s = [0.0] * n_robots
        self.collision_preventions = [0] * n_robots
        self.quarantines = [0] * n_robots
        self.stall_recoveries = [0] * n_robots
        self.path_failures = [0] * n_robots
        self.duplicate_visits = 0
        self.last_completion_s = 0.0
        self.events = 0

    def record_entry(self, robot: int, cell: Cell, time_s: float) -> bool:
        """A robot entered ``cell``; return True when it is a target's first completion."""
        self.steps[robot] += 1
        return self.record_arrival(robot, cell, time_s)

    def record_arrival(self, robot: int, cell: Cell, time_s: float) -> bool:
        """A robot is at ``cell`` as a visit (an entry, or a goal reached in place: no step)."""
        k = self.target_index.get(cell)
        if k is None:
            return False
        schedule = self.schedule
        if schedule is not None and not (schedule.released[k] and schedule.can_serve(robot, k)):
            return False
        if self.first_time[k] is None:
            self.first_time[k] = time_s
            self.first_robot[k] = robot
            self.completions[robot] += 1
            self.remaining -= 1
            self.last_completion_s = time_s
            return True
        self.duplicates_per_target[k] += 1
        self.duplicate_visits += 1
        return False

    def record_call(self, robot: int, elapsed_s: float) -> None:
        """One allocator call (the entry point): counted and timed."""
        self.alloc_calls[robot] += 1
        self.alloc_time_s[robot] += elapsed_s
        self.alloc_entry_time_s[robot] += elapsed_s

    def record_work(self, robot: int, elapsed_s: float) -> None:
        """Allocator work outside the entry point (message handling, flush, hooks)."""
        self.alloc_time_s[robot] += elapsed_s
