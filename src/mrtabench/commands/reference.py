"""The ``optimal`` command: centralized optimal references of one scenario (SPEC 12)."""

from __future__ import annotations

import json

from ..reference import DEFAULT_EXACT_LIMIT, OBJECTIVES, optimal_references
from .core import add_scenario_source, scenario_from_args


def _solution_dict(solution) -> dict:
    return dict(
        objective=solution.objective, value=solution.value, method=solution.method,
        lower_bound=solution.lower_bound, gap=solution.gap,
        j_max=solution.j_max, j_sum=solution.j_sum, lengths=list(solution.lengths),
        routes=[[list(cell) for cell in route] for route in solution.routes],
    )


def cmd_optimal(args) -> int:
    scenario = scenario_from_args(args)
    objectives = (args.objective,) if args.objective else OBJECTIVES
    result = optimal_references(scenario, objectives, exact_limit=args.exact_limit,
                                iterations=args.iterations)
    if args.json:
        payload = dict(scenario_id=scenario.scenario_id, grid_size=scenario.grid_size,
                       n_robots=scenario.n_robots, n_targets=scenario.n_targets,
                       runtime_s=result.runtime_s,
                       solutions={o: _solution_dict(result[o]) for o in objectives})
        print(json.dumps(payload))
        return 0
    print(f"scenario {scenario.scenario_id}: {scenario.grid_size}x{scenario.grid_size} grid, "
          f"{scenario.n_robots} robots, {scenario.n_targets} targets ({result.runtime_s * 1e3:.1f} ms)")
    for objective in objectives:
        sol = result[objective]
        name = "J_max" if objective == "minmax" else "J_sum"
        if sol.exact:
            head = f"{name}* = {sol.value} [exact]"
        else:
            head = f"{name}* in [{sol.lower_bound}, {sol.value}] [heuristic, bound gap {100 * sol.gap:.1f}%]"
        print(f"{objective}: {head}  routes: J_max {sol.j_max}, J_sum {sol.j_sum}")
        for robot, (start, route, length) in enumerate(zip(scenario.starts, sol.routes, sol.lengths)):
            cells = " -> ".join(f"({x},{y})" for x, y in route) or "(idle)"
            print(f"  robot {robot} from ({start[0]},{start[1]}), L={length}: {cells}")
    return 0


def _limit(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"--exact-limit expects an integer, got {text!r}") from None
    return value


def register(sub) -> None:
    p = sub.add_parser("optimal", help="exact optimal (or bounded heuristic) J_max*/J_sum* and routes of a scenario")
    add_scenario_source(p)
    p.add_argument("--objective", choices=OBJECTIVES, default=None, help="solve one objective (default: both)")
    p.add_argument("--exact-limit", type=_limit, default=DEFAULT_EXACT_LIMIT,
                   help=f"largest target count solved exactly (default {DEFAULT_EXACT_LIMIT}, at most 16)")
    p.add_argument("--iterations", type=int, default=60, help="local-search rounds of the heuristic beyond the limit")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_optimal)
