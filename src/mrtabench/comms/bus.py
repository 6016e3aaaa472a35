"""The communication bus (docs/benchmark.md, "Communication").

Each publication is evaluated independently for every directed receiver ``j != i``;
delivered copies arrive after ``0.04 + U(-0.01, 0.01)`` s. Collision intents keep the
delay but bypass loss (and do not clock a Gilbert-Elliott link). One publication
counts once whatever the number of receivers; directed copies of droppable categories
are counted as dropped at publication and as delivered when they arrive, so
``delivered + dropped + in flight = droppable publications x (N - 1)``. The wire size
of each publication (:mod:`.encoding`) is counted once too, in ``bytes_published``.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, NamedTuple

import numpy as np

from ..geometry import Cell
from .encoding import encoded_size
from .models import LossModel
from .randbuf import UniformBuffer

STATE, INTENT, ALLOC = "state", "intent", "alloc"
CATEGORIES = (STATE, INTENT, ALLOC)


@dataclass(frozen=True, slots=True)
class StateMessage:
    """Shared-core peer state report ``{loc}``.

    ``seq`` is the sender's publication counter for this category: delivery delays
    jitter, so a receiver keeps the position of the newest report, not the last to arrive.
    """

    wire_tag: ClassVar[int] = 1
    wire_robot_fields: ClassVar[tuple[str, ...]] = ("sender",)

    sender: int
    loc: Cell
    seq: int = 0


@dataclass(frozen=True, slots=True)
class IntentMessage:
    """Collision intent ``{loc, next cell}``; ``intent is None`` when going idle.

    ``seq`` orders a sender's intents: receivers keep the latest *published* intent.
    """

    wire_tag: ClassVar[int] = 2
    wire_robot_fields: ClassVar[tuple[str, ...]] = ("sender",)

    sender: int
    loc: Cell
    intent: Cell | None
    seq: int = 0


class Delivery(NamedTuple):
    arrival_s: float
    seq: int
    receiver: int
    category: str
    message: Any


class Bus:
    """Directed-copy channel shared by one trial's robots.

    Args:
        n_robots: team size.
        loss_model: a bound :class:`LossModel`.
        rng: the bus's own stream (delays).
        delay_s, jitter_s: ``tau = delay_s + U(-jitter_s, jitter_s)``.
        observer: optional ``f(time, sender, category, message, receivers_delivered,
            receivers_dropped)`` called at each publication (tracing).
    """

    def __init__(self, n_robots: int, loss_model: LossModel, rng: np.random.Generator,
                 delay_s: float = 0.04, jitter_s: float = 0.01,
                 observer: Callable | None = None):
        self.n_robots = n_robots
        self.loss_model = loss_model
        self.rng = rng
        self.uniform = UniformBuffer(rng)
        self.delay_s = delay_s
        self.jitter_s = jitter_s
        self.observer = observer
        self._queue: list[tuple] = []  # (arrival_s, seq, receiver, category, message)
        self._lossless = getattr(loss_model, "lossless", False)
        self._others = tuple(tuple(r for r in range(n_robots) if r != i) for i in range(n_robots))
        self._seq = 0
        self.published = {c: 0 for c in CATEGORIES}
        self.bytes_published = {c: 0 for c in CATEGORIES}  # wire bytes, once per publication
        self.delivered = 0
        self.dropped = 0

    def publish(self, time_s: float, sender: int, category: str, message: Any,
                positions: list[Cell]) -> None:
        """Publish one message; ``positions`` are the true cells at publish time.

        The loss model is asked for every receiver in id order
        (:meth:`~.models.LossModel.deliver_many`), then the delays of the delivered copies
        are drawn in the same order. The two use separate streams (the channel's and the
        bus's), so this is the draw sequence of asking and drawing receiver by receiver
        (:meth:`publish_reference`, tested equal).
        """
        self.published[category] += 1
        self.bytes_published[category] += encoded_size(message)
        receivers = self._others[sender]
        if category != INTENT and not self._lossless:
            kept = self.loss_model.deliver_many(sender, receivers, positions)
            self.dropped += len(receivers) - len(kept)
        else:
            kept = receivers
        base, jitter, queue, push = time_s + self.delay_s, self.jitter_s, self._queue, heapq.heappush
        seq = self._seq
        for receiver, u in zip(kept, self.uniform.take(len(kept))):
            seq += 1
            push(queue, (base + jitter * (2.0 * u - 1.0), seq, receiver, category, message))
        self._seq = seq
        if self.observer is not None:
            self.observer(time_s, sender, category, message, list(kept), [r for r in receivers if r not in kept])

    def publish_reference(self, time_s: float, sender: int, category: str, message: Any,
                          positions: list[Cell]) -> None:
        """:meth:`publish` receiver by receiver (loss check, then delay draw), for tests."""
        self.published[category] += 1
        self.bytes_published[category] += encoded_size(message)
        droppable = category != INTENT
        check = droppable and not self._lossless
        lost = []
        for receiver in range(self.n_robots):
            if receiver == sender:
                continue
            if check and not self.loss_model.deliver(sender, receiver, positions[sender], positions[receiver]):
                lost.append(receiver)
                continue
            self._seq += 1
            arrival_s = time_s + self.delay_s + self.jitter_s * (2.0 * self.uniform() - 1.0)
            heapq.heappush(self._queue, (arrival_s, self._seq, receiver, category, message))
        if droppable:
            self.dropped += len(lost)
        if self.observer is not None:
            got = [r for r in range(self.n_robots) if r != sender and r not in lost]
            self.observer(time_s, sender, category, message, got, lost)

    def deliver_due(self, now_s: float, handler: Callable) -> None:
        """Pop, in arrival order, every copy due by ``now_s`` into ``handler(receiver, category, message)``.

        The shell's per-event path: the same order as :meth:`due` without building a
        :class:`Delivery` per copy.
        """
        queue, pop = self._queue, heapq.heappop
        while queue and queue[0][0] <= now_s:
            _, _, receiver, category, message = pop(queue)
            if category != INTENT:
                self.delivered += 1
            handler(receiver, category, message)

    def due(self, now_s: float):
        """Pop, in arrival order, every copy due by ``now_s``."""
        queue = self._queue
        while queue and queue[0][0] <= now_s:
            delivery = Delivery(*heapq.heappop(queue))
            if delivery.category != INTENT:
                self.delivered += 1
            yield delivery

    def in_flight_droppable(self) -> int:
        return sum(1 for d in self._queue if d[3] != INTENT)

    def snapshot(self) -> tuple[list[tuple], int]:
        """The copies in flight ``(arrival_s, sequence, receiver, category, message)`` in heap
        order and the last sequence number (what the compiled loop takes over)."""
        return list(self._queue), self._seq
