"""Uniform draws to indices: the one mapping every random decision of the GA uses.

Every random choice of DGA's search (Patel et al. 2020) consumes one uniform draw in
``[0, 1)`` from a flat array the caller draws in one block (:mod:`..ops`, "Randomness").
:func:`_pick` turns a draw into an index in ``range(n)`` exactly as the reference does, so
both backends read the same draw for the same decision.
"""

from __future__ import annotations

from ....jit import kernel


@kernel(inline="always")
def _pick(u, n):
    k = int(u * n)
    return n - 1 if k >= n else k
