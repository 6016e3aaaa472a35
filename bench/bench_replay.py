"""Cost of tracing and of writing a replay, per nominal trial (Bernoulli 0.25).

Usage: python bench/bench_replay.py [N_SCENARIOS=50] [ALGORITHM=cbaa]

Reports the median CPU time of a trial without a tracer, with a tracer, and the
median cost of turning a trace into a file: JSON lines (plain and gzip) and the HTML
page, with their sizes; then one GIF. "Off by default, no cost when off" means the
untraced median is the plain run_trial cost (the hooks are ``is not None`` tests).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

from mrtabench.allocators import resolve_setting
from mrtabench.replay import Tracer, render_gif, render_html
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial


def _cpu_ms(fn) -> float:
    c0 = time.process_time()
    fn()
    return (time.process_time() - c0) * 1e3


def bench(algorithm: str = "cbaa", n: int = 50, channel: str = "bernoulli:0.25") -> None:
    setting = resolve_setting(algorithm, "minmax")
    specs = [TrialSpec(s, setting, channel) for s in nominal_scenarios(n).scenarios]
    run_trial(specs[0])  # warm-up
    plain = [_cpu_ms(lambda: run_trial(spec)) for spec in specs]
    traced, traces = [], []
    for spec in specs:
        tracer = Tracer()
        traced.append(_cpu_ms(lambda: run_trial(spec, tracer)))
        traces.append(tracer.to_trace())
    events = [len(t.events) for t in traces]
    print(f"{algorithm} {channel}, {n} nominal trials (median CPU ms)")
    print(f"  run_trial, tracer=None   {statistics.median(plain):7.2f} ms")
    print(f"  run_trial, Tracer()      {statistics.median(traced):7.2f} ms   "
          f"({statistics.median(events):.0f} events per trial)")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for label, name in (("trace .jsonl", "t.jsonl"), ("trace .jsonl.gz", "t.jsonl.gz"), ("HTML page", "p.html")):
            costs, sizes = [], []
            for k, trace in enumerate(traces):
                path = tmp / f"{k}-{name}"
                write = (lambda: render_html(trace, path)) if name.endswith("html") else (lambda: trace.save(path))
                costs.append(_cpu_ms(write))
                sizes.append(path.stat().st_size / 1024)
            print(f"  write {label:<17}{statistics.median(costs):7.2f} ms   median size {statistics.median(sizes):7.1f} KiB")
        gif = tmp / "r.gif"
        w0 = time.perf_counter()
        render_gif(traces[0], gif)
        print(f"  one GIF (10 fps, 6x)  {time.perf_counter() - w0:8.2f} s wall   size {gif.stat().st_size / 1024:7.1f} KiB")


if __name__ == "__main__":
    bench(sys.argv[2] if len(sys.argv) > 2 else "cbaa", int(sys.argv[1]) if len(sys.argv) > 1 else 50)
