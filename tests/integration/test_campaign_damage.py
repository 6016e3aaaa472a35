"""Damaged results directories are found, named and repaired."""

import json
import os
import shutil

import pytest

from mrtabench.analysis.load import load_campaigns
from mrtabench.campaigns import load_config
from mrtabench.campaigns.integrity import DamagedResultsError
from mrtabench.campaigns.runner import run_campaign
from mrtabench.campaigns.status import directory_status
from mrtabench.campaigns.store import load_manifest, load_results, load_table

from .campaign_helpers import InProcessExecutor, assert_same_records

CONFIG = """[campaign]
name = "damage"
shard_size = 2
[[scenarios]]
grid = 10
robots = 2
targets = 4
trials = 4
[[algorithms]]
name = "cbaa"
[[conditions]]
model = "ideal"
[[conditions]]
model = "bernoulli"
severity = [25]
"""
TABLES = ("records", "robots", "targets")


def truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def empty(path):
    path.write_bytes(b"")


def garbage(path):
    size = path.stat().st_size
    path.write_bytes(bytes((i * 37 + 11) % 256 for i in range(size)))  # same size, not Parquet


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    base = tmp_path_factory.mktemp("damage")
    (base / "damage.toml").write_text(CONFIG)
    config = load_config(base / "damage.toml")
    out = base / "reference"
    assert run_campaign(config, out, progress=False, executor=InProcessExecutor()).complete
    return config, out


def _run(config, out):
    log = []
    summary = run_campaign(config, out, progress=False, executor=InProcessExecutor(seed=1), log=log.append)
    return summary, log


def _shard_file(out, table, index):
    return sorted((out / "async" / table).glob("*.parquet"))[index]


@pytest.mark.parametrize("damage", [truncate, empty, garbage], ids=["truncated", "zero-byte", "garbage"])
def test_status_reports_and_run_repairs_each_table(reference, tmp_path, damage):
    config, ref = reference
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    damaged = [_shard_file(out, table, i) for i, table in enumerate(TABLES)]  # one table in each of 3 shards
    for path in damaged:
        damage(path)

    status = directory_status(out)
    assert sorted(p for p, _ in status.damaged) == sorted(damaged)
    assert status.state() == "damaged" and status.done_shards == status.shards - 3
    assert any("to repair" in line for line in status.lines())
    with pytest.raises(DamagedResultsError, match="damaged results file .*parquet"):
        load_campaigns([out])

    summary, log = _run(config, out)
    assert summary.complete and summary.ran_shards == 3
    assert len(log) == 3 and all("moved to" in line for line in log)
    assert sorted(p.name for p in (out / "damaged").rglob("*.parquet")) == \
        sorted(f"{p.stem}.parquet" for p in damaged for _ in TABLES)  # every file of a damaged shard kept
    assert directory_status(out).complete
    assert_same_records(load_results(out), load_results(ref))
    for table in ("robots", "targets"):
        a, b = load_table(out, table), load_table(ref, table)
        assert_same_records(a.sort_values(list(a.columns[:3])), b.sort_values(list(b.columns[:3])))


def test_a_detail_file_replaced_by_another_valid_file_is_caught_by_its_checksum(reference, tmp_path):
    _, ref = reference
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    first, second = _shard_file(out, "robots", 0), _shard_file(out, "robots", 1)
    shutil.copyfile(second, first)  # well-formed Parquet, wrong shard
    problems = dict(directory_status(out).damaged)
    assert list(problems) == [first] and ("checksum" in problems[first] or "bytes" in problems[first])


def test_truncated_manifest_is_named_and_rebuilt_by_run(reference, tmp_path):
    config, ref = reference
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    truncate(out / "manifest.json")
    for reader in (load_manifest, directory_status, lambda d: load_campaigns([d])):
        with pytest.raises(DamagedResultsError, match=r"manifest\.json is damaged.*mrtabench run"):
            reader(out)
    summary, log = _run(config, out)
    assert summary.complete and summary.ran_shards == 0  # the shard files were adopted, not rerun
    assert any("rebuilt" in line for line in log)
    assert directory_status(out).complete
    assert_same_records(load_results(out), load_results(ref))


def test_rebuild_refuses_shards_of_another_config(reference, tmp_path):
    config, ref = reference
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    (out / "manifest.json").write_text("{")
    other = load_config(_write(tmp_path, CONFIG.replace('model = "bernoulli"\nseverity = [25]',
                                                        'model = "bernoulli"\nseverity = [50]')))
    with pytest.raises(ValueError, match="another config"):
        _run(other, out)


def _write(tmp_path, text):
    path = tmp_path / "other.toml"
    path.write_text(text)
    return path


def test_status_after_a_crash_counts_the_disk_and_flags_the_dead_run(reference, tmp_path):
    _, ref = reference
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    manifest = json.loads((out / "manifest.json").read_text())
    n_shards = len(manifest["shards"])
    last = sorted(manifest["shards"])[-1]
    manifest["shards"][last].update(status="pending", errors=0)  # committed after the last manifest save
    manifest["shards"][last].pop("files")
    manifest["runs"][-1]["status"] = "running"  # the run was killed
    (out / "manifest.json").write_text(json.dumps(manifest))
    status = directory_status(out)
    assert status.done_shards == n_shards and status.owner_pid is None
    assert status.state() == "complete"
    assert "process is gone" in status.lines()[2]

    import fcntl
    fd = os.open(out / ".lock", os.O_RDWR | os.O_CREAT)
    try:  # a live owner holds the lock
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.ftruncate(fd, 0)
        os.write(fd, b"4242\n")
        status = directory_status(out)
        assert status.owner_pid == 4242 and status.state().startswith("running")
        assert "process is gone" not in status.lines()[2]
    finally:
        os.close(fd)
