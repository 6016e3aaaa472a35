"""Reconstruct what a trace shows at any simulated time (for the GIF and for tests).

The HTML viewer (``assets/replay.js``) does the same reconstruction in the browser;
both are checked against the trial record at the end of the timeline.

Display conventions (docs/benchmark.md, "Event loop"): a move takes effect at its wake, so
counters, target states and the robot's *logical* cell change at the move event; the drawn robot
glides from the old to the new cell over the motion interval that follows (until its
next own action), and a quarter turn rotates over its 0.30 s. The glide is cosmetic.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from ..metrics.record import gini
from .trace import Trace

#: Kinds that happen at the acting robot's own wake (used to end a glide).
_OWN_ACTIONS = frozenset({"pose", "move", "call", "path", "coll", "quar", "stall", "pub"})
_TURN_S = 0.30
_DEFAULT_MOTION_S = 1.60
_MAX_MOTION_S = 1.70
#: Counter names of :attr:`Snapshot.counters`, in the HTML side panel's order.
COUNTERS = ("s_sum", "s_max", "completions", "duplicate_visits", "m_sum", "m_state", "m_intent",
            "m_alloc", "copies_delivered", "copies_dropped", "alloc_calls",
            "collision_preventions", "quarantines", "stall_recoveries")


@dataclass(frozen=True)
class RobotSnapshot:
    x: float
    y: float
    heading: float  # quarter turns, 0 = north (+y), fractional while turning
    cell: tuple[int, int]
    trail: tuple[tuple[int, int], ...]
    goal: tuple[int, int] | None
    route: tuple[tuple[int, int], ...]
    path: tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class Snapshot:
    t: float
    robots: tuple[RobotSnapshot, ...]
    target_state: tuple[str, ...]  # "open", "done" or "dup" per target
    target_robot: tuple[int, ...]  # first-completing robot (-1 while open)
    flashes: tuple[tuple, ...]  # (age_s, sender, category, delivered_to, dropped_to)
    quarantined: tuple[tuple[int, int, int], ...]  # (robot, x, y) in force
    counters: dict
    steps: tuple[int, ...]


class Timeline:
    """Indexes a :class:`Trace` for fast :meth:`snapshot` lookups.

    Args:
        trace: the trace to show.
        flash_s: how long a publication stays drawn after it was sent.
    """

    def __init__(self, trace: Trace, flash_s: float = 0.6):
        self.trace = trace
        self.flash_s = flash_s
        header = trace.header
        self.n = n = int(header["n_robots"])
        self.targets = [tuple(c) for c in header["targets"]]
        self.end_s = float(header.get("end_s", trace.events[-1][0] if trace.events else 0.0))
        self._target_index = {c: k for k, c in enumerate(self.targets)}
        self._times = [e[0] for e in trace.events]
        self._frames = [[(0.0, tuple(header["starts"][r]), float(header["headings"][r]), 0.0)] for r in range(n)]
        self._plans = [[(0.0, None, (), ())] for _ in range(n)]
        self._build_robots()
        self._build_counters()

    # -- indexing -------------------------------------------------------------------------------
    def _build_robots(self) -> None:
        events = self.trace.events
        last_own = [-1.0] * self.n
        pending = [None] * self.n  # index into frames of a move waiting for its glide end
        for e in events:
            t, kind, r = e[0], e[1], e[2]
            if kind in _OWN_ACTIONS and t > last_own[r]:
                if pending[r] is not None:
                    t0, cell, h, _ = self._frames[r][pending[r]]
                    self._frames[r][pending[r]] = (t0, cell, h, min(t - t0, _MAX_MOTION_S))
                    pending[r] = None
                last_own[r] = t
            plans = self._plans[r]
            _, goal, route, path = plans[-1]
            if kind == "move":
                cell = (e[3], e[4])
                self._frames[r].append((t, cell, float(e[5]), _DEFAULT_MOTION_S))
                pending[r] = len(self._frames[r]) - 1
                if path and path[0] == cell:
                    plans.append((t, goal, route, path[1:]))
            elif kind == "pose":
                self._frames[r].append((t, (e[3], e[4]), float(e[5]), _TURN_S))
            elif kind == "call":
                plans.append((t, _cell(e[3]), tuple(_cell(c) for c in e[4]), ()))
            elif kind == "path":
                plans.append((t, _cell(e[3]), route, tuple(_cell(c) for c in e[4])))
            elif kind == "clear":
                plans.append((t, None, (), ()))
        self._frame_times = [[f[0] for f in frames] for frames in self._frames]
        self._plan_times = [[p[0] for p in plans] for plans in self._plans]

    def _build_counters(self) -> None:
        n, events = self.n, self.trace.events
        k_targets = len(self.targets)
        # columns: steps per robot, firsts per robot, then the scalar counters
        names = ["duplicate_visits", "m_state", "m_intent", "m_alloc", "copies_delivered",
                 "copies_dropped", "alloc_calls", "collision_preventions", "quarantines",
                 "stall_recoveries"]
        col = {name: 2 * n + i for i, name in enumerate(names)}
        deltas = np.zeros((len(events) + 1, 2 * n + len(names)), dtype=np.int64)
        target_first = [None] * k_targets
        target_dups: list[list[float]] = [[] for _ in range(k_targets)]
        self._pubs = []
        self._quarantines = []
        simple = {"call": "alloc_calls", "coll": "collision_preventions", "quar": "quarantines",
                  "stall": "stall_recoveries"}
        for i, e in enumerate(events, start=1):
            kind, r = e[1], e[2]
            row = deltas[i]
            if kind == "move":
                row[r] += 1
                k = self._target_index.get((e[3], e[4]))
                if e[6]:
                    row[n + r] += 1
                    target_first[k] = (e[0], r)
                elif e[7]:
                    row[col["duplicate_visits"]] += 1
                    target_dups[k].append(e[0])
            elif kind == "pub":
                row[col["m_" + e[4]]] += 1
                if e[4] != "intent":
                    row[col["copies_dropped"]] += len(e[7])
                self._pubs.append((e[0], r, e[4], tuple(e[6]), tuple(e[7])))
            elif kind == "recv":
                if e[4] != "intent":
                    row[col["copies_delivered"]] += 1
            elif kind in simple:
                row[col[simple[kind]]] += 1
                if kind == "quar":
                    self._quarantines.append((e[0], e[5], r, e[3], e[4]))
        self._cumulative = np.cumsum(deltas, axis=0)
        self._col = col
        self._target_first = target_first
        self._target_dups = target_dups
        self._pub_times = [p[0] for p in self._pubs]

    # -- queries ------------------------------------------------------------------------------------
    def counters_at(self, t: float) -> tuple[dict, tuple[int, ...]]:
        """Running counters (named as the record's columns) after every event at or before ``t``."""
        row = self._cumulative[bisect.bisect_right(self._times, t)]
        n = self.n
        steps = tuple(int(v) for v in row[:n])
        firsts = [int(v) for v in row[n:2 * n]]
        c = {name: int(row[i]) for name, i in self._col.items()}
        m_sum = c["m_state"] + c["m_intent"] + c["m_alloc"]
        counters = {"s_sum": sum(steps), "s_max": max(steps), "completions": sum(firsts),
                    "duplicate_visits": c["duplicate_visits"], "m_sum": m_sum,
                    **{k: c[k] for k in ("m_state", "m_intent", "m_alloc", "copies_delivered",
                                         "copies_dropped", "alloc_calls", "collision_preventions",
                                         "quarantines", "stall_recoveries")},
                    "completion_gini": gini(firsts)}
        return counters, steps

    def robot_at(self, r: int, t: float) -> RobotSnapshot:
        frames = self._frames[r]
        k = max(bisect.bisect_right(self._frame_times[r], t) - 1, 0)
        t0, cell, heading, duration = frames[k]
        prev_cell, prev_heading = (frames[k - 1][1], frames[k - 1][2]) if k else (cell, heading)
        f = 1.0 if duration <= 0 else min(max((t - t0) / duration, 0.0), 1.0)
        x = prev_cell[0] + (cell[0] - prev_cell[0]) * f
        y = prev_cell[1] + (cell[1] - prev_cell[1]) * f
        turn = (heading - prev_heading + 2.0) % 4.0 - 2.0
        trail = tuple(fr[1] for fr in frames[:k + 1])
        p = self._plans[r][bisect.bisect_right(self._plan_times[r], t) - 1]
        return RobotSnapshot(x, y, (prev_heading + turn * f) % 4.0, cell, _dedupe(trail), p[1], p[2], p[3])

    def snapshot(self, t: float) -> Snapshot:
        counters, steps = self.counters_at(t)
        states, robots = [], []
        for k in range(len(self.targets)):
            first = self._target_first[k]
            if first is None or first[0] > t:
                states.append("open")
                robots.append(-1)
            else:
                dups = bisect.bisect_right(self._target_dups[k], t)
                states.append("dup" if dups else "done")
                robots.append(first[1])
        lo = bisect.bisect_left(self._pub_times, t - self.flash_s)
        hi = bisect.bisect_right(self._pub_times, t)
        flashes = tuple((t - p[0],) + p[1:] for p in self._pubs[lo:hi])
        quarantined = tuple((r, x, y) for t0, until, r, x, y in self._quarantines if t0 <= t < until)
        return Snapshot(t, tuple(self.robot_at(r, t) for r in range(self.n)), tuple(states),
                        tuple(robots), flashes, quarantined, counters, steps)


def _cell(value) -> tuple[int, int] | None:
    return None if value is None else (int(value[0]), int(value[1]))


def _dedupe(cells) -> tuple[tuple[int, int], ...]:
    out: list[tuple[int, int]] = []
    for c in cells:
        if not out or out[-1] != c:
            out.append(c)
    return tuple(out)
