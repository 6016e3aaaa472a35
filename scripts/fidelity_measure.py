"""Issue 18 before/after measurements of CBAA and ACBBA on the nominal layouts.

CBAA s_max/s_sum under ideal and Bernoulli 0.25/0.5/0.7 plus allocator messages under
ideal; ACBBA (MinSum scoring is shared) at depth 2 and 8 under ideal and Bernoulli 0.25.
Means are over completed trials; the completed count is printed beside them.

Usage: python scripts/fidelity_measure.py [N=500] [PART=all|cbaa|acbba] [KEY=VALUE ...]
(KEY=VALUE are allocator parameter overrides prefixed by the method, e.g.
acbba.lamport_clock=true; shell.KEY sets a ShellConfig field).
"""

import statistics
import sys

from mrtabench.allocators import resolve_setting
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.config import ShellConfig
from mrtabench.sim.engine import TrialSpec, run_trial

CBAA_CHANNELS = ["ideal", "bernoulli:0.25", "bernoulli:0.5", "bernoulli:0.7"]
ACBBA_CHANNELS = ["ideal", "bernoulli:0.25"]


def _value(text):
    return {"true": True, "false": False}.get(text.lower(), text)


def _row(label, channel, records):
    done = [r for r in records if r["completed"]]
    mean = lambda key: statistics.fmean(r[key] for r in done) if done else float("nan")  # noqa: E731
    print(f"{label:<22}{channel:<16}n={len(records):<4} complete={len(done):<4} "
          f"s_max={mean('s_max'):7.2f} s_sum={mean('s_sum'):7.2f} m_alloc={mean('m_alloc'):7.1f} "
          f"dup={mean('duplicate_visits'):.2f}", flush=True)


def main(n, part, overrides):
    scenarios = nominal_scenarios(n).scenarios
    shell = ShellConfig(**{k.split(".", 1)[1]: v for k, v in overrides.items() if k.startswith("shell.")})
    if part in ("all", "cbaa"):
        extra = {k.split(".", 1)[1]: v for k, v in overrides.items() if k.startswith("cbaa.")}
        setting = resolve_setting("cbaa", **extra)
        for channel in CBAA_CHANNELS:
            _row("cbaa", channel, [run_trial(TrialSpec(s, setting, channel, shell=shell)).record for s in scenarios])
    if part in ("all", "acbba"):
        extra = {k.split(".", 1)[1]: v for k, v in overrides.items() if k.startswith("acbba.")}
        for depth in (2, 8):
            setting = resolve_setting("acbba", "minsum", depth=depth, **extra)
            for channel in ACBBA_CHANNELS:
                _row(f"acbba depth={depth}", channel,
                     [run_trial(TrialSpec(s, setting, channel, shell=shell)).record for s in scenarios])


if __name__ == "__main__":
    args = sys.argv[1:]
    n = int(args[0]) if args else 500
    part = args[1] if len(args) > 1 else "all"
    overrides = dict(a.split("=", 1) for a in args[2:])
    overrides = {k: _value(v) for k, v in overrides.items()}
    main(n, part, overrides)
