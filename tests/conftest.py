"""Shared test helpers."""

import pytest


@pytest.fixture(autouse=True)
def _private_cost_cache(tmp_path_factory, monkeypatch):
    """Calibrated campaign costs go to a per-session temporary cache, never the user's."""
    monkeypatch.setenv("MRTABENCH_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "mrtabench-cache"))
    # a trial whose team is not compiled yet compiles it at once (no background build, no Python stand-in)
    monkeypatch.setenv("MRTABENCH_BACKGROUND_BUILD", "0")


@pytest.fixture
def verified_twins(monkeypatch):
    """Every compiled twin runs, whatever ``twin_digests.json`` says: the equivalence tests
    compare a twin with its Python reference, and must do so after an edit to the
    reference, before ``scripts/refresh_twins.py`` records the pair as verified (otherwise
    they would compare the reference with itself)."""
    from mrtabench import twins
    monkeypatch.setattr(twins, "current", lambda name: True)


MIN_MOTION_S = 1.5


class SafetyTracer:
    """A tracer that asserts the strict collision rule at every move.

    No robot may enter a cell another robot occupies, nor a cell another robot left
    less than the minimum motion time ago (it is still travelling out of it), which
    also rules out swaps.
    """

    def __init__(self, starts):
        self.positions = dict(enumerate(starts))
        self.left = {}  # cell -> (robot, time it jumped out)
        self.entries = []  # (time, robot, cell)
        self.collisions = []  # (time, robot, cell)
        self.violations = []

    def moved(self, t, robot, cell, heading, first, is_target):
        for other, where in self.positions.items():
            if other != robot and where == cell:
                self.violations.append(f"t={t:.2f}: robot {robot} entered {cell} occupied by {other}")
        if cell in self.left:
            other, t_left = self.left[cell]
            if other != robot and t - t_left < MIN_MOTION_S:
                self.violations.append(f"t={t:.2f}: robot {robot} entered {cell} that {other} was leaving")
        self.left[self.positions[robot]] = (robot, t)
        self.positions[robot] = cell
        self.entries.append((t, robot, cell))

    def collision(self, t, robot, cell):
        self.collisions.append((t, robot, cell))

    def __getattr__(self, name):  # every other hook is a no-op
        return lambda *args, **kwargs: None


@pytest.fixture
def safety_tracer():
    return SafetyTracer
