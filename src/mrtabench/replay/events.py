"""The trace's vocabulary: event kinds and their fields, and the stored format's name and version.

Shared by the writer (:mod:`.tracer`) and the reader (:mod:`.trace`), which therefore
depend on this module and not on each other's internals.
"""

from __future__ import annotations

#: Field names of each event kind, in row order (``t`` is simulated time in seconds).
EVENT_FIELDS: dict[str, tuple[str, ...]] = {
    # a quarter turn took effect (heading 0..3 = N, E, S, W)
    "pose": ("t", "kind", "robot", "x", "y", "heading"),
    # a grid transition took effect; first completion / any target cell (a duplicate
    # visit is ``is_target and not first_completion``)
    "move": ("t", "kind", "robot", "x", "y", "heading", "first_completion", "is_target"),
    # an allocator call: returned goal (or null), its current route, wall time (0 untimed)
    "call": ("t", "kind", "robot", "goal", "route", "elapsed_s"),
    # the shell's A* path towards the goal at a planning event ([] = path failure)
    "path": ("t", "kind", "robot", "goal", "path"),
    # the shell cleared the robot's goal (completion, invalidation, quarantine, repair)
    "clear": ("t", "kind", "robot"),
    # one sender publication and its directed copies (``robot`` is the sender)
    "pub": ("t", "kind", "robot", "pub_id", "category", "payload", "delivered_to", "dropped_to"),
    # a directed copy arrived at ``robot`` (before the shell's stale-payload filter)
    "recv": ("t", "kind", "robot", "pub_id", "category"),
    # a collision-prevention event on the candidate cell
    "coll": ("t", "kind", "robot", "x", "y"),
    # a goal quarantined until ``until_s``
    "quar": ("t", "kind", "robot", "x", "y", "until_s"),
    # the shell's stall recovery reset the allocator
    "stall": ("t", "kind", "robot"),
    # a target became a task (dynamic scenarios; ``robot`` is -1, the world)
    "release": ("t", "kind", "robot", "target", "x", "y"),
    # a robot learned of a released target (its allocator's on_target_added call)
    "learn": ("t", "kind", "robot", "x", "y"),
}

TRACE_FORMAT = "mrtabench-trace"
TRACE_VERSION = 1
