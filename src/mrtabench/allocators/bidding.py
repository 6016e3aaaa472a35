"""Shared bidding pieces of the auction and bundle methods (CBAA, ACBBA, PI, HIPC).

* :func:`outbids` / :func:`undercuts`: the deterministic comparisons with the
  benchmark's tie-break (docs/benchmark.md, "Allocators": values equal within ``EPS`` go
  to the lower robot id); a bid wins when it is higher (CBAA, ACBBA, HIPC), a PI
  significance when it is lower.
* :class:`BundleAllocator`: what ACBBA (Johnson et al. 2010), PI (Zhao et al. 2016)
  and HIPC share: the planning depth ``B``, the claim table, the own path and the
  message clock, and the *held* test and suffix release of a bundle (a broken entry
  releases everything after it, the published bundle rule).
"""

from __future__ import annotations

from ..geometry import Cell
from .base import EPS, Allocator
from .routes import DEPTH, ClaimTable, first_broken


def outbids(bid: float, robot: int, other_bid: float, other: int) -> bool:
    """``bid`` of ``robot`` beats ``other_bid`` of ``other``: higher, or equal (within eps) and lower id."""
    return bid > other_bid + EPS or (abs(bid - other_bid) <= EPS and robot < other)


def undercuts(value: float, robot: int, other_value: float, other: int) -> bool:
    """``value`` of ``robot`` beats ``other_value`` of ``other`` where lower is better (PI's
    significances): lower, or equal (within eps) and lower id."""
    return value < other_value - EPS or (abs(value - other_value) <= EPS and robot < other)


class BundleAllocator(Allocator):
    """Base of the bundle methods: depth ``B``, claim table, path, clock, suffix release.

    Subclasses implement :meth:`_release` (their own release record for one held cell)
    and call ``super().setup(...)`` before creating their own state.
    """

    parameters = (DEPTH,)

    def __init__(self, *, depth: int = 2):
        self.depth = depth

    def setup(self, robot_id, n_robots, objective, rng):
        super().setup(robot_id, n_robots, objective, rng)
        self.table = ClaimTable()
        self.path: list[Cell] = []
        self.clock = 0

    def _held(self, cell: Cell) -> bool:
        """This robot is the cell's winner in its own table."""
        return self.table.winner(cell) == self.robot_id

    def _release(self, cell: Cell) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def release_suffix(self, index: int) -> list[Cell]:
        """Release ``path[index:]`` (each through :meth:`_release`); return the released cells."""
        suffix = self.path[index:]
        for cell in suffix:
            self._release(cell)
        del self.path[index:]
        return suffix

    def release_broken(self, valid) -> None:
        """Release the path from its first entry that is no longer valid or held."""
        self.release_suffix(first_broken(self.path, lambda c: c in valid and self._held(c)))

    def current_route(self):
        return tuple(self.path)
