"""ACBBA: the Asynchronous Consensus-Based Bundle Algorithm (Johnson et al. 2010), SPEC 5.2.

Each robot builds an ordered bundle (its path, at most ``depth`` = B tasks) by greedy
marginal insertion: for every claimable valid cell the cheapest insertion position is
found and the bid is ``5 - max(0, route increase)``; the best bid is inserted (ties:
smaller cell, earlier index) with a fresh timestamp, and bids stay fixed afterwards.
Conflicts are resolved per cell by the asynchronous decision table of Johnson et al.
(2010, Table 1): see :func:`decide`. When a held task is lost, the task and its
dependent suffix are released, because the later bids were computed on top of it.

Timestamps are per-robot integer counters kept as Lamport clocks: a robot advances its
counter past every timestamp it receives, so "newer" keeps the causal meaning that the
original wall-clock timestamps had (docs/allocators_consensus.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..geometry import Cell
from .spec import register
from .base import EPS, REWARD, AllocatorMessage, RobotView
from .bidding import BundleAllocator, outbids
from .routes import NO_WINNER, insertion_cost

#: Decision-table actions (Johnson et al. 2010, Table 1).
UPDATE, LEAVE, RESET, REFRESH = "update", "leave", "reset", "refresh"


@dataclass(frozen=True, slots=True)
class AcbbaRecord(AllocatorMessage):
    """One table entry ``(x, y, winner, bid, timestamp)``.

    Own-bundle entries also carry their ``order`` in the sender's bundle and the full
    ``bundle``, so receivers can drop the sender's claims that are no longer in it.
    A record with no winner is a release (delivered even for an inactive cell); like a
    CBAA release it names the ``released`` winner, and its ``timestamp`` is on that
    winner's counter: every claim of ``released`` with a timestamp up to it is over.
    """

    wire_tag: ClassVar[int] = 4
    wire_robot_fields: ClassVar[tuple[str, ...]] = ("winner", "released")

    winner: int = NO_WINNER
    bid: float = 0.0
    timestamp: int = 0
    order: int = -1
    bundle: tuple[Cell, ...] | None = None
    released: int = NO_WINNER

    @property
    def is_release(self) -> bool:
        return self.winner < 0


def decide(me: int, sender: int, received_winner: int, received_bid: float, received_stamp: int,
           local_winner: int, local_bid: float, local_stamp: int,
           received_released: int = NO_WINNER, local_released: int = NO_WINNER) -> tuple[str, bool]:
    """The ACBBA receiver decision for one cell: ``(action, rebroadcast)``.

    Rows follow Johnson et al. (2010, Table 1), keyed by who the sender ``k`` thinks
    wins (``k`` itself, ``me``, a third party ``m``, nobody) and who this robot thinks
    wins (``me``, ``k``, the same ``m``, another robot ``n``, nobody). Bids compare with
    the deterministic rule of SPEC 5 (higher bid, or equal within eps and lower id);
    timestamps compare as Lamport counters. Actions: ``update`` (copy the received
    entry), ``leave``, ``reset`` (unowned, fresh timestamp) and ``refresh`` (keep my
    claim, fresh timestamp), each with or without rebroadcasting the local entry.

    An unowned entry remembers whose claim it ended (``*_released``) and the stamp of
    that claim's end. This makes the table's "is the release newer than the claim"
    test exact on the owner's own counter: a relayed claim that the local entry
    already knows to be over is left (and the release rebroadcast), and a release
    overrides a third party's claim only when it ends that very claim.
    """
    if (received_winner >= 0 and received_winner != me and local_winner == NO_WINNER
            and local_released == received_winner and received_stamp <= local_stamp):
        return LEAVE, True                                 # a claim known to be over
    newer = received_stamp > local_stamp
    if received_winner == sender:                          # k thinks k
        if local_winner == me:
            if outbids(received_bid, sender, local_bid, me):
                return UPDATE, True
            return REFRESH, True
        if local_winner == sender:
            return (UPDATE, True) if newer else (LEAVE, False)
        if local_winner == NO_WINNER:
            return UPDATE, True
        if outbids(received_bid, sender, local_bid, local_winner) or newer:   # local m
            return UPDATE, True
        return LEAVE, True
    if received_winner == me:                              # k thinks i
        if local_winner == me:
            return LEAVE, False
        if local_winner == sender:
            return RESET, True
        return LEAVE, True                                 # local m or none
    if received_winner == NO_WINNER:                       # k thinks nobody
        if local_winner == me:
            return LEAVE, True
        if local_winner == sender:
            return UPDATE, True
        if local_winner == NO_WINNER:
            return LEAVE, False
        if received_released == local_winner and received_stamp >= local_stamp:   # ends m's claim
            return UPDATE, True
        return LEAVE, False
    # k thinks a third party m
    if local_winner == me:
        if outbids(received_bid, received_winner, local_bid, me):
            return UPDATE, True
        return REFRESH, True
    if local_winner == sender:
        return UPDATE, True
    if local_winner == received_winner:
        return (UPDATE, True) if newer else (LEAVE, False)
    if local_winner == NO_WINNER:
        return UPDATE, True
    if outbids(received_bid, received_winner, local_bid, local_winner) or newer:  # local n
        return UPDATE, True
    return LEAVE, True


@register
class ACBBA(BundleAllocator):
    """Asynchronous bundle auction with timestamped delta deconfliction and suffix release."""

    name = "acbba"
    objective_specific = False
    default_params = {"shared": {"depth": 2}}

    def setup(self, robot_id, n_robots, objective, rng):
        super().setup(robot_id, n_robots, objective, rng)
        #: For unowned entries: whose claim the entry ended (its stamp is on that robot's counter).
        self.released: dict[Cell, int] = {}
        self.outbox: dict[Cell, None] = {}
        #: Cells a peer credited to this robot while it believes a third robot holds them:
        #: the rebroadcast is a release of this robot's own claims (up to the stamp).
        self.disowned: dict[Cell, int] = {}
        self.removed: set[Cell] = set()

    # -- table helpers --------------------------------------------------------------------
    def _tick(self) -> int:
        self.clock += 1
        return self.clock

    def _claim(self, cell: Cell, bid: float) -> None:
        self.table.set(cell, self.robot_id, bid, self._tick())
        self.released.pop(cell, None)
        self.disowned.pop(cell, None)
        self.outbox[cell] = None

    def _unown(self, cell: Cell, released_by: int, stamp: int) -> None:
        self.table.set(cell, NO_WINNER, 0.0, stamp)
        self.released[cell] = released_by

    def _release(self, cell: Cell) -> None:
        if self.table.winner(cell) == self.robot_id:
            self._unown(cell, self.robot_id, self._tick())
            self.outbox[cell] = None

    # -- protocol ---------------------------------------------------------------------------
    def plan(self, view: RobotView) -> Cell | None:
        self.release_broken(set(view.valid_targets))
        self.build(view)
        return self.path[0] if self.path else None

    def build(self, view: RobotView) -> None:
        """Greedy marginal insertion up to ``depth`` tasks (bids fixed at insertion)."""
        me, path, entries = self.robot_id, self.path, self.table.entries
        start = view.cell
        in_path = set(path)
        candidates = [c for c in view.valid_targets if c not in in_path]
        while len(path) < self.depth and candidates:
            best = None
            best_bid = best_index = 0
            for cell in candidates:  # sorted by (x, y): ties go to the smaller cell
                increase, index = insertion_cost(start, path, cell)
                bid = REWARD - max(0, increase) / view.speed
                entry = entries.get(cell)
                if (entry is not None and entry.winner >= 0 and entry.winner != me
                        and not outbids(bid, me, entry.bid, entry.winner)):
                    continue
                if best is None or bid > best_bid + EPS:
                    best, best_bid, best_index = cell, bid, index
            if best is None:
                break
            path.insert(best_index, best)
            candidates.remove(best)
            self._claim(best, best_bid)

    def receive(self, message: AllocatorMessage, view: RobotView) -> bool:
        if not isinstance(message, AcbbaRecord) or message.cell is None:
            return False
        cell, sender = message.cell, message.sender
        if cell in self.removed or sender == self.robot_id:
            return False
        if message.timestamp > self.clock:
            self.clock = message.timestamp
        table, me = self.table, self.robot_id
        if message.bundle is not None:
            for stale in table.drop_stale(sender, message.bundle):
                self.released[stale] = sender
        local = table.get(cell)
        local_released = self.released.get(cell, NO_WINNER) if local.winner == NO_WINNER else NO_WINNER
        rw = message.winner
        action, rebroadcast = decide(me, sender, rw, message.bid, message.timestamp,
                                     local.winner, local.bid, local.stamp, message.released, local_released)
        if action == UPDATE:
            if rw >= 0:
                table.set(cell, rw, message.bid, message.timestamp)
                self.released.pop(cell, None)
            elif local.winner >= 0:   # the release ends the local claim
                stamp = message.timestamp if message.released == local.winner else local.stamp
                self._unown(cell, local.winner, max(stamp, local.stamp))
        elif action == RESET:   # k credits me with a cell I believed k held: I hold nothing
            self._unown(cell, me, self.clock)
        elif action == REFRESH:
            table.set(cell, me, local.bid, self._tick())
        elif rw == me and local.winner != me:
            # A stale claim of mine is circulating. This robot is the authority on its own
            # claims: its rebroadcast ends every claim of its own up to its current counter.
            if local.winner == NO_WINNER:
                self._unown(cell, me, self.clock)
            else:
                self.disowned[cell] = self.clock
        elif (rw == NO_WINNER and local.winner == NO_WINNER and message.released == local_released
                and message.timestamp > local.stamp):
            self._unown(cell, local_released, message.timestamp)   # keep the latest end
        if rebroadcast:
            self.outbox[cell] = None
        if local.winner != me or action != UPDATE:
            return False   # none of this robot's claims changed: no suffix repair needed
        self.release_suffix(self.path.index(cell) if cell in self.path else len(self.path))
        return not self.path

    def flush(self, view: RobotView):
        if not self.outbox:
            return ()
        me, entries = self.robot_id, self.table.entries
        bundle = tuple(self.path)
        out = []
        for cell in self.outbox:
            entry = entries.get(cell)
            if entry is None:
                continue
            if entry.winner == me and cell in bundle:
                out.append(AcbbaRecord(me, cell, me, entry.bid, entry.stamp, bundle.index(cell), bundle))
            elif cell in self.disowned:
                out.append(AcbbaRecord(me, cell, NO_WINNER, 0.0, self.disowned.pop(cell), released=me))
            elif entry.winner == NO_WINNER:
                out.append(AcbbaRecord(me, cell, NO_WINNER, 0.0, entry.stamp,
                                       released=self.released.get(cell, NO_WINNER)))
            else:
                out.append(AcbbaRecord(me, cell, entry.winner, entry.bid, entry.stamp))
        self.outbox.clear()
        return out

    def on_target_removed(self, cell, by_self, view):
        self.removed.add(cell)
        self.table.pop(cell)
        self.released.pop(cell, None)
        self.disowned.pop(cell, None)
        self.outbox.pop(cell, None)

    def on_target_added(self, cell, view):
        """The table gains the released task (unowned); the bundle grows by the same greedy
        marginal insertion while it holds fewer than ``depth`` tasks. True when the new task
        went in front of the current goal."""
        first = self.path[0] if self.path else None
        self.build(view)
        return bool(self.path) and self.path[0] != first

    def on_collision_event(self, view):
        """Release the whole bundle on a collision-avoidance event (SPEC 5.2)."""
        self.release_suffix(0)
        return True

    def recover(self, view):
        """Stall recovery: release the bundle and forget every other robot's claim."""
        released = set(self.release_suffix(0))
        for cell in list(self.table.entries):
            if cell not in released:
                self.table.pop(cell)
                self.released.pop(cell, None)

