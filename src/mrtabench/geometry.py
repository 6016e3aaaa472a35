"""Grid geometry shared by the simulator and the allocators.

Cells are ``(x, y)`` integer tuples on a ``g x g`` four-connected grid. Headings are
quarter-turn indices in the planner's neighbour order ``N, E, S, W`` (docs/benchmark.md,
"Planner"), with north = ``+y`` and east = ``+x``.
"""

from __future__ import annotations

Cell = tuple[int, int]

NORTH, EAST, SOUTH, WEST = 0, 1, 2, 3
HEADING_NAMES = ("N", "E", "S", "W")
#: Unit step per heading, in neighbour order N, E, S, W.
STEPS: tuple[Cell, ...] = ((0, 1), (1, 0), (0, -1), (-1, 0))


def manhattan(a: Cell, b: Cell) -> int:
    """Manhattan distance ``d1`` (docs/benchmark.md, "Problem")."""
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


def quarter_turns(heading: int, new_heading: int) -> int:
    """Quarter turns of the shortest rotation between two headings (0, 1 or 2)."""
    diff = (new_heading - heading) % 4
    return 2 if diff == 2 else (1 if diff else 0)


def heading_towards(src: Cell, dst: Cell) -> int:
    """Heading of the unit step ``src -> dst`` (the cells must be 4-neighbours)."""
    return STEPS.index((dst[0] - src[0], dst[1] - src[1]))


def open_route_length(start: Cell, route) -> int:
    """Open route length ``L_i`` from ``start`` through ``route``; 0 if empty.

    See docs/benchmark.md, "Problem".
    """
    total = 0
    here = start
    for cell in route:
        total += abs(here[0] - cell[0]) + abs(here[1] - cell[1])
        here = cell
    return total
