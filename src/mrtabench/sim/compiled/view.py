"""What a robot's view is made of in the loop: its valid targets and the empty grid's
distances (:class:`mrtabench.allocators.base.RobotView` builds the same from the same state).
Teams read a robot's view only through these.
"""

from __future__ import annotations

import numpy as np

from ...jit import kernel
from .layout import ACTIVE, K_QUNTIL, K_RT


@kernel(_nrt=False, inline="always")
def manhattan(a, b, g):
    """The empty grid's path distance between flat cells ``a`` and ``b``."""
    return abs(a // g - b // g) + abs(a % g - b % g)


@kernel(_nrt=False, inline="always")
def is_valid(tb, r, k, now):
    until = tb[K_QUNTIL][r, k]
    return tb[K_RT][r, k, ACTIVE] != 0 and (np.isnan(until) or until <= now)
