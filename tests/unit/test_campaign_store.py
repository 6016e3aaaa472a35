"""Result store: lock, reconciliation with files on disk, atomic files, loaders."""

import json

import pytest

from mrtabench.campaigns import build_plan, parse_config
from mrtabench.campaigns.runner import run_campaign
from mrtabench.campaigns.store import (MANIFEST, CampaignMismatchError, ResultStore, load_manifest,
                                       load_results, load_table)
from mrtabench.campaigns.worker import run_shard

DATA = {
    "campaign": {"name": "s", "shard_size": 2},
    "scenarios": [{"grid": 14, "robots": 3, "targets": 5, "trials": 4}],
    "algorithms": [{"name": "cbaa"}],
    "conditions": [{"model": "ideal"}],
}
TABLES = ("records", "robots", "targets")


class Serial:
    def __init__(self):
        self.ran = []

    def run(self, tasks, on_result):
        for task in tasks:
            self.ran.append(task.shard_id)
            on_result(run_shard(task))


def config(**campaign):
    return parse_config(dict(DATA, campaign=dict(DATA["campaign"], **campaign)), "s.toml")


def test_second_runner_is_locked_out(tmp_path):
    plan = build_plan(config())
    store = ResultStore.open(tmp_path, plan, TABLES)
    try:
        with pytest.raises(ValueError, match="in use by another run"):
            ResultStore.open(tmp_path, plan, TABLES)
    finally:
        store.close()
    ResultStore.open(tmp_path, plan, TABLES).close()  # released on close


def test_files_are_the_truth_on_resume(tmp_path):
    run_campaign(config(), tmp_path, executor=Serial(), progress=False)
    reference = load_results(tmp_path)
    records = tmp_path / "async" / "records"
    (records / "c00000-0001.parquet").unlink()        # a lost shard
    (records / "stray.parquet.tmp").write_bytes(b"partial")
    manifest = json.loads((tmp_path / MANIFEST).read_text())
    manifest["shards"]["c00000-0000"]["status"] = "pending"   # a manifest update lost by kill -9
    (tmp_path / MANIFEST).write_text(json.dumps(manifest))
    executor = Serial()
    summary = run_campaign(config(), tmp_path, executor=executor, progress=False)
    assert executor.ran == ["c00000-0001"] and summary.complete
    assert not list(records.glob("*.tmp"))
    assert load_results(tmp_path).equals(reference)
    assert all(s["status"] == "done" for s in load_manifest(tmp_path)["shards"].values())


def test_detail_tables_only_for_committed_shards(tmp_path):
    run_campaign(config(), tmp_path, executor=Serial(), progress=False)
    (tmp_path / "async" / "records" / "c00000-0000.parquet").unlink()  # killed before the commit mark
    robots = load_table(tmp_path, "robots")
    assert set(robots.trial_id) == set(load_results(tmp_path).trial_id)
    assert len(robots) == 2 * 3
    with pytest.raises(ValueError, match="unknown table"):
        load_table(tmp_path, "rounds")
    with pytest.raises(ValueError, match="no 'prealloc' results"):
        load_results(tmp_path, kind="prealloc")


def test_changed_plan_with_same_config_is_refused(tmp_path):
    run_campaign(config(), tmp_path, executor=Serial(), progress=False)
    with pytest.raises(CampaignMismatchError, match="--only"):
        run_campaign(config(), tmp_path, executor=Serial(), progress=False, only=["cbaa"])
    with pytest.raises(CampaignMismatchError, match="refusing"):
        run_campaign(config(shard_size=3), tmp_path, executor=Serial(), progress=False)


def test_orphan_files_without_manifest_are_refused(tmp_path):
    (tmp_path / "async" / "records").mkdir(parents=True)
    with pytest.raises(ValueError, match="no manifest.json"):
        ResultStore.open(tmp_path, build_plan(config()), TABLES)


def test_loading_a_non_results_directory(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a results directory"):
        load_results(tmp_path)


def test_empty_store_loads_with_record_columns(tmp_path):
    ResultStore.open(tmp_path, build_plan(config()), TABLES).close()
    frame = load_results(tmp_path)
    assert frame.empty and "trial_id" in frame.columns and "s_max" in frame.columns


class InterruptAfterOne(Serial):
    def run(self, tasks, on_result):
        for task in tasks:
            on_result(run_shard(task))
            raise KeyboardInterrupt


def test_interrupt_keeps_finished_shards_and_resumes(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        run_campaign(config(), tmp_path, executor=InterruptAfterOne(), progress=False)
    manifest = load_manifest(tmp_path)
    assert manifest["status"] == "incomplete" and manifest["runs"][-1]["status"] == "interrupted"
    assert manifest["summary"]["done_shards"] == 1
    executor = Serial()
    assert run_campaign(config(), tmp_path, executor=executor, progress=False).complete
    assert len(executor.ran) == 1 and len(load_results(tmp_path)) == 4
