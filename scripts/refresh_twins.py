"""Record the compiled twins' Python references as verified (src/mrtabench/twin_digests.json).

Run this ONLY AFTER THE TWIN'S EQUIVALENCE TEST PASSES. The digests say "the compiled
twin was checked against exactly these Python sources"; the compiled path runs only
while they match (mrtabench.twins). Refreshing without the test lets the compiled code
run in place of an edited reference that nobody compared it with. After an edit to
allocators/cbaa.py, for example::

    .venv/bin/python -m pytest -q tests/integration/test_compiled_consensus.py   # the twin's test
    .venv/bin/python scripts/refresh_twins.py cbaa                             # only if it passed

Usage: ``refresh_twins.py [NAME ...] [--check]``. NAME: the twins to refresh (default:
all of them). ``--check`` writes nothing and exits 1 if any digest is stale, naming the
changed file and the test to run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mrtabench import twins

SOURCE_ROOT = Path(__file__).resolve().parents[1] / "src" / "mrtabench"


def _stored():
    try:
        return twins.read_stored()
    except ValueError as exc:
        return str(exc)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="refresh_twins.py", description="Record the compiled twins' references as verified; run only after "
                                             "each twin's equivalence test passes.")
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"twins to refresh (default: all): "
                                                                 f"{', '.join(twins.TWINS)}")
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if a digest is stale")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in twins.TWINS]
    if unknown:
        parser.error(f"unknown twin(s) {', '.join(unknown)}; known: {', '.join(twins.TWINS)}")
    if twins.PACKAGE_ROOT.resolve() != SOURCE_ROOT:
        print(f"refresh_twins.py: mrtabench is imported from {twins.PACKAGE_ROOT}, not from this checkout's "
              f"{SOURCE_ROOT}; run it with PYTHONPATH={SOURCE_ROOT.parent}", file=sys.stderr)
        return 2
    names = args.names or list(twins.TWINS)
    stored = _stored()
    stale = {name: problem for name in names if (problem := twins.staleness(name, stored)) is not None}
    if args.check:
        for name, problem in stale.items():
            print(f"{name}: stale: {problem}; run {twins.TWINS[name].test}, and only if it passes "
                  f"scripts/refresh_twins.py {name}")
        if not stale:
            print(f"all {len(names)} twin digests are current")
        return 1 if stale else 0
    try:
        changed = twins.refresh(names)
    except (OSError, SyntaxError, ValueError) as exc:
        print(f"refresh_twins.py: nothing written: {exc}", file=sys.stderr)
        return 1
    for name in names:
        state = f"refreshed ({stale[name]})" if name in changed else "unchanged"
        print(f"{name}: {state}; verified by {twins.TWINS[name].test}")
    print(f"wrote {twins.DIGEST_FILE} ({len(changed)} twin(s) changed). These digests record the twins as "
          f"verified: keep them only if the equivalence tests above passed on these sources.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
