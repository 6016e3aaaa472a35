"""The event tracer: what the simulator reports when tracing is on (docs/replay.md, "The trace").

The shell and the bus call these hooks only when a tracer was passed to
:func:`mrtabench.sim.engine.run_trial` (``tracer=None`` costs one ``is not None``
test per hook site). The tracer keeps one compact row per event, a list
``[t, kind, robot, ...]`` whose fields are named in :data:`~.events.EVENT_FIELDS`; cells are
``[x, y]`` lists so a row is already JSON. It never feeds anything back into the
simulation, so a traced trial is bit-identical to an untraced one.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from .events import TRACE_FORMAT, TRACE_VERSION
from .trace import Trace



def _cell(cell) -> list[int] | None:
    return None if cell is None else [int(cell[0]), int(cell[1])]


def _jsonable(value: Any) -> Any:
    """A JSON-ready copy of one message field (cells and sequences become lists)."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value) if math.isfinite(value) else None
    if hasattr(value, "tolist"):  # NumPy scalar or array
        return _jsonable(value.tolist())
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (tuple, list, frozenset, set)):
        items = sorted(value) if isinstance(value, (set, frozenset)) else value
        return [_jsonable(v) for v in items]
    if dataclasses.is_dataclass(value):
        return {f.name: _jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return repr(value)


def encode_payload(category: str, message: Any) -> Any:
    """Compact payload of a publication: ``[x, y]`` (state), ``[loc, intent]`` or a dict.

    Allocator messages keep every protocol field plus ``type`` and ``release`` so a
    researcher can read the claims and releases that explain a duplicate visit.
    """
    if category == "state":
        return _cell(message.loc)
    if category == "intent":
        return [_cell(message.loc), _cell(message.intent)]
    payload = {"type": type(message).__name__, "release": bool(getattr(message, "is_release", False))}
    if dataclasses.is_dataclass(message):
        for f in dataclasses.fields(message):
            payload[f.name] = _jsonable(getattr(message, f.name))
    else:
        payload["cell"] = _cell(getattr(message, "cell", None))
    return payload


class Tracer:
    """Collects one trial's events in memory (pass it to ``run_trial(spec, tracer)``).

    Attributes:
        header: scenario facts from :meth:`start` (grid, starts, headings, targets) and,
            after :meth:`finish`, the end time and the trial record.
        events: rows ``[t, kind, robot, ...]`` in the order the simulator produced them
            (non-decreasing ``t``).
    """

    def __init__(self):
        self.header: dict[str, Any] = {"format": TRACE_FORMAT, "version": TRACE_VERSION}
        self.events: list[list] = []
        self._pub_ids: dict[int, list] = {}  # id(message) -> [message, [pub_id, copies left], ...]
        self._next_pub = 0

    # -- hooks called by the shell ------------------------------------------------------
    def start(self, grid_size: int, starts, headings, targets, blocked=(), world_name=None) -> None:
        """Header of the trial; ``blocked`` are the map's obstacle cells (none: the empty grid)."""
        self.header.update(grid_size=int(grid_size), n_robots=len(starts),
                           starts=[_cell(c) for c in starts], headings=[int(h) for h in headings],
                           targets=[_cell(c) for c in targets])
        if blocked:
            self.header.update(blocked=[_cell(c) for c in sorted(blocked)], map=str(world_name))

    def pose(self, t: float, robot: int, cell, heading: int) -> None:
        self.events.append([t, "pose", robot, cell[0], cell[1], int(heading)])

    def moved(self, t: float, robot: int, cell, heading: int, first_completion: bool, is_target: bool) -> None:
        self.events.append([t, "move", robot, cell[0], cell[1], int(heading),
                            int(bool(first_completion)), int(bool(is_target))])

    def allocator_call(self, t: float, robot: int, goal, elapsed_s: float, route) -> None:
        self.events.append([t, "call", robot, _cell(goal), [_cell(c) for c in route or ()], float(elapsed_s)])

    def path_planned(self, t: float, robot: int, goal, path) -> None:
        self.events.append([t, "path", robot, _cell(goal), [_cell(c) for c in path or ()]])

    def goal_cleared(self, t: float, robot: int) -> None:
        self.events.append([t, "clear", robot])

    def delivered(self, t: float, receiver: int, category: str, message: Any) -> None:
        self.events.append([t, "recv", receiver, self._claim_pub_id(message), category])

    def collision(self, t: float, robot: int, cell) -> None:
        self.events.append([t, "coll", robot, cell[0], cell[1]])

    def quarantine(self, t: float, robot: int, cell, until_s: float) -> None:
        self.events.append([t, "quar", robot, cell[0], cell[1], float(until_s)])

    def stall_recovery(self, t: float, robot: int) -> None:
        self.events.append([t, "stall", robot])

    def released(self, t: float, target: int, cell) -> None:
        """A target became a task (dynamic scenarios); ``robot`` is -1 (the world)."""
        self.events.append([t, "release", -1, int(target), cell[0], cell[1]])

    def target_learned(self, t: float, robot: int, cell) -> None:
        self.events.append([t, "learn", robot, cell[0], cell[1]])

    def team(self, speeds, robot_tags, release_s, target_tags) -> None:
        """Speed and capability of each robot, release time and tag of each target."""
        self.header.update(speeds=[float(v) for v in speeds], robot_tags=[sorted(t) for t in robot_tags],
                           release_s=[float(t) for t in release_s], target_tags=list(target_tags))

    # -- hook called by the bus (its ``observer``) ----------------------------------------
    def published(self, t: float, sender: int, category: str, message: Any,
                  delivered_to: list[int], dropped_to: list[int]) -> None:
        pub_id = self._next_pub
        self._next_pub += 1
        if delivered_to:
            entry = self._pub_ids.setdefault(id(message), [message])
            entry.append([pub_id, len(delivered_to)])
        self.events.append([t, "pub", sender, pub_id, category, encode_payload(category, message),
                            list(delivered_to), list(dropped_to)])

    def finish(self, t: float, record: dict) -> None:
        self.header.update(end_s=float(t), record={k: _jsonable(v) for k, v in record.items()})

    # -- helpers ----------------------------------------------------------------------------
    def _claim_pub_id(self, message: Any) -> int:
        """The publication a delivered copy belongs to (``-1`` if unknown).

        The entry holds a reference to the message so its ``id`` cannot be reused while
        copies are in flight; the same object published twice is matched first in, first out.
        """
        entry = self._pub_ids.get(id(message))
        if entry is None or len(entry) < 2:
            return -1
        slot = entry[1]
        slot[1] -= 1
        if slot[1] == 0:
            del entry[1]
            if len(entry) == 1:
                del self._pub_ids[id(message)]
        return slot[0]

    def to_trace(self):
        """The collected trial as a :class:`~mrtabench.replay.trace.Trace`."""
        return Trace(dict(self.header), self.events)
