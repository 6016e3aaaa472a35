"""The study's scenario-file header line (``# grid_size=..., num_robots=..., seed=...``)."""

import pytest

from mrtabench.campaigns import load_config
from mrtabench.scenarios import ScenarioFileError, generate_scenarios, read_scenarios_csv, write_scenarios_csv

STUDY = "# grid_size=19, num_targets=10, num_robots=4, layout=edge_even, seed=20260630\n"


def study_file(tmp_path, header=STUDY, n=3, grid=19, robots=4, seed=20260630):
    """A file as the authors write it: their header line, then the nominal layouts."""
    ours = write_scenarios_csv(generate_scenarios(grid, robots, 10, n, seed), tmp_path / "ours.csv")
    body = ours.read_text().split("\n", 1)[1]
    path = tmp_path / "study.csv"
    path.write_text(header + body)
    return path


def test_reads_the_study_file_as_it_is(tmp_path):
    loaded = read_scenarios_csv(study_file(tmp_path))
    assert loaded.scenarios == generate_scenarios(19, 4, 10, 3, 20260630).scenarios


def test_header_sets_grid_team_and_seed(tmp_path):
    header = "# grid_size=25, num_targets=10, num_robots=6, layout=edge_even, seed=11\n"
    loaded = read_scenarios_csv(study_file(tmp_path, header, grid=25, robots=6, seed=11))
    assert (loaded.grid_size, len(loaded.starts), loaded.seed) == (25, 6, 11)
    assert loaded.scenarios == generate_scenarios(25, 6, 10, 3, 11).scenarios


def test_our_files_carry_the_same_header(tmp_path):
    path = write_scenarios_csv(generate_scenarios(14, 3, 5, 2, 9), tmp_path / "s.csv")
    assert path.read_text().splitlines()[0] == "# grid_size=14, num_targets=5, num_robots=3, layout=edge_even, seed=9"
    assert read_scenarios_csv(path).scenarios == generate_scenarios(14, 3, 5, 2, 9).scenarios


@pytest.mark.parametrize("kwargs,fragment", [
    ({"grid_size": 25}, "the file says grid_size=19, but 25"),
    ({"n_robots": 6}, "the file says num_robots=4, but 6"),
    ({"seed": 1}, "the file says seed=20260630, but 1"),
])
def test_a_contradicting_argument_is_refused(tmp_path, kwargs, fragment):
    with pytest.raises(ScenarioFileError, match=fragment):
        read_scenarios_csv(study_file(tmp_path), **kwargs)


@pytest.mark.parametrize("header,fragment", [
    ("# grid_size=19, layout=spiral\n", "layout 'spiral' is not supported"),
    ("# grid_size=nineteen\n", "grid_size must be an integer"),
    ("# grid_size=19, colour=red\n", "unknown key 'colour'"),
    ("# grid_size 19\n", "expected key=value"),
    ("# num_targets=9\n", "10 targets, but the header line says num_targets=9"),
])
def test_bad_header_lines_are_named(tmp_path, header, fragment):
    with pytest.raises(ScenarioFileError, match=fragment):
        read_scenarios_csv(study_file(tmp_path, header))


def test_campaign_takes_the_team_from_the_header(tmp_path):
    header = "# grid_size=25, num_targets=10, num_robots=6, layout=edge_even, seed=11\n"
    study_file(tmp_path, header, grid=25, robots=6, seed=11)
    path = tmp_path / "f.toml"
    path.write_text('[campaign]\nname = "f"\n[[scenarios]]\nfile = "study.csv"\n'
                    '[[algorithms]]\nname = "cbaa"\n[[conditions]]\nmodel = "ideal"\n')
    source = load_config(path).parts[0].scenarios[0]
    assert (source.grid_size, source.n_robots, source.seed, source.trials) == (25, 6, 11, 3)
    assert source.load().scenarios == generate_scenarios(25, 6, 10, 3, 11).scenarios
