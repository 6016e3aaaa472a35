"""A worked example of a new allocator: greedy nearest target with claim gossip.

Each robot heads for its nearest valid target that no peer with a smaller distance has
claimed, and announces its choice in a one-field message. It is deliberately small
(docs/extending.md, "Worked example: greedy nearest target"): it shows the whole contract
(plan, flush, receive, on_target_removed, recover) and passes the same conformance checks
as the six published methods.

Register it by importing this module (``import greedy_nearest``) or, from a package,
through the entry point group ``mrtabench.allocators``.
"""

from __future__ import annotations

from dataclasses import dataclass

from mrtabench.allocators import Allocator, AllocatorMessage, register
from mrtabench.geometry import Cell


@dataclass(frozen=True, slots=True)
class Claim(AllocatorMessage):
    """``sender`` heads for ``cell`` at Manhattan ``distance`` (``cell=None``: no goal)."""

    distance: int = 0


@register
class GreedyNearest(Allocator):
    name = "greedy_nearest"
    objective_specific = False
    default_params = {"shared": {}}

    def setup(self, robot_id, n_robots, objective, rng):
        super().setup(robot_id, n_robots, objective, rng)
        self.peer_claims: dict[int, tuple[Cell, int]] = {}
        self.goal: Cell | None = None
        self.pending: Claim | None = None

    def _beaten(self, cell: Cell, distance: int) -> bool:
        return any(c == cell and (d, peer) < (distance, self.robot_id)
                   for peer, (c, d) in self.peer_claims.items())

    def plan(self, view):
        options = sorted((view.distance(view.cell, c), c) for c in view.valid_targets)
        free = [(d, c) for d, c in options if not self._beaten(c, d)]
        choice = (free or options or [(0, None)])[0]
        self.goal = choice[1]
        self.pending = Claim(self.robot_id, self.goal, choice[0])
        return self.goal

    def flush(self, view):
        out, self.pending = ([self.pending] if self.pending else []), None
        return out

    def receive(self, message, view):
        if not isinstance(message, Claim):
            return False
        if message.cell is None:
            self.peer_claims.pop(message.sender, None)
            return False
        self.peer_claims[message.sender] = (message.cell, message.distance)
        # give way when a closer peer claims my goal
        mine = view.distance(view.cell, self.goal) if self.goal is not None else None
        return message.cell == self.goal and self._beaten(self.goal, mine)

    def on_target_removed(self, cell, by_self, view):
        self.peer_claims = {p: cd for p, cd in self.peer_claims.items() if cd[0] != cell}

    def recover(self, view):
        self.peer_claims.clear()

    def current_route(self):
        return (self.goal,) if self.goal is not None else ()
