"""Nominal severity ``q`` of a channel given as text (``trial --comm``), as campaigns record it.

A campaign config states each condition's severity beside its level (docs/benchmark.md
§7); a single trial run from the command line only has the channel text, so its record
would say 0. This maps the text back the same way: Bernoulli and Gilbert-Elliott
severity is the drop fraction in percent (``q = 100 p``; for ``pgg``/``pbb`` the
stationary drop fraction), Rayleigh severity interpolates the core campaign's
``P_sens`` trajectory linearly (so ``rayleigh:-50.66`` is 25, as in the pre-allocation
campaign) and is NaN outside it.
"""

from __future__ import annotations

import numpy as np

from .models import parse_channel

#: The core campaign's Rayleigh receiver thresholds (dBm) per severity (§7).
RAYLEIGH_SEVERITY_DBM = ((5.0, -59.40), (10.0, -56.04), (20.0, -52.15), (30.0, -49.17), (40.0, -46.04),
                         (50.0, -42.16), (60.0, -37.79), (70.0, -32.58))


def channel_severity(channel: str) -> float:
    """The nominal severity of ``MODEL[:LEVEL]`` (0 for ideal; NaN when the model has no scale)."""
    model = channel.partition(":")[0].strip().lower()
    level = float(parse_channel(channel).level)
    if model == "ideal":
        return 0.0
    if model in ("bernoulli", "gilbert_elliott"):
        return round(100.0 * level, 9)
    if model == "rayleigh":
        qs, dbm = zip(*RAYLEIGH_SEVERITY_DBM)
        if not dbm[0] <= level <= dbm[-1]:
            return float("nan")
        return round(float(np.interp(level, dbm, qs)), 6)
    return float("nan")
