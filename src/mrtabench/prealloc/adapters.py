"""Thin per-method adapters of the pre-allocation protocol (SPEC 8).

An adapter runs a method's *normal* allocation logic in rounds; it does not
re-implement it. The native adapter serves ACBBA, PI, HIPC and DMCHBA: a round's
update is one planning event (``plan``), the outbound messages are the method's own
(``flush``), and delivered messages go to ``receive``. DGA's adapter replaces the
asynchronous prefix deltas by versioned complete-plan frames (see :mod:`.frames`).
"""

from __future__ import annotations

from typing import Sequence

from ..allocators.base import Allocator, AllocatorMessage, RobotView


class NativeAdapter:
    """Rounds through the allocator's own plan/flush/receive."""

    def __init__(self, allocator: Allocator, robot_id: int, n_robots: int):
        self.allocator = allocator
        self.robot_id = robot_id
        self.n_robots = n_robots

    def update(self, view: RobotView) -> None:
        self.allocator.plan(view)

    def outgoing(self, view: RobotView) -> Sequence[AllocatorMessage]:
        return list(self.allocator.flush(view))

    def incoming(self, message, view: RobotView) -> None:
        self.allocator.receive(message, view)

    def route(self) -> tuple:
        return tuple(self.allocator.current_route())


ADAPTERS: dict[str, type] = {}


def adapter_for(name: str) -> type:
    """The adapter class for allocator ``name`` (native unless a method registers one)."""
    return ADAPTERS.get(name, NativeAdapter)
