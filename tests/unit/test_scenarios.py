import random

import pytest

from mrtabench.scenarios import (ScenarioFileError, edge_even_starts, generate_scenarios, nominal_scenarios,
                                 read_scenarios_csv, write_scenarios_csv)


def test_nominal_starts():
    assert edge_even_starts(19, 4) == ((0, 0), (0, 6), (0, 12), (0, 18))
    assert edge_even_starts(19, 1) == ((0, 9),)
    assert edge_even_starts(14, 3) == ((0, 0), (0, 6), (0, 13))  # round(6.5) == 6 (banker's rounding)


@pytest.mark.parametrize("g,n", [(19, 0), (5, 6), (1, 1)])
def test_edge_even_rejects_bad_team(g, n):
    with pytest.raises(ValueError):
        edge_even_starts(g, n)


def test_exact_reproduction_rule_rederived():
    # Independent re-derivation of the rule (docs/benchmark.md, "Scenarios"): y-major order,
    # starts skipped, one stream.
    g, seed = 19, 20260630
    starts = {(0, round(i * (g - 1) / 3)) for i in range(4)}
    eligible = []
    for y in range(g):
        for x in range(g):
            if (x, y) not in starts:
                eligible.append((x, y))
    rng = random.Random(seed)
    expected = [tuple(rng.sample(eligible, 10)) for _ in range(500)]
    got = [s.targets for s in nominal_scenarios(500).scenarios]
    assert got == expected
    assert [s.scenario_id for s in nominal_scenarios(500).scenarios] == list(range(500))


def test_trial_seeds_are_stable_and_distinct():
    a = generate_scenarios(19, 4, 10, 50, 20260630)
    seeds = [s.seed for s in a.scenarios]
    assert len(set(seeds)) == 50
    # a larger set shares the prefix: the same id means the same layout and seed
    b = generate_scenarios(19, 4, 10, 80, 20260630)
    assert [s for s in b.scenarios[:50]] == list(a.scenarios)


def test_csv_round_trip(tmp_path):
    original = generate_scenarios(19, 4, 10, 7, 11)
    path = write_scenarios_csv(original, tmp_path / "s.csv")
    loaded = read_scenarios_csv(path, 19, 4, 11)
    assert loaded.scenarios == original.scenarios


@pytest.mark.parametrize("row,fragment", [
    ("0,1,1,1,1", "duplicate target"),
    ("0,1,1,19,3", "outside"),
    ("0,0,6,3,3", "start cell"),
    ("0,1,a,3,3", "non-integer"),
    ("0,1,1,3", "x,y pairs"),
])
def test_csv_validation_names_the_row(tmp_path, row, fragment):
    path = tmp_path / "bad.csv"
    path.write_text("trial_id,target1_x,target1_y,target2_x,target2_y\n5,2,2,3,3\n" + row + "\n")
    with pytest.raises(ScenarioFileError, match=fragment) as info:
        read_scenarios_csv(path)
    assert "row 3" in str(info.value)


def test_csv_duplicate_trial_id_and_missing_file(tmp_path):
    path = tmp_path / "dup.csv"
    path.write_text("trial_id,target1_x,target1_y\n1,2,2\n1,3,3\n")
    with pytest.raises(ScenarioFileError, match="duplicate trial_id 1"):
        read_scenarios_csv(path)
    with pytest.raises(ScenarioFileError, match="does not exist"):
        read_scenarios_csv(tmp_path / "nope.csv")
