"""Per-trial cost on maps against the nominal trial (used by ``bench_maps.py``).

Run alone: ``python bench/bench_maps_trials.py [TRIALS=10]``. Reports median CPU and
wall milliseconds per trial for each setting on the nominal 19x19 set and on the 64x64
warehouse (4 robots, 10 targets, Bernoulli 0.25), the campaign cost model's estimate
for each (``mrtabench plan``'s numbers), and the nominal trial with the oracle forced to
BFS fields (what the oracle costs when it is not the closed form).
"""

from __future__ import annotations

import statistics
import sys
import time

from mrtabench.allocators import resolve_setting
from mrtabench.campaigns.costs import cost_model
from mrtabench.golden import GOLDEN_SETTINGS
from mrtabench.maps import FieldOracle, load_map
from mrtabench.maps import oracle as oracle_module
from mrtabench.scenarios import generate_map_scenarios, nominal_scenarios
from mrtabench.scenarios.on_map import equivalent_side
from mrtabench.sim.engine import TrialSpec, run_trial

CHANNEL = "bernoulli:0.25"


def _median_ms(setting, scenarios) -> tuple[float, float]:
    run_trial(TrialSpec(scenarios[0], setting, CHANNEL))
    wall, cpu = [], []
    for scenario in scenarios:
        w0, c0 = time.perf_counter(), time.process_time()
        run_trial(TrialSpec(scenario, setting, CHANNEL))
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return statistics.median(cpu) * 1e3, statistics.median(wall) * 1e3


def _paired_oracle_cost(setting, scenarios) -> tuple[float, float]:
    """Total CPU ms of the closed-form and the forced-fields trial, run interleaved.

    Each scenario runs once with the closed-form oracle and once with BFS fields, one
    right after the other, so machine drift and scenario mix cancel in the ratio of the
    totals (medians of two separate passes moved by +-30 % between runs).
    """
    base = forced = 0.0
    for scenario in scenarios:
        c0 = time.process_time()
        run_trial(TrialSpec(scenario, setting, CHANNEL))
        c1 = time.process_time()
        with _ForcedFields():
            run_trial(TrialSpec(scenario, setting, CHANNEL))
        c2 = time.process_time()
        base += c1 - c0
        forced += c2 - c1
    return base * 1e3, forced * 1e3


class _ForcedFields:
    """Context: build_oracle returns BFS fields even on an empty grid."""

    def __enter__(self):
        self.original = oracle_module.build_oracle

        def fields(world, sources, side=None):
            from mrtabench.maps import OccupancyGrid
            return FieldOracle(world if world is not None else OccupancyGrid.empty(side), sources)

        import mrtabench.sim.shell as shell
        self.shell = shell
        self.shell_original = shell.build_oracle
        shell.build_oracle = fields
        return self

    def __exit__(self, *exc):
        self.shell.build_oracle = self.shell_original


def trial_costs(n_trials: int) -> None:
    nominal = nominal_scenarios(n_trials).scenarios
    world = load_map("warehouse:64x64")
    warehouse = generate_map_scenarios(world, 4, 10, n_trials, 20260630).scenarios
    side = equivalent_side(warehouse[0])
    print(f"\nper trial, {CHANNEL}, median of {n_trials} (CPU ms / wall ms); estimate = campaign cost model")
    print(f"{'setting':<14} {'nominal':>15} {'fields on nominal':>18} {'warehouse64':>15} {'ratio':>6} "
          f"{'est nominal':>11} {'est wh64':>9}")
    added = []
    for name, objective in GOLDEN_SETTINGS:
        setting = resolve_setting(name, objective)
        base = _median_ms(setting, nominal)
        with _ForcedFields():
            forced = _median_ms(setting, nominal)
        mapped = _median_ms(setting, warehouse)
        paired = _paired_oracle_cost(setting, nominal)
        added.append((name + "/" + objective, paired))
        model = cost_model(name, None, setting.record_objective)
        print(f"{name + '/' + objective:<14} {base[0]:7.1f}/{base[1]:7.1f} {forced[0]:9.1f}/{forced[1]:8.1f} "
              f"{mapped[0]:7.1f}/{mapped[1]:7.1f} {mapped[0] / base[0]:6.1f} "
              f"{model.trial_s(19, 4, 10) * 1e3:11.1f} {model.trial_s(side, 4, 10) * 1e3:9.1f}")
    print(f"(warehouse64 equivalent side for the estimate: {side:.1f})")
    print(f"\nwhat BFS fields add to a nominal trial (interleaved, total CPU over {n_trials} scenarios; target <= 10 %)")
    for key, (base_ms, forced_ms) in added:
        print(f"{key:<14} closed form {base_ms:9.1f} ms  fields {forced_ms:9.1f} ms  added {100 * (forced_ms / base_ms - 1):+6.1f} %")
    total_base = sum(b for _, (b, _) in added)
    total_forced = sum(f for _, (_, f) in added)
    print(f"{'all nine':<14} closed form {total_base:9.1f} ms  fields {total_forced:9.1f} ms  "
          f"added {100 * (total_forced / total_base - 1):+6.1f} %")


if __name__ == "__main__":
    trial_costs(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
