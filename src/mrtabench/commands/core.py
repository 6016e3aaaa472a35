"""Core commands: ``scenarios``, ``trial`` and ``demo``."""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

from ..allocators import ALLOCATORS, resolve_setting
from ..comms.channel import parse_channel
from ..comms.severity import channel_severity
from ..paths import check_output_file
from ..resources import check_grid
from ..maps import load_map
from ..scenarios import generate_map_scenarios, generate_scenarios, read_scenarios_csv, write_scenarios_csv
from ..scenarios.dynamic import apply_dynamics
from ..scenarios.layout import NOMINAL_GRID, NOMINAL_ROBOTS, NOMINAL_SEED
from ..sim.config import ShellConfig
from ..sim.compute import parse_compute
from ..sim.engine import WHEN_BUILT, TrialSpec, run_trial


class DeprecatedAlias(argparse.Action):
    """Store like ``store``; when the old spelling (``deprecated``) is used, say so on stderr.

    ``--seed`` used to mean three things (trial seed, scenario-set seed, bootstrap seed);
    each meaning now has its own flag and ``--seed`` stays as the old spelling of each.
    """

    def __init__(self, option_strings, dest, deprecated: str = "--seed", **kwargs):
        self.deprecated = deprecated
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        if option_string == self.deprecated:
            preferred = next(o for o in self.option_strings if o != self.deprecated)
            print(f"note: {self.deprecated} is deprecated here; use {preferred}", file=sys.stderr)
        setattr(namespace, self.dest, values)


def bounded_int(low: int, what: str):
    """An argparse type: an integer ``>= low`` (argparse prefixes the flag's name to the message)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected {what}, got {value}")
        return value
    parse.__name__ = what
    return parse


positive_int = bounded_int(1, "a positive integer")
nonnegative_int = bounded_int(0, "a non-negative integer")


def add_scenario_source(parser) -> None:
    """``(--scenario-id K | --scenarios FILE --row K)`` plus the grid/team/target factors."""
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--scenario-id", type=nonnegative_int, help="id in the generated set (nominal: seed 20260630)")
    src.add_argument("--scenarios", type=Path, help="scenario CSV file")
    parser.add_argument("--row", type=nonnegative_int, help="trial_id within --scenarios")
    parser.add_argument("--grid", type=positive_int, default=None, help="grid side (default 19, or the file's header)")
    parser.add_argument("--robots", type=positive_int, default=None, help="team size (default 4, or the file's header)")
    parser.add_argument("--targets", type=positive_int, default=10)
    parser.add_argument("--set-seed", type=nonnegative_int, default=None,
                        help="scenario set seed (default 20260630, or the file's header)")


def scenario_from_args(args):
    """Resolve the scenario named by :func:`add_scenario_source` flags (ValueError if bad)."""
    check_grid(NOMINAL_GRID if args.grid is None else args.grid,
               NOMINAL_ROBOTS if args.robots is None else args.robots)
    if args.scenarios is not None:
        if args.scenarios.is_dir():
            raise ValueError(f"--scenarios {str(args.scenarios)!r} is a directory; give a scenario CSV file")
        if args.row is None:
            raise ValueError("--scenarios needs --row K (the trial_id of the row to run)")
        return read_scenarios_csv(args.scenarios, args.grid, args.robots, args.set_seed).by_id(args.row)
    if args.row is not None:
        raise ValueError("--row goes with --scenarios")
    scenario_set = generate_scenarios(NOMINAL_GRID if args.grid is None else args.grid,
                                      NOMINAL_ROBOTS if args.robots is None else args.robots, args.targets,
                                      args.scenario_id + 1, NOMINAL_SEED if args.set_seed is None else args.set_seed)
    dynamics = [getattr(args, k, None) for k in ("arrivals", "speeds", "capabilities")]
    return apply_dynamics(scenario_set, *dynamics).by_id(args.scenario_id)


def add_trial_flags(parser) -> None:
    parser.add_argument("--algorithm", required=True, help="allocator name (see --help of 'algorithms')")
    parser.add_argument("--plugin", action="append", default=[], metavar="MODULE",
                        help="import MODULE first (registers its allocators, e.g. mrtabench.allocators.policy)")
    parser.add_argument("--comm", default="ideal", help="MODEL[:LEVEL], e.g. bernoulli:0.25, rayleigh:-50.66")
    parser.add_argument("--objective", default="minmax", choices=("minmax", "minsum"))
    parser.add_argument("--depth", type=positive_int, default=None, help="planning depth B (ACBBA, PI, HIPC)")
    parser.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                        help="allocator parameter override, e.g. generations=10 (repeatable)")
    parser.add_argument("--trial-seed", "--seed", dest="trial_seed", type=nonnegative_int, default=None, action=DeprecatedAlias,
                        help="override the trial's simulator seed (--seed: deprecated spelling)")
    parser.add_argument("--timing", action="store_true",
                        help="measure allocator wall time (alloc_time_s; otherwise NaN, keeping records bit-identical)")
    parser.add_argument("--compute", default="off",
                        help="compute-aware timing: off, measured:FACTOR or modeled:BASE_S[,PER_PAIR_S]")
    parser.add_argument("--arrivals", help="release the generated scenario's targets: poisson:RATE | "
                                           "batch:T1,T2,... | initial:K,poisson:RATE (docs/dynamic_hetero.md)")
    parser.add_argument("--speeds", help="robot speed factors of the generated scenario: V1,V2,... or spread:S")
    parser.add_argument("--capabilities", help="capability tags of the generated scenario: none | split:P")
    parser.add_argument("--announce", default="instant", choices=("instant", "bus"),
                        help="how robots learn of a release: at once, or through the lossy bus (operator node)")
    add_scenario_source(parser)


def parse_param(text: str) -> tuple[str, object]:
    """``KEY=VALUE`` with VALUE read as an int, a float, true/false, or else text."""
    key, sep, raw = text.partition("=")
    key, raw = key.strip(), raw.strip()
    if not sep or not key or not raw:
        raise ValueError(f"--param expects KEY=VALUE, got {text!r}")
    lowered = raw.lower()
    if lowered in ("true", "false"):
        return key, lowered == "true"
    for convert in (int, float):
        try:
            return key, convert(raw)
        except ValueError:
            continue
    return key, raw


def import_plugins(modules) -> None:
    for module in modules:
        try:
            importlib.import_module(module)
        except Exception as exc:  # any failure to import a plugin is a usage problem
            raise ValueError(f"--plugin {module}: cannot import it: {exc}") from None


def trial_spec_from_args(args, campaign: str = "adhoc") -> TrialSpec:
    import_plugins(getattr(args, "plugin", []))
    overrides = dict(parse_param(p) for p in getattr(args, "param", []))
    if args.depth is not None:
        overrides["depth"] = args.depth
    setting = resolve_setting(args.algorithm.lower(), args.objective, **overrides)
    try:
        channel = parse_channel(args.comm)
    except ValueError as exc:
        raise ValueError(f"--comm {args.comm!r}: {exc}") from None
    try:
        compute = parse_compute(getattr(args, "compute", "off"))
    except ValueError as exc:
        raise ValueError(f"--compute {args.compute!r}: {exc}") from None
    scenario = scenario_from_args(args)
    if args.trial_seed is not None:
        scenario = replace(scenario, seed=int(args.trial_seed))
    if args.scenarios is not None and any(getattr(args, k, None) for k in ("arrivals", "speeds", "capabilities")):
        raise ValueError("--arrivals/--speeds/--capabilities apply to generated scenarios; a scenario CSV "
                         "carries them as columns")
    shell = ShellConfig(announce=getattr(args, "announce", "instant"))
    return TrialSpec(scenario, setting, channel, severity=channel_severity(channel), campaign=campaign,
                     timing=args.timing, compute=compute, shell=shell)


def json_safe(record: dict) -> dict:
    """Record with NaN as ``None`` (JSON has no NaN) and NumPy scalars as Python ones."""
    out = {}
    for key, value in record.items():
        if hasattr(value, "item"):
            value = value.item()
        if isinstance(value, float) and math.isnan(value):
            value = None
        out[key] = value
    return out


def cmd_trial(args) -> int:
    result = run_trial(trial_spec_from_args(args), compiled=WHEN_BUILT)  # no wait for a first compile
    record = result.record
    if args.json:
        print(json.dumps(json_safe(record), allow_nan=False))
    else:
        width = max(len(k) for k in record)
        for key, value in record.items():
            print(f"{key:<{width}}  {value}")
    return 0 if record["termination"] != "error" else 1


def parse_starts(text: str) -> tuple[tuple[int, int], ...]:
    """``x:y,x:y,...`` -> cells (ValueError naming the bad item)."""
    cells = []
    for item in text.split(","):
        parts = item.strip().split(":")
        try:
            if len(parts) != 2:
                raise ValueError
            cells.append((int(parts[0]), int(parts[1])))
        except ValueError:
            raise ValueError(f"--starts: expected x:y,x:y,... got item {item.strip()!r}") from None
    return tuple(cells)


def cmd_scenarios(args) -> int:
    check_output_file(args.out)
    if args.map is None:
        if args.starts is not None:
            raise ValueError("--starts goes with --map (the nominal grid uses edge-even starts)")
        check_grid(args.grid or NOMINAL_GRID, args.robots)
        scenario_set = generate_scenarios(args.grid or NOMINAL_GRID, args.robots, args.targets, args.trials, args.set_seed)
    else:
        if args.grid is not None:
            raise ValueError("--grid does not go with --map (the map sets the size)")
        world = load_map(args.map)
        starts = parse_starts(args.starts) if args.starts is not None else None
        n_robots = len(starts) if starts is not None else args.robots
        scenario_set = generate_map_scenarios(world, n_robots, args.targets, args.trials, args.set_seed, starts)
    scenario_set = apply_dynamics(scenario_set, args.arrivals, args.speeds, args.capabilities)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    path = write_scenarios_csv(scenario_set, args.out)
    print(f"wrote {len(scenario_set)} scenarios to {path}")
    return 0


def cmd_algorithms(args) -> int:
    from ..allocators import get_allocator
    for name in ALLOCATORS.names():
        cls = get_allocator(name)
        kind = "objective-specific" if cls.objective_specific else "shared"
        print(f"{name:<8} {cls.implementation_id():<9} {kind:<19} {dict(cls.default_params)}")
        for param in cls.parameters:
            print(f"{'':<8}   {param.name:<17} {param.allowed:<28} {param.doc}")
    return 0


def cmd_demo(args) -> int:
    """A handful of nominal trials per registered algorithm, printed as a small table."""
    from ..api import demo_records
    print(f"{'algorithm':<8} {'channel':<16} {'scen':>4} {'done':>5} {'s_max':>5} {'s_sum':>5} "
          f"{'m_sum':>5} {'dup':>4}")
    for r in demo_records(args.trials):
        print(f"{r['algorithm']:<8} {r['channel']:<16} {r['scenario_id']:>4} {str(r['completed']):>5} "
              f"{r['s_max']:>5} {r['s_sum']:>5} {r['m_sum']:>5} {r['duplicate_visits']:>4}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("trial", help="run one trial and print its record")
    add_trial_flags(p)
    p.add_argument("--json", action="store_true", help="print the record as one JSON object")
    p.set_defaults(func=cmd_trial)

    p = sub.add_parser("scenarios", help="generate a scenario set and write it as CSV")
    p.add_argument("--grid", type=positive_int, default=None, help="side of the empty grid (default 19)")
    p.add_argument("--map", default=None, metavar="FILE_OR_NAME",
                   help="a MovingAI .map file, a shipped map name or a generator spec (docs/maps.md)")
    p.add_argument("--starts", default=None, metavar="X:Y,...",
                   help="explicit start cells on the map (default: the edge-even map rule)")
    p.add_argument("--robots", type=positive_int, default=4)
    p.add_argument("--targets", type=positive_int, default=10)
    p.add_argument("--trials", type=positive_int, default=500)
    p.add_argument("--set-seed", "--seed", dest="set_seed", type=nonnegative_int, default=20260630, action=DeprecatedAlias,
                   help="scenario set seed (as --set-seed of 'trial'; --seed: deprecated spelling)")
    p.add_argument("--arrivals", help="release times: poisson:RATE | batch:T1,T2,... | initial:K,poisson:RATE "
                                      "(docs/dynamic_hetero.md); default: all targets at 0")
    p.add_argument("--speeds", help="robot speed factors: V1,V2,... or spread:S; default: all 1")
    p.add_argument("--capabilities", help="capability tags: none | split:P; default: none")
    p.add_argument("--out", type=Path, required=True, help="CSV file to write (parent directories are created)")
    p.set_defaults(func=cmd_scenarios)

    p = sub.add_parser("algorithms", help="list registered allocators and their default settings")
    p.set_defaults(func=cmd_algorithms)

    p = sub.add_parser("demo", help="run a few nominal trials of every algorithm")
    p.add_argument("--trials", type=positive_int, default=3)
    p.set_defaults(func=cmd_demo)
