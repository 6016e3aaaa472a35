"""Campaign runner end to end: SIGKILL + resume, dask backend, order independence."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mrtabench.campaigns import load_config
from mrtabench.campaigns.runner import run_campaign
from mrtabench.campaigns.store import load_manifest, load_results, load_table

from .campaign_helpers import InProcessExecutor, assert_same_records, sorted_records, write_config

TRIALS, SHARD = 50, 5           # 4 conditions x 50 = 200 cbaa simulations, 40 shards
N_SHARDS = 4 * TRIALS // SHARD
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    base = tmp_path_factory.mktemp("campaign")
    config_path = write_config(base / "itest.toml", trials=TRIALS, shard_size=SHARD)
    reference = base / "reference"
    summary = run_campaign(load_config(config_path), reference, workers=1, progress=False)
    assert summary.complete and summary.ran_trials == 4 * TRIALS
    return config_path, reference


def _cli(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return [sys.executable, "-m", "mrtabench.cli", *map(str, args)], env


def _committed(out):
    return len(list((out / "async" / "records").glob("*.parquet"))) if (out / "async" / "records").exists() else 0


def test_sigkill_then_resume_equals_uninterrupted_run(campaign, tmp_path):
    config_path, reference = campaign
    out = tmp_path / "killed"
    cmd, env = _cli("run", config_path, "--out", out, "--workers", 2, "--no-progress")
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while _committed(out) < 4 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    committed = _committed(out)
    assert 0 < committed < N_SHARDS, f"kill came too late or too early ({committed} shards committed)"
    assert load_manifest(out)["status"] == "incomplete"

    resumed = subprocess.run(_cli("run", config_path, "--out", out, "--workers", 2, "--no-progress")[0],
                             env=env, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    manifest = load_manifest(out)
    assert manifest["status"] == "complete"
    assert manifest["runs"][-1]["shards_run"] == N_SHARDS - committed  # only the missing shards ran
    assert not list(out.glob("async/*/*.tmp"))

    records = load_results(out)
    assert records["trial_id"].is_unique and len(records) == 4 * TRIALS
    assert_same_records(records, load_results(reference))
    for table in ("robots", "targets"):
        a, b = load_table(out, table), load_table(reference, table)
        key = ["trial_id", "robot" if table == "robots" else "target"]
        assert a.sort_values(key).reset_index(drop=True).equals(b.sort_values(key).reset_index(drop=True))


def test_dask_local_cluster_gives_identical_records(campaign, tmp_path):
    pytest.importorskip("distributed")
    config_path, reference = campaign
    out = tmp_path / "dask"
    summary = run_campaign(load_config(config_path), out, workers=2, backend="dask", progress=False)
    assert summary.complete and summary.errors == 0
    assert_same_records(load_results(out), load_results(reference))


def test_shuffled_execution_order_gives_identical_records(campaign, tmp_path):
    config_path, reference = campaign
    out = tmp_path / "shuffled"
    run_campaign(load_config(config_path), out, executor=InProcessExecutor(seed=11), progress=False)
    assert_same_records(load_results(out), load_results(reference))


def test_records_are_paired_and_complete(campaign):
    _, reference = campaign
    records = load_results(reference)
    assert set(records.columns) >= {"campaign", "trial_id", "scenario_id", "scenario_set", "views", "run_objective"}
    per_scenario = records.groupby("scenario_id")["seed"].nunique()
    assert (per_scenario == 1).all()  # one simulator seed per scenario id across conditions
    assert sorted(records["channel"].unique()) == ["bernoulli:0.25", "gilbert_elliott:0.3", "ideal",
                                                   "rayleigh:-46.04"]
    assert (records.termination != "error").all()
    manifest = load_manifest(reference)
    assert manifest["config_hash"] == load_config(campaign[0]).config_hash
    assert {"campaign", "config", "config_hash", "version", "shards", "views"} <= set(manifest)
    assert all(s["status"] == "done" for s in manifest["shards"].values())
    json.dumps(manifest)


def test_rerun_of_complete_directory_runs_nothing(campaign, tmp_path):
    config_path, reference = campaign
    summary = run_campaign(load_config(config_path), reference, workers=1, progress=False)
    assert summary.ran_trials == 0 and summary.complete
    assert len(sorted_records(load_results(reference))) == 4 * TRIALS
