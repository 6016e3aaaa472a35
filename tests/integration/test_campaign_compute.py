"""Campaign configs can select compute-aware timing per part."""

from mrtabench.campaigns.store import load_results
from mrtabench.cli import main

CONFIG = """
[campaign]
name = "compute_small"
shard_size = 3

[[scenarios]]
targets = 6
trials = 3

[[algorithms]]
name = "cbaa"

[[conditions]]
model = "ideal"

[[parts]]
name = "off"

[[parts]]
name = "modeled"
compute = "modeled:0.5,0.01"
"""


def test_part_level_compute_mode_is_applied_and_recorded(tmp_path):
    config = tmp_path / "compute_small.toml"
    config.write_text(CONFIG)
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    df = load_results(out)
    by_part = {part: frame.sort_values("scenario_id") for part, frame in df.groupby("part")}
    assert set(by_part["off"]["compute_mode"]) == {"off"}
    assert set(by_part["modeled"]["compute_mode"]) == {"modeled:0.5,0.01"}
    assert (by_part["modeled"]["compute_delay_s"] > 0).all()
    assert (by_part["modeled"]["mission_time_s"].to_numpy() > by_part["off"]["mission_time_s"].to_numpy()).all()


def test_bad_compute_text_is_a_config_error(tmp_path, capsys):
    config = tmp_path / "bad.toml"
    config.write_text(CONFIG.replace("modeled:0.5,0.01", "modelled:0.5"))
    assert main(["plan", str(config)]) == 2
    err = capsys.readouterr().err
    assert "parts[1].compute" in err and "modelled" in err
