"""The teams the loop runs whole, and the loop's one door to them.

The loop calls ``team_call``, ``team_flush``, ``team_receive``, ``team_removed``,
``team_recover``, ``team_collision``, ``team_is_release`` and ``team_runs_whole``. Each is
resolved when the loop is compiled, from the team named by the table tuple's ``K_TEAM``
array (its record dtype's one field): the loop of a CBAA trial is compiled against CBAA's
kernels alone, and a quiet team's against none. So a trial compiles, and caches, only what
its team needs, and no branch on the team's kind is left in the loop.
"""

from __future__ import annotations

import numpy as np
from numba.extending import overload

from .clock import book, clock_ns
from .layout import AR_CALLS, B_VAL, K_AL_R, K_RX_F, K_TEAM
from .teams import acbba, cbaa, dmchba, hipc, pi
from .teams.spec import TeamSpec



#: The teams, by name (their modules' declarations).
TEAMS: dict[str, TeamSpec] = {spec.name: spec for spec in (cbaa.TEAM, acbba.TEAM, pi.TEAM, hipc.TEAM, dmchba.TEAM)}
#: The team of quiet or silent Python allocators: the loop logs their hooks for Python.
PYTHON = "python"


def team_marker(name: str) -> np.ndarray:
    """``K_TEAM`` for the team ``name`` (a spec's name or :data:`PYTHON`)."""
    return np.zeros(1, np.dtype([(name, np.int8)]))


def team_for(allocators) -> tuple[TeamSpec, dict] | None:
    """``(spec, options)`` of a team the loop runs whole: every robot's allocator exactly one
    spec's class (a subclass may change the rules, so it runs its own Python code), one set of
    parameters, and parameters the spec accepts; else ``None``."""
    kinds = {type(a) for a in allocators}
    if len(kinds) != 1:
        return None
    kind = kinds.pop()
    options = {tuple(sorted(a.params.items())) for a in allocators}
    if len(options) != 1:
        return None
    options = dict(options.pop())
    for spec in TEAMS.values():
        if kind is spec.mirrors and spec.accepts(options):
            return spec, options
    return None


def _spec(tb) -> TeamSpec | None:
    """The spec named by a table tuple's type (``None``: the Python team)."""
    name = next(iter(tb.types[K_TEAM].dtype.fields))
    return None if name == PYTHON else TEAMS[name]


def team_call(tb, r, now):
    """The shell's ``call_allocator``: the timed entry point, then the flush; the goal (-1: none)."""
    raise NotImplementedError


def team_flush(tb, r, now):
    raise NotImplementedError


def team_receive(tb, r):
    """``receive`` of the delivered row (``K_RX``): whether the robot's goal must go."""
    raise NotImplementedError


def team_removed(tb, r, k, by_self):
    raise NotImplementedError


def team_recover(tb, r):
    raise NotImplementedError


def team_collision(tb, r):
    """``on_collision_event``: whether the goal is cleared."""
    raise NotImplementedError


def team_is_release(tb, loc, intent, mseq):
    raise NotImplementedError


def team_runs_whole(tb):
    """Whether the loop runs the team's allocator itself (else it logs the hooks for Python)."""
    raise NotImplementedError


@overload(team_runs_whole)
def _runs_whole(tb):
    whole = _spec(tb) is not None
    return lambda tb: whole


@overload(team_call)
def _call(tb, r, now):
    spec = _spec(tb)
    if spec is None:
        return lambda tb, r, now: -1
    plan = spec.plan

    def call(tb, r, now):
        started = clock_ns(tb)
        goal = plan(tb, r, now)
        book(tb, r, started, True)
        tb[K_AL_R][r, AR_CALLS] += 1
        team_flush(tb, r, now)  # nothing for a team that sends nothing
        return goal
    return call


@overload(team_flush)
def _flush(tb, r, now):
    spec = _spec(tb)
    flush = None if spec is None else spec.flush
    if flush is None:
        return lambda tb, r, now: None
    return lambda tb, r, now: flush(tb, r, now)


@overload(team_receive)
def _receive(tb, r):
    spec = _spec(tb)
    receive = None if spec is None else spec.receive
    if receive is None:
        return lambda tb, r: False

    def impl(tb, r):
        bid = tb[K_RX_F][B_VAL]
        started = clock_ns(tb)
        lost = receive(tb, r, bid)
        book(tb, r, started, False)
        return lost
    return impl


@overload(team_removed)
def _removed(tb, r, k, by_self):
    spec = _spec(tb)
    if spec is None:
        return lambda tb, r, k, by_self: None
    removed = spec.removed

    def impl(tb, r, k, by_self):
        started = clock_ns(tb)
        removed(tb, r, k, by_self)
        book(tb, r, started, False)
    return impl


@overload(team_recover)
def _recover(tb, r):
    spec = _spec(tb)
    if spec is None:
        return lambda tb, r: None
    recover = spec.recover

    def impl(tb, r):
        started = clock_ns(tb)
        recover(tb, r)
        book(tb, r, started, False)
    return impl


@overload(team_collision)
def _collision(tb, r):
    spec = _spec(tb)
    collision = None if spec is None else spec.collision
    if collision is None:
        return lambda tb, r: False

    def impl(tb, r):
        started = clock_ns(tb)
        collision(tb, r)
        book(tb, r, started, False)
        return True
    return impl


@overload(team_is_release)
def _is_release(tb, loc, intent, mseq):
    spec = _spec(tb)
    if spec is None:
        return lambda tb, loc, intent, mseq: intent < 0
    is_release = spec.is_release
    return lambda tb, loc, intent, mseq: is_release(loc, intent, mseq)
