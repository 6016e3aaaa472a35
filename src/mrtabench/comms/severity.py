"""Nominal severity ``q`` of a channel given as text (``trial --comm``), as campaigns record it.

A campaign config states each condition's severity beside its level (docs/benchmark.md
§7); a single trial run from the command line only has the channel text, so its record
would say 0. This maps the text back the same way: a model without a level (ideal) is
0; a model that declares a linear severity -> level map
(:meth:`~.models.LossModel.severity_level`: Bernoulli, Gilbert-Elliott, ``q = 100 p``;
for ``pgg``/``pbb`` the stationary drop fraction) is inverted; a model whose levels are
calibrated per severity (Rayleigh) interpolates its calibration table linearly (so
``rayleigh:-50.66`` is 25, as in the pre-allocation campaign) and is NaN outside it or
without a table.
"""

from __future__ import annotations

import numpy as np

from .channel import parse_channel

#: Calibrated (severity, level) trajectories: the core campaign's Rayleigh receiver
#: thresholds in dBm (docs/benchmark.md §7).
CALIBRATED_LEVELS = {"rayleigh": ((5.0, -59.40), (10.0, -56.04), (20.0, -52.15), (30.0, -49.17),
                                  (40.0, -46.04), (50.0, -42.16), (60.0, -37.79), (70.0, -32.58))}


def channel_severity(channel) -> float:
    """The nominal severity of ``MODEL[:LEVEL]`` (0 for ideal; NaN when the model has no scale)."""
    spec = parse_channel(channel)
    cls = spec.model_class
    if cls.example_level is None:
        return 0.0
    full = cls.severity_level(100.0)
    if full:
        return round(100.0 * spec.level / full, 9)
    table = CALIBRATED_LEVELS.get(spec.model)
    if table is None:
        return float("nan")
    qs, levels = zip(*table)
    if not min(levels) <= spec.level <= max(levels):
        return float("nan")
    order = sorted(range(len(levels)), key=levels.__getitem__)
    return round(float(np.interp(spec.level, [levels[i] for i in order], [qs[i] for i in order])), 6)
