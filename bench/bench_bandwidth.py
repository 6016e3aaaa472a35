"""Cost of byte counting on the bus, and bandwidth per allocator (issue 8).

Usage: ``python bench/bench_bandwidth.py [N_SCENARIOS=50]``

1. ``encoded_size`` per call for each documented message type.
2. Median nominal CBAA trial time with byte counting, and with the counter replaced by
   a no-op (the overhead the bandwidth columns add; target: CBAA stays ~10 ms).
3. Mean ``m_step``, ``bytes_per_step`` and bytes per allocator publication per
   registered allocator, ideal and Bernoulli 0.25.
"""

from __future__ import annotations

import statistics
import sys
import timeit

from mrtabench.allocators import ALLOCATORS, resolve_setting
from mrtabench.allocators.acbba import AcbbaRecord
from mrtabench.allocators.cbaa import CbaaDelta
from mrtabench.allocators.hipc import HipcRecord
from mrtabench.allocators.pi import PiRecord
from mrtabench.comms import bus as bus_module
from mrtabench.comms.bus import IntentMessage, StateMessage
from mrtabench.comms.encoding import encoded_size
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial


def size_call_cost() -> None:
    samples = [StateMessage(1, (3, 4), 7), IntentMessage(1, (3, 4), (3, 5), 2), CbaaDelta(0, (5, 6), 1, 2.0),
               AcbbaRecord(1, (2, 3), 1, 3.0, 4, 0, ((2, 3), (4, 5))), PiRecord(2, (1, 1), 2, 1.5, 3, 0, ((1, 1),)),
               HipcRecord(3, (1, 2), 3, 4.0, 5, 1, ((1, 1), (1, 2)))]
    for message in samples:
        encoded_size(message)
        n = 200_000
        per_call = timeit.timeit(lambda: encoded_size(message), number=n) / n
        print(f"encoded_size({type(message).__name__}) = {encoded_size(message):3d} B   {per_call * 1e9:6.0f} ns/call")


def median_trial_ms(scenarios, channel: str) -> float:
    setting = resolve_setting("cbaa")
    run_trial(TrialSpec(scenarios[0], setting, channel))
    times = []
    for scenario in scenarios:
        t = timeit.default_timer()
        run_trial(TrialSpec(scenario, setting, channel))
        times.append(timeit.default_timer() - t)
    return statistics.median(times) * 1e3


def overhead(scenarios) -> None:
    real = bus_module.encoded_size
    for channel in ("ideal", "bernoulli:0.25"):
        with_bytes = median_trial_ms(scenarios, channel)
        bus_module.encoded_size = lambda message: 0
        try:
            without = median_trial_ms(scenarios, channel)
        finally:
            bus_module.encoded_size = real
        print(f"cbaa {channel:<15} median trial {with_bytes:6.2f} ms with byte counting, "
              f"{without:6.2f} ms without")


def bandwidth_table(scenarios) -> None:
    print(f"{'algorithm':<10} {'channel':<15} {'m_step':>7} {'B/step':>7} {'B/alloc msg':>11} {'B sent':>8}")
    for name in ALLOCATORS.names():
        setting = resolve_setting(name, "minmax")
        for channel in ("ideal", "bernoulli:0.25"):
            records = [run_trial(TrialSpec(s, setting, channel)).record for s in scenarios]
            records = [r for r in records if r["termination"] != "error"]
            if not records:
                print(f"{name:<10} {channel:<15} (all trials errored)")
                continue
            m_step = statistics.mean(r["m_step"] for r in records)
            b_step = statistics.mean(r["bytes_per_step"] for r in records)
            alloc = sum(r["m_alloc"] for r in records)
            per_alloc = sum(r["bytes_alloc"] for r in records) / alloc if alloc else float("nan")
            sent = statistics.mean(r["bytes_sent"] for r in records)
            print(f"{name:<10} {channel:<15} {m_step:7.2f} {b_step:7.1f} {per_alloc:11.1f} {sent:8.0f}")


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    scenarios = nominal_scenarios(n).scenarios
    size_call_cost()
    overhead(scenarios)
    bandwidth_table(scenarios[: min(n, 20)])
