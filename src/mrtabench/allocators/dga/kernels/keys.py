"""Fitness keys: a plan's route lengths (or times) combined into the exact key it is ranked by.

MinMax ranks by ``KEY_SCALE * J_max + J_sum``, MinSum by ``KEY_SCALE * J_sum + J_max``,
integers in a homogeneous team and route times ``L_r / v_r`` in a timed one
(docs/allocators_matching_evolutionary.md, "Encoding and fitness"; Patel et al. 2020). Every
other stage prices a plan or an append through these inlined helpers.
"""

from __future__ import annotations

import numpy as np

from ....jit import kernel
from ..ops import KEY_SCALE, MINMAX


@kernel(inline="always")
def _combine(j_max, j_sum, objective):
    if objective == MINMAX:
        return KEY_SCALE * j_max + j_sum
    return KEY_SCALE * j_sum + j_max


@kernel(inline="always")
def _route_length(route, n, start_row, dist):
    if n == 0:
        return 0
    total = start_row[route[0]]
    for k in range(n - 1):
        total += dist[route[k], route[k + 1]]
    return total


@kernel(inline="always")
def _int_totals(lengths):
    """``(J_max, J_sum)`` of integer route lengths (the homogeneous :func:`.ops.totals`)."""
    j_max, j_sum = 0, 0
    for r in range(lengths.shape[0]):
        j_sum += lengths[r]
        if lengths[r] > j_max:
            j_max = lengths[r]
    return j_max, j_sum


@kernel(inline="always")
def _time_totals(lengths, speed):
    """``(J_max, J_sum)`` of route times ``lengths[r] / speed[r]`` (the timed :func:`.ops.totals`)."""
    t_max, t_sum = 0.0, 0.0
    for r in range(lengths.shape[0]):
        t = lengths[r] / speed[r]
        t_sum += t
        if t > t_max:
            t_max = t
    return t_max, t_sum


@kernel(inline="always")
def _append_key(length, d, v, j_max, j_sum, t_max, t_sum, timed, objective):
    """:func:`.ops.append_key`: ``(key, append cost)`` of a cell ``d`` steps past a route of ``length``."""
    if timed:
        new_time = (length + d) / v
        return _combine(t_max if t_max > new_time else new_time, t_sum - length / v + new_time, objective), d / v
    new_len = length + d
    return float(_combine(j_max if j_max > new_len else new_len, j_sum + d, objective)), float(d)


@kernel
def _plan_key(routes, lens, start, dist, speed, timed, objective):
    lengths = np.empty(routes.shape[0], np.int64)
    for r in range(routes.shape[0]):
        lengths[r] = _route_length(routes[r], lens[r], start[r], dist)
    if timed:
        t_max, t_sum = _time_totals(lengths, speed)
        return _combine(t_max, t_sum, objective)
    j_max, j_sum = _int_totals(lengths)
    return float(_combine(j_max, j_sum, objective))
