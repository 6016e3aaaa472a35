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

from ..geometry import Cell
from . import register
from .base import EPS, REWARD, Allocator, AllocatorMessage, RobotView
from .cbaa import outbids
from .routes import NO_WINNER, ClaimTable, first_broken, insertion_cost, validate_depth

#: Decision-table actions (Johnson et al. 2010, Table 1).
UPDATE, LEAVE, RESET, REFRESH = "update", "leave", "reset", "refresh"


@dataclass(frozen=True, slots=True)
class AcbbaRecord(AllocatorMessage):
    """One table entry ``(x, y, winner, bid, timestamp)``.

    Own-bundle entries also carry their ``order`` in the sender's bundle and the full
    ``bundle``, so receivers can drop the sender's claims that are no longer in it.
    A record with no winner is a release (delivered even for an inactive cell).
    """

    winner: int = NO_WINNER
    bid: float = 0.0
    timestamp: int = 0
    order: int = -1
    bundle: tuple[Cell, ...] | None = None

    @property
    def is_release(self) -> bool:
        return self.winner < 0


def decide(me: int, sender: int, received_winner: int, received_bid: float, received_stamp: int,
           local_winner: int, local_bid: float, local_stamp: int) -> tuple[str, bool]:
    """The ACBBA receiver decision for one cell: ``(action, rebroadcast)``.

    Rows follow Johnson et al. (2010, Table 1), keyed by who the sender ``k`` thinks
    wins (``k`` itself, ``me``, a third party ``m``, nobody) and who this robot thinks
    wins (``me``, ``k``, the same ``m``, another robot ``n``, nobody). Bids compare with
    the deterministic rule of SPEC 5 (higher bid, or equal within eps and lower id);
    timestamps compare as Lamport counters. Actions: ``update`` (copy the received
    entry), ``leave``, ``reset`` (unowned, fresh timestamp) and ``refresh`` (keep my
    claim, fresh timestamp), each with or without rebroadcasting the local entry.
    """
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
        return (UPDATE, True) if newer else (LEAVE, False)  # local m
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
class ACBBA(Allocator):
    """Asynchronous bundle auction with timestamped delta deconfliction and suffix release."""

    name = "acbba"
    objective_specific = False
    default_params = {"shared": {"depth": 2}}

    def __init__(self, **params):
        super().__init__(**params)
        self.depth = validate_depth(self.params, self.name)

    def setup(self, robot_id, n_robots, objective, rng):
        super().setup(robot_id, n_robots, objective, rng)
        self.table = ClaimTable()
        self.path: list[Cell] = []
        self.clock = 0
        self.outbox: dict[Cell, None] = {}
        self.removed: set[Cell] = set()

    # -- table helpers --------------------------------------------------------------------
    def _tick(self) -> int:
        self.clock += 1
        return self.clock

    def _claim(self, cell: Cell, bid: float) -> None:
        self.table.set(cell, self.robot_id, bid, self._tick())
        self.outbox[cell] = None

    def _release(self, cell: Cell) -> None:
        if self.table.winner(cell) == self.robot_id:
            self.table.set(cell, NO_WINNER, 0.0, self._tick())
            self.outbox[cell] = None

    def release_suffix(self, index: int) -> list[Cell]:
        """Release ``path[index:]`` (completed cells are dropped silently); return it."""
        suffix = self.path[index:]
        for cell in suffix:
            self._release(cell)
        del self.path[index:]
        return suffix

    def _held(self, cell: Cell) -> bool:
        return self.table.winner(cell) == self.robot_id

    # -- protocol ---------------------------------------------------------------------------
    def plan(self, view: RobotView) -> Cell | None:
        valid = set(view.valid_targets)
        me = self.robot_id
        self.release_suffix(first_broken(self.path, lambda c: c in valid and self.table.winner(c) == me))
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
                bid = REWARD - max(0, increase)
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
        cell = message.cell
        if cell in self.removed or message.sender == self.robot_id:
            return False
        if message.timestamp > self.clock:
            self.clock = message.timestamp
        table, me = self.table, self.robot_id
        if message.bundle is not None:
            table.drop_stale(message.sender, message.bundle)
        local = table.get(cell)
        action, rebroadcast = decide(me, message.sender, message.winner, message.bid, message.timestamp,
                                     local.winner, local.bid, local.stamp)
        if action == UPDATE:
            table.set(cell, message.winner, message.bid, message.timestamp)
        elif action == RESET:
            table.set(cell, NO_WINNER, 0.0, self._tick())
        elif action == REFRESH:
            table.set(cell, me, local.bid, self._tick())
        if rebroadcast:
            self.outbox[cell] = None
        had_path = bool(self.path)
        self.release_suffix(first_broken(self.path, self._held))
        return had_path and not self.path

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
            else:
                out.append(AcbbaRecord(me, cell, entry.winner, entry.bid, entry.stamp))
        self.outbox.clear()
        return out

    def on_target_removed(self, cell, by_self, view):
        self.removed.add(cell)
        self.table.pop(cell)
        self.outbox.pop(cell, None)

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

    def current_route(self):
        return tuple(self.path)
