"""Breadth-first distance fields on an occupancy grid: compiled kernel and reference.

A field holds, for one source cell, the number of four-connected unit steps to every
cell of the map (``unreachable`` where no path exists; blocked cells are unreachable).
Cells are flat indices ``x * height + y``. :func:`bfs_fields` fills ``K`` fields in one
compiled call (one queue array reused); :func:`bfs_field_reference` is the readable
version the tests hold it to.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numba import njit


def field_dtype(n_cells: int):
    """Smallest field type: ``uint16`` while every distance fits below its sentinel."""
    return np.uint16 if n_cells < np.iinfo(np.uint16).max else np.int32


def unreachable_value(dtype) -> int:
    return int(np.iinfo(dtype).max)


@njit(cache=True)
def _bfs_into(blocked, width, height, source, out, queue, unreachable):
    out[:] = unreachable
    if blocked[source]:
        return
    out[source] = 0
    queue[0] = source
    head, tail = 0, 1
    while head < tail:
        idx = queue[head]
        head += 1
        nxt_d = out[idx] + 1
        x, y = idx // height, idx % height
        if y + 1 < height:
            n = idx + 1
            if out[n] == unreachable and not blocked[n]:
                out[n] = nxt_d
                queue[tail] = n
                tail += 1
        if x + 1 < width:
            n = idx + height
            if out[n] == unreachable and not blocked[n]:
                out[n] = nxt_d
                queue[tail] = n
                tail += 1
        if y >= 1:
            n = idx - 1
            if out[n] == unreachable and not blocked[n]:
                out[n] = nxt_d
                queue[tail] = n
                tail += 1
        if x >= 1:
            n = idx - height
            if out[n] == unreachable and not blocked[n]:
                out[n] = nxt_d
                queue[tail] = n
                tail += 1


@njit(cache=True)
def _bfs_many(blocked, width, height, sources, out, unreachable):
    queue = np.empty(width * height, np.int64)
    for k in range(sources.shape[0]):
        _bfs_into(blocked, width, height, sources[k], out[k], queue, unreachable)


def bfs_fields(blocked: np.ndarray, sources, dtype=None) -> np.ndarray:
    """Distance fields ``(K, width*height)`` from each flat source index.

    Args:
        blocked: ``(width, height)`` bool mask.
        sources: flat indices ``x * height + y``.
        dtype: field type; default :func:`field_dtype` of the cell count.
    """
    width, height = blocked.shape
    dtype = field_dtype(width * height) if dtype is None else dtype
    flat = np.ascontiguousarray(blocked, dtype=np.uint8).reshape(-1)
    src = np.asarray(sources, dtype=np.int64).reshape(-1)
    out = np.empty((src.shape[0], width * height), dtype)
    if src.shape[0]:
        _bfs_many(flat, width, height, src, out, out.dtype.type(unreachable_value(dtype)))
    return out


def bfs_field_reference(blocked: np.ndarray, source: tuple[int, int]) -> dict[tuple[int, int], int]:
    """Steps from ``source`` to every reachable free cell (plain-Python reference)."""
    width, height = blocked.shape
    if blocked[source]:
        return {}
    dist = {source: 0}
    queue = deque([source])
    while queue:
        x, y = queue.popleft()
        for nx, ny in ((x, y + 1), (x + 1, y), (x, y - 1), (x - 1, y)):
            if 0 <= nx < width and 0 <= ny < height and not blocked[nx, ny] and (nx, ny) not in dist:
                dist[(nx, ny)] = dist[(x, y)] + 1
                queue.append((nx, ny))
    return dist
