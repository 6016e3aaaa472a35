"""Golden records: every pinned trial reproduces bit for bit (see mrtabench.golden)."""

from pathlib import Path

import pytest

from mrtabench.golden import case_key, compute_golden, differences, golden_cases, read_goldens

GOLDEN_PATH = Path(__file__).with_name("golden_records.json")
GOLDENS = read_goldens(GOLDEN_PATH)
CASES = list(golden_cases())


def test_golden_file_covers_every_case():
    assert sorted(GOLDENS) == sorted(case_key(*c) for c in CASES)


@pytest.mark.parametrize("case", CASES, ids=[case_key(*c) for c in CASES])
def test_golden_record(case):
    stored = GOLDENS[case_key(*case)]
    now = compute_golden(*case)
    diff = differences(stored, now)
    assert not diff, "golden record moved (regenerate with scripts/regen_goldens.py only if intended): " + "; ".join(diff[:8])
    assert now == stored


def test_goldens_are_not_trivial():
    records = [case["record"] for case in GOLDENS.values()]
    assert all(r["termination"] != "error" for r in records)
    assert sum(r["completed"] for r in records) >= len(records) - 2
    assert len({r["s_sum"] for r in records}) > 10
