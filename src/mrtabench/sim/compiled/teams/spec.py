"""The declaration a compiled team makes: which Python class it mirrors and what the loop
needs of it, compiled (its hooks) and in Python (its tables' sizes and first values).

:mod:`..registry` collects the five declarations; nothing outside a team's module reads
its fields by number.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


def no_tables(n: int, m: int, width: int) -> tuple:
    """``K_AUX`` to ``K_HS_X`` of a team that keeps nothing there (placeholders of the right types)."""
    return (np.zeros((n, 1), np.int64), np.zeros(1, np.int64), np.zeros(1), np.zeros(n, np.int64),
            np.zeros(n), np.zeros(n, np.int64))


def _no_init(al_i: np.ndarray, al_f: np.ndarray, al_r: np.ndarray) -> None:
    """Tables that start at zero."""


@dataclass(frozen=True)
class TeamSpec:
    """A team the loop runs whole.

    Attributes:
        name: the team's name: the twin's (:mod:`mrtabench.twins`) and ``K_TEAM``'s record field.
        kind: ``icfg[I_ALLOC]`` (1 and up; 0 is the Python team).
        mirrors: the Python allocator class the kernels re-implement (exactly this class).
        accepts: whether the loop implements a team with these parameters (``allocator.params``).
        fresh: whether an allocator has not been called yet (the loop starts from empty tables).
        fields: widths of ``K_AL_I``, ``K_AL_F`` (per robot and target) and ``K_AL_R`` (per robot).
        message_sizes: wire bytes of its message by its list's length + 1 (0: none), for a
            list of at most ``width`` targets.
        plan, flush, receive, removed, recover, collision: the hooks, compiled:
            ``plan(tb, r, now) -> goal``, ``flush(tb, r, now)``, ``receive(tb, r, bid) -> lost``
            (the delivered row is ``K_RX``), ``removed(tb, r, k, by_self)``, ``recover(tb, r)``,
            ``collision(tb, r)`` (the goal is then cleared); ``None``: the team has no such hook
            (no messages; a collision that keeps the goal).
        is_release: ``is_release(loc, intent, mseq)``, whether a delivered record releases its
            cell (it is then delivered even for an inactive cell).
        sends: whether its flush publishes (an event may then publish one record per target).
        route_width: the ``K_PATH`` width it needs beyond the message list's.
        tables: ``K_AUX`` to ``K_HS_X`` for ``(n, m, width)``.
        init: sets the tables' first values (``al_i``, ``al_f``, ``al_r``), in place.
    """

    name: str
    kind: int
    mirrors: type
    accepts: Callable[[dict], bool]
    fresh: Callable[[object], bool]
    fields: tuple[int, int, int]
    message_sizes: Callable[[int], np.ndarray]
    plan: object
    is_release: object
    flush: object = None
    receive: object = None
    removed: object = None
    recover: object = None
    collision: object = None
    sends: bool = True
    route_width: int = 1
    tables: Callable[[int, int, int], tuple] = no_tables
    init: Callable[[np.ndarray, np.ndarray, np.ndarray], None] = _no_init
