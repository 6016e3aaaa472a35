"""A tiny wake-event kernel: one heap of ``(time, sequence, robot)``; ties are FIFO."""

from __future__ import annotations

import heapq


class WakeQueue:
    __slots__ = ("_heap", "_seq")

    def __init__(self):
        self._heap: list[tuple[float, int, int]] = []
        self._seq = 0

    def schedule(self, time_s: float, robot: int) -> None:
        self._seq += 1
        heapq.heappush(self._heap, (time_s, self._seq, robot))

    def pop(self) -> tuple[float, int, int]:
        return heapq.heappop(self._heap)

    def __len__(self) -> int:
        return len(self._heap)

    def snapshot(self) -> tuple[list[tuple[float, int, int]], int]:
        """The entries ``(time_s, sequence, robot)`` in heap order and the last sequence number
        (what the compiled loop takes over)."""
        return list(self._heap), self._seq
