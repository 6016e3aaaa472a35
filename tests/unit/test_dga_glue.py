"""DGA's update glue: the shortcuts taken around the compiled kernels give what the plain
construction gives (the same snapshot, problem, seeds and plans)."""

import numpy as np
import pytest

from mrtabench.allocators import make_view, resolve_setting
from mrtabench.allocators.dga.ops import GaProblem, open_mask, uniform_speeds
from mrtabench.allocators.dga.plans import PlanningContext

G = 19
STARTS = {0: (0, 0), 1: (0, 6), 2: (0, 12), 3: (0, 18)}
TARGETS = tuple(sorted([(3, 3), (7, 1), (10, 10), (2, 15), (15, 17), (9, 4), (12, 12), (1, 8), (5, 5), (18, 0)]))


def view_of(robot_id, team_speeds=(), cells=None, targets=TARGETS):
    cells = cells or STARTS
    return make_view(robot_id=robot_id, n_robots=len(cells), grid_size=G, time_s=0.0, cell=cells[robot_id],
                     heading=1, start_cell=STARTS[robot_id], active_targets=targets, quarantined=(),
                     valid_targets=targets, peer_positions={r: c for r, c in cells.items() if r != robot_id},
                     team_speeds=team_speeds)


def assert_same_problem(a: GaProblem, b: GaProblem):
    for name in ("start_dist", "cell_dist", "speed", "allowed", "append_floors"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and np.array_equal(x, y), name
    assert (a.objective, a.own_slot, a.timed) == (b.objective, b.own_slot, b.timed)


@pytest.mark.parametrize("speeds, timed", [((1.0, 1.0, 1.0, 1.0), False), ((1.0, 1.0, 1.0, 1.5), True),
                                           ((), False)])
def test_the_snapshot_of_all_one_speeds_is_the_problem_priced_with_them(speeds, timed):
    """The allocator builds a snapshot without the speeds when all are 1; that is the
    problem the speeds themselves give (and a differing speed still prices in time)."""
    allocator = resolve_setting("dga", "minsum").build()
    allocator.setup(1, 4, "minsum", np.random.default_rng(0))
    view = view_of(1, speeds)
    ctx = allocator.context(view)
    team = tuple(sorted(STARTS.items()))
    plain = PlanningContext(TARGETS, team, 1, allocator.objective_code, G, view.oracle,
                            view.speed_of if speeds else None)
    assert_same_problem(ctx.problem, plain.problem)
    assert ctx.problem.timed is timed


def test_homogeneous_problems_share_their_all_one_arrays_and_never_write_them():
    start = np.arange(12, dtype=np.int64).reshape(3, 4)
    dist = np.zeros((4, 4), np.int64)
    a, b = GaProblem(start, dist, 0, 0), GaProblem(start + 1, dist, 1, 2)
    assert a.speed is b.speed is uniform_speeds(3) and a.allowed is b.allowed is open_mask(3, 4)
    assert a.speed.dtype == np.float64 and a.allowed.dtype == np.bool_
    assert np.array_equal(a.speed, np.ones(3)) and np.array_equal(a.allowed, np.ones((3, 4), np.bool_))
    assert a.timed is False


def test_an_update_on_all_one_speeds_plans_as_one_without_speeds():
    def run(speeds):
        allocator = resolve_setting("dga", "minmax").build()
        allocator.setup(2, 4, "minmax", np.random.default_rng(7))
        view = view_of(2, speeds)
        allocator.plan(view)
        return allocator.export_plan(), allocator.flush(view)
    assert run((1.0,) * 4) == run(())
