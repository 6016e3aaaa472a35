"""The prealloc campaign kind through the runner: counts, serial enforcement, records."""


from mrtabench.campaigns import build_plan, load_config
from mrtabench.campaigns.store import load_results
from mrtabench.cli import main

CONFIG = """
[campaign]
name = "prealloc_small"
kind = "prealloc"
shard_size = 4

[[scenarios]]
grid = 19
robots = 4
targets = 5
trials = 3

[[algorithms]]
name = "dmchba"
[[algorithms]]
name = "hipc"
objectives = ["minmax"]

[[conditions]]
model = "ideal"
[[conditions]]
model = "bernoulli"
severity = [25]
"""


def test_shipped_prealloc_plan_has_6000_trials():
    """750 per setting: the six of docs/benchmark.md, "Synchronous pre-allocation" plus
    DGA-MinMax with re-broadcast and PI-MinMax with our merge rules (named options)."""
    plan = build_plan(load_config("prealloc"))
    assert plan.n_trials == 6000
    pi_params = {c.setting.params_text for c in plan.cells if c.setting.name == "pi"}
    assert pi_params == {"answer_rejected=False;deferred_rescoring=False;depth=2",
                         "answer_rejected=True;deferred_rescoring=True;depth=2"}


def test_small_prealloc_campaign_runs_serially(tmp_path, capsys):
    config = tmp_path / "prealloc_small.toml"
    config.write_text(CONFIG)
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--workers", "2"]) == 2
    assert "runs serially" in capsys.readouterr().err
    assert main(["run", str(config), "--out", str(out)]) == 0
    df = load_results(out, kind="prealloc")
    assert len(df) == 2 * 2 * 3
    assert set(df["treatment"]) == {"ideal", "bernoulli:0.25"}
    assert (df.loc[df.algorithm == "dmchba", "messages_sent"] == 0).all()
    assert df["stable"].all() and (df["termination"] == "stable").all()
    assert (df["j_sum"] >= df["j_max"]).all()
