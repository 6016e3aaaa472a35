"""The ``compile`` command: build the compiled kernels once, ahead of the first trial."""

from __future__ import annotations

import sys


def cmd_compile(args) -> int:
    from ..jit import is_built
    from ..sim.compiled.warm import TEAM_NAMES, start_background
    from ..sim.prebuild import warm
    names = args.teams or list(TEAM_NAMES)
    unknown = [n for n in names if n not in TEAM_NAMES]
    if unknown:
        raise ValueError(f"no compiled team named {', '.join(unknown)}: known teams are {', '.join(TEAM_NAMES)}")
    cold = [n for n in names if not is_built(n)]
    if not cold:
        print("mrtabench: every compiled team asked for is built already")
        return 0
    if args.background:
        started = start_background(cold)
        print(f"mrtabench: {'building' if started else 'a build already runs for'} {', '.join(cold)} in the "
              "background; trials use the Python reference (same records) until each is built")
        return 0
    warm(cold, announce=lambda line: print(line, file=sys.stderr, flush=True))
    print(f"mrtabench: built {', '.join(cold)}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("compile", help="compile the kernels of the compiled teams once (else the first trials "
                                       "of a team run on the Python reference while it builds)")
    p.add_argument("teams", nargs="*", help="teams to build (default: all: cbaa acbba pi hipc dmchba dga)")
    p.add_argument("--background", action="store_true", help="start the build in a detached process and return")
    p.set_defaults(func=cmd_compile)
