"""Regenerate the golden records (tests/regression/golden_records.json).

Run only for a change that is meant to alter behaviour, and commit the result on its
own with a message that says what moved; the summary printed here is that message's
raw material.

    .venv/bin/python scripts/regen_goldens.py
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

from mrtabench.golden import differences, read_goldens, write_goldens

PATH = Path(__file__).resolve().parents[1] / "tests" / "regression" / "golden_records.json"


def main() -> int:
    old = read_goldens(PATH) if PATH.exists() else {}
    new = write_goldens(PATH)
    moved = Counter()
    changed = 0
    for key, case in new.items():
        if key not in old:
            continue
        diff = differences(old[key], case)
        if diff:
            changed += 1
            for line in diff:
                moved[line.split(":", 1)[0]] += 1
    print(f"wrote {len(new)} golden cases to {PATH} ({changed} changed, "
          f"{len(set(new) - set(old))} new, {len(set(old) - set(new))} removed)")
    for column, count in moved.most_common():
        print(f"  {column}: {count} cases")
    return 0


if __name__ == "__main__":
    sys.exit(main())
