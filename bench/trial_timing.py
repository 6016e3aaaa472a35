"""Shared timing loop of the per-trial speed benchmarks (CBAA, consensus, DGA/DMCHBA).

Scripts in ``bench/`` import it as a sibling module (``python bench/NAME.py`` puts this
folder on ``sys.path``). Wall time is reported beside process CPU time because a
shared machine inflates wall time.
"""

from __future__ import annotations

import statistics
import time

from mrtabench.sim.engine import TrialSpec, run_trial, warm_up


def time_trials(setting, scenarios, channel: str, timing: bool = False):
    """Run every scenario once; return (wall seconds, CPU seconds, records), per trial.

    A warm-up trial first loads the Numba caches so they do not count (and, when timed,
    the engine's own per-setting warm-up runs before the clocks start).
    """
    run_trial(TrialSpec(scenarios[0], setting, channel))
    if timing:  # a timed trial's one-off warm-up trial (engine.warm_up) runs here, unclocked
        warm_up(TrialSpec(scenarios[0], setting, channel, timing=True))
    wall, cpu, records = [], [], []
    for scenario in scenarios:
        w0, c0 = time.perf_counter(), time.process_time()
        records.append(run_trial(TrialSpec(scenario, setting, channel, timing=timing)).record)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return wall, cpu, records


def median_ms(setting, scenarios, channels) -> dict[str, tuple[float, float]]:
    """Median wall and CPU milliseconds per trial for each channel."""
    out = {}
    for channel in channels:
        wall, cpu, _ = time_trials(setting, scenarios, channel)
        out[channel] = (statistics.median(wall) * 1e3, statistics.median(cpu) * 1e3)
    return out
