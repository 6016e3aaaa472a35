"""The conformance checks must catch broken plugins (checks that cannot fail are defects)."""

import random
import pytest

from mrtabench.allocators import ALLOCATORS, Allocator, AllocatorMessage, register, resolve_setting
from mrtabench.testing import ConformanceError, check_allocator
from mrtabench.testing import conformance as cf


class Nearest(Allocator):
    """A well-behaved baseline: nearest valid target."""

    name = "t_nearest"

    def plan(self, view):
        if not view.valid_targets:
            return None
        return min(view.valid_targets, key=lambda c: (view.distance(view.cell, c), c))


class ManhattanNearest(Nearest):
    """Nearest target by Manhattan distance: right on the empty grid, wrong on a map."""

    name = "t_manhattan_nearest"

    def plan(self, view):
        if not view.valid_targets:
            return None
        return min(view.valid_targets, key=lambda c: (abs(c[0] - view.cell[0]) + abs(c[1] - view.cell[1]), c))


class GlobalRandom(Nearest):
    name = "t_global_random"

    def plan(self, view):
        return random.choice(view.valid_targets) if view.valid_targets else None


class InvalidGoal(Nearest):
    name = "t_invalid_goal"

    def plan(self, view):
        return view.start_cell


class Unpicklable(Nearest):
    name = "t_unpicklable"

    def setup(self, robot_id, n_robots, objective, rng):
        super().setup(robot_id, n_robots, objective, rng)
        self.callback = lambda: robot_id


class LooseMessage(AllocatorMessage):
    """A plain (mutable) subclass: not a frozen dataclass of its own."""

    def __init__(self, sender):
        object.__setattr__(self, "sender", sender)
        object.__setattr__(self, "cell", None)
        object.__setattr__(self, "note", 1)


class SendsLooseMessages(Nearest):
    name = "t_loose_messages"

    def flush(self, view):
        return [LooseMessage(self.robot_id)]


class WritesPeerPositions(Nearest):
    """Tries to write into the shared peer snapshot (once the shell's own dict, now read-only)."""

    name = "t_writes_peers"

    def plan(self, view):
        view.peer_positions[self.robot_id] = view.cell
        return super().plan(view)


class RebindsViewField(Nearest):
    """Goes around the frozen dataclass and rebinds a field of a cached view."""

    name = "t_rebinds_view"

    def plan(self, view):
        object.__setattr__(view, "valid_targets", ())
        return None


class KeywordParams(Nearest):
    name = "t_kwargs"

    def __init__(self, **params):
        self.params_seen = params


class UndeclaredParam(Nearest):
    name = "t_undeclared"

    def __init__(self, *, radius: int = 3):
        self.radius = radius


@pytest.fixture
def registered():
    names = []

    def _register(cls):
        register(cls)
        names.append(cls.name)
        return resolve_setting(cls.name)

    yield _register
    for name in names:
        ALLOCATORS.remove(name)


def test_well_behaved_allocator_passes(registered):
    check_allocator(registered(Nearest))


@pytest.mark.parametrize("cls,check,fragment", [
    (GlobalRandom, cf.check_deterministic, "differ"),
    (InvalidGoal, cf.check_valid_goals_and_completion, "not a valid target"),
    (Unpicklable, cf.check_picklable, "does not pickle"),
    (SendsLooseMessages, cf.check_messages_frozen, "frozen"),
    (ManhattanNearest, cf.check_prices_by_map, "prices \\(2, 0\\) by Manhattan"),
    (WritesPeerPositions, cf.check_view_untouched, "tried to modify its RobotView"),
    (RebindsViewField, cf.check_view_untouched, r"changed its RobotView \(valid_targets\)"),
    (KeywordParams, cf.check_registered_class, r"no \*args / \*\*params"),
    (UndeclaredParam, cf.check_registered_class, "declares"),
])
def test_broken_allocator_is_caught(registered, cls, check, fragment):
    setting = registered(cls)
    with pytest.raises(ConformanceError, match=fragment):
        check(setting)


def test_views_are_read_only():
    from dataclasses import FrozenInstanceError

    from mrtabench.allocators import make_view
    peers = {1: (2, 2)}
    view = make_view(robot_id=0, n_robots=2, grid_size=5, time_s=0.0, cell=(0, 0), heading=1, start_cell=(0, 0),
                     active_targets=[(1, 1)], quarantined=[], valid_targets=[(1, 1)], peer_positions=peers)
    with pytest.raises(TypeError):
        view.peer_positions[1] = (0, 0)
    with pytest.raises(FrozenInstanceError):
        view.cell = (1, 1)
    assert view.valid_targets == ((1, 1),) and isinstance(view.active_targets, tuple)
    peers[1] = (4, 4)  # the caller's dict is copied, not shared
    assert view.peer_positions[1] == (2, 2)
