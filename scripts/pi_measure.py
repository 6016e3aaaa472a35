"""Issue 18 PI review measurements: pre-allocation viable/stable and mission s_max/s_sum.

Usage:
  python scripts/pi_measure.py prealloc N TARGETS CHANNEL[;CHANNEL...] [KEY=VALUE ...]
  python scripts/pi_measure.py mission N CHANNEL[;CHANNEL...] [KEY=VALUE ...]

KEY=VALUE are PI parameter overrides (e.g. answer_rejected=true); ``alg=acbba`` measures
another allocator instead (one shared setting when it is not objective-specific), ``obj=minmax``
one objective only. Pre-allocation uses
the ``prealloc`` campaign's scenarios (19x19, 4 robots, seed 20260630) and PI's MinMax and
MinSum settings (depth is lifted to the target count, so the two differ only in name);
the mission part runs PI MinMax and MinSum on the nominal scenarios.
"""

import statistics
import sys

from mrtabench.allocators import get_allocator, resolve_setting
from mrtabench.prealloc import PreallocSpec, run_prealloc
from mrtabench.scenarios import generate_scenarios, nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial


def _value(text):
    return {"true": True, "false": False}.get(text.lower(), text)


def _objectives(alg, only=None):
    if only:
        return (only,)
    return ("minmax", "minsum") if get_allocator(alg).objective_specific else ("minmax",)


def prealloc(n, targets, channels, params, alg="pi", only=None):
    scenarios = generate_scenarios(19, 4, targets, n, 20260630).scenarios
    for objective in _objectives(alg, only):
        setting = resolve_setting(alg, objective, **params)
        for channel in channels:
            records = [run_prealloc(PreallocSpec(s, setting, channel)) for s in scenarios]
            errors = sum(bool(r["error"]) for r in records)
            viable = sum(bool(r["viable"]) for r in records)
            stable = sum(bool(r["stable"]) for r in records)
            ever = sum(r["first_viable_round"] is not None for r in records)
            rounds = statistics.fmean(r["rounds"] for r in records)
            print(f"prealloc {alg} {setting.record_objective:<7}{setting.params_text:<60} t={targets:<3}{channel:<16}n={n:<4} "
                  f"viable={viable:<4} ever_viable={ever:<4} stable={stable:<4} mean_rounds={rounds:6.1f} errors={errors}", flush=True)


def mission(n, channels, params, alg="pi", only=None):
    scenarios = nominal_scenarios(n).scenarios
    for objective in _objectives(alg, only):
        setting = resolve_setting(alg, objective, **params)
        for channel in channels:
            records = [run_trial(TrialSpec(s, setting, channel)).record for s in scenarios]
            done = [r for r in records if r["completed"]]
            mean = lambda key: statistics.fmean(r[key] for r in done) if done else float("nan")  # noqa: E731
            print(f"mission {alg} {setting.record_objective:<7}{setting.params_text:<60} {channel:<16}n={n:<4} complete={len(done):<4} "
                  f"s_max={mean('s_max'):7.2f} s_sum={mean('s_sum'):7.2f} m_alloc={mean('m_alloc'):7.1f} "
                  f"dup={mean('duplicate_visits'):.2f} stall={sum(r['stall_recoveries'] for r in records)}",
                  flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    kind = args[0]
    if kind == "prealloc":
        n, targets, channels, rest = int(args[1]), int(args[2]), args[3].split(";"), args[4:]
    else:
        n, channels, rest = int(args[1]), args[2].split(";"), args[3:]
    params = {k: _value(v) for k, v in (a.split("=", 1) for a in rest)}
    alg, only = params.pop("alg", "pi"), params.pop("obj", None)
    if kind == "prealloc":
        prealloc(n, targets, channels, params, alg, only)
    else:
        mission(n, channels, params, alg, only)
