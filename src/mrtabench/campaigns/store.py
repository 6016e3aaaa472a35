"""The results directory: Parquet shard files, a manifest, and the loaders.

Layout::

    DIR/manifest.json                  config, hashes, version, per-shard status, runs
    DIR/<kind>/records/<shard>.parquet one row per trial
    DIR/<kind>/robots/<shard>.parquet  per-robot detail (async kind)
    DIR/<kind>/targets/<shard>.parquet per-target detail (async kind)

Every file is written to a temporary name, flushed to disk and renamed into place, so
a file either exists complete or not at all. A shard's detail tables are written
before its records file, and the records file is the commit mark: a shard is done
iff its records file exists. The manifest is a summary rebuilt from the files on
resume, so losing its last update (``kill -9``) loses nothing. A lock file keeps two
runs out of one directory.
"""

from __future__ import annotations

import fcntl
import json
import os
import time
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .. import __version__
from .plan import Plan
from .tasks import ShardResult

MANIFEST = "manifest.json"
FORMAT = 1
_SAVE_EVERY_S = 2.0


class CampaignMismatchError(ValueError):
    """The directory holds results of a different config or plan."""


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def atomic_write_table(path: Path, rows: list[dict]) -> None:
    """Write rows as Parquet via a temporary file and an atomic rename."""
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(pa.Table.from_pylist(rows), tmp)
    with open(tmp, "rb") as handle:
        os.fsync(handle.fileno())
    os.replace(tmp, path)


class ResultStore:
    """Writer side of a results directory, owned by one runner (holds the lock)."""

    def __init__(self, root: Path, manifest: dict, lock_fd: int):
        self.root = root
        self.manifest = manifest
        self._lock_fd = lock_fd
        self._last_save = 0.0
        self.kind_dir = root / manifest["kind"]

    # -- opening ------------------------------------------------------------------------
    @classmethod
    def open(cls, root: str | Path, plan: Plan, tables: tuple[str, ...]) -> "ResultStore":
        """Create or reopen ``root`` for ``plan``.

        Raises:
            CampaignMismatchError: the directory holds another config or plan.
            ValueError: the directory is locked by another run or is not a results directory.
        """
        root = Path(root)
        root.mkdir(parents=True, exist_ok=True)
        lock_fd = os.open(root / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(lock_fd)
            raise ValueError(f"results directory {str(root)!r} is in use by another run") from None
        try:
            manifest = cls._verified_manifest(root, plan, tables)
        except BaseException:
            os.close(lock_fd)
            raise
        os.ftruncate(lock_fd, 0)
        os.write(lock_fd, f"{os.getpid()}\n".encode())
        store = cls(root, manifest, lock_fd)
        for table in tables:
            (store.kind_dir / table).mkdir(parents=True, exist_ok=True)
        store._reconcile()
        store.save_manifest(force=True)
        return store

    @staticmethod
    def _verified_manifest(root: Path, plan: Plan, tables: tuple[str, ...]) -> dict:
        config = plan.config
        path = root / MANIFEST
        if not path.exists():
            if (root / config.kind).exists():
                raise ValueError(f"{str(root)!r} has result files but no {MANIFEST}; use a new --out directory")
            return _new_manifest(plan, tables)
        manifest = json.loads(path.read_text())
        if manifest.get("config_hash") != config.config_hash:
            raise CampaignMismatchError(
                f"{str(root)!r} holds results of campaign {manifest.get('campaign')!r} (config hash "
                f"{str(manifest.get('config_hash'))[:12]}); refusing to run campaign {config.name!r} "
                f"(config hash {config.config_hash[:12]}) into it: use a new --out directory, or rerun the "
                f"original config to resume")
        if manifest.get("plan_hash") != plan.plan_hash:
            if manifest.get("limit") != plan.limit:
                raise CampaignMismatchError(
                    f"{str(root)!r} was run with --limit {manifest.get('limit')}, not {plan.limit}: rerun with "
                    f"the same --limit to resume, or use a new --out directory")
            if manifest.get("only", []) != list(plan.only):
                raise CampaignMismatchError(
                    f"{str(root)!r} was run with --only {','.join(manifest.get('only') or []) or '(all)'}: rerun "
                    f"with the same --only to resume, or use a new --out directory")
            raise CampaignMismatchError(
                f"{str(root)!r}: the plan of campaign {config.name!r} changed since this directory was started "
                f"(same config, but allocator defaults, registered allocators or scenario files differ); "
                f"use a new --out directory")
        if manifest.get("version") != __version__:
            manifest.setdefault("warnings", []).append(
                f"{_now()}: resumed with mrtabench {__version__} (directory started with {manifest.get('version')})")
        return manifest

    def _reconcile(self) -> None:
        """Make the manifest agree with the shard files on disk (the files are the truth)."""
        for stray in self.kind_dir.glob("*/*.tmp"):
            stray.unlink()
        on_disk = {p.stem for p in (self.kind_dir / "records").glob("*.parquet")}
        for shard_id, entry in self.manifest["shards"].items():
            if shard_id in on_disk and entry["status"] != "done":
                frame = pq.read_table(self.kind_dir / "records" / f"{shard_id}.parquet").to_pandas()
                errors = frame["termination"] == "error" if "termination" in frame else pd.Series(False, frame.index)
                incomplete = (~errors & ~frame["completed"].astype(bool)) if "completed" in frame else errors & False
                crashed = frame["error"].astype(str).str.startswith("worker process crashed") if "error" in frame \
                    else errors & False
                entry.update(status="done", errors=int(errors.sum()), incomplete=int(incomplete.sum()),
                             crashed=int(crashed.sum()), finished_utc=_now())
            elif shard_id not in on_disk and entry["status"] == "done":
                entry.update(status="pending", errors=0, incomplete=0, crashed=0)

    # -- writing ------------------------------------------------------------------------
    def done_shards(self) -> set[str]:
        return {sid for sid, entry in self.manifest["shards"].items() if entry["status"] == "done"}

    def write_shard(self, result: ShardResult) -> None:
        tables = self.manifest["tables"]
        for table in tables:
            if table != "records":
                atomic_write_table(self.kind_dir / table / f"{result.shard_id}.parquet", result.tables.get(table, []))
        atomic_write_table(self.kind_dir / "records" / f"{result.shard_id}.parquet", result.tables["records"])
        self.manifest["shards"][result.shard_id].update(
            status="done", errors=result.errors, incomplete=result.incomplete, crashed=result.crashed,
            elapsed_s=round(result.elapsed_s, 3), finished_utc=_now())
        self.save_manifest()

    def start_run(self, **info) -> dict:
        run = dict(started_utc=_now(), version=__version__, status="running", **info)
        self.manifest["runs"].append(run)
        self.save_manifest(force=True)
        return run

    def summary(self) -> dict:
        shards = self.manifest["shards"].values()
        done = [s for s in shards if s["status"] == "done"]
        return dict(trials=self.manifest["n_trials"], done_trials=sum(s["n_trials"] for s in done),
                    shards=len(self.manifest["shards"]), done_shards=len(done),
                    errors=sum(s.get("errors", 0) for s in done), incomplete=sum(s.get("incomplete", 0) for s in done),
                    crashed=sum(s.get("crashed", 0) for s in done))

    def save_manifest(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_save < _SAVE_EVERY_S:
            return
        self._last_save = now
        summary = self.summary()
        self.manifest["summary"] = summary
        self.manifest["status"] = "complete" if summary["done_shards"] == summary["shards"] else "incomplete"
        atomic_write_bytes(self.root / MANIFEST, json.dumps(self.manifest, indent=1, default=str).encode())
        _fsync_dir(self.root)

    def close(self) -> None:
        self.save_manifest(force=True)
        os.close(self._lock_fd)


def _new_manifest(plan: Plan, tables: tuple[str, ...]) -> dict:
    config = plan.config
    shards = {}
    for shard in plan.shards:
        cell = shard.cell
        shards[shard.shard_id] = dict(
            cell=cell.key, part=cell.part, scenario_set=cell.scenario_set.set_id,
            algorithm=cell.setting.name, objective=cell.setting.record_objective,
            channel=cell.condition.channel, first_scenario=shard.scenario_ids[0], n_trials=len(shard.scenario_ids),
            est_cost_s=round(shard.cost_s, 3), status="pending", errors=0, incomplete=0, crashed=0)
    return dict(format=FORMAT, campaign=config.name, description=config.description, kind=config.kind,
                config=config.raw, config_source=config.source, config_hash=config.config_hash,
                plan_hash=plan.plan_hash, limit=plan.limit, only=list(plan.only), version=__version__,
                created_utc=_now(), tables=list(tables), views=plan.views(), n_trials=plan.n_trials,
                shards=shards, runs=[])


# -- loading ------------------------------------------------------------------------------
def load_manifest(root: str | Path) -> dict:
    """The manifest of a results directory (``campaign``, ``config``, ``config_hash``, ``version``, ``shards`` ...)."""
    path = Path(root) / MANIFEST
    if not path.is_file():
        raise FileNotFoundError(f"{str(root)!r} is not a results directory (no {MANIFEST})")
    return json.loads(path.read_text())


def _table_files(root: Path, table: str, kind: str | None) -> tuple[str, list[Path]]:
    manifest = load_manifest(root)
    kind = kind or manifest["kind"]
    kind_dir = root / kind
    if not kind_dir.is_dir():
        raise ValueError(f"{str(root)!r} holds no {kind!r} results (it holds {manifest['kind']!r})")
    if table not in manifest.get("tables", []) and kind == manifest["kind"]:
        raise ValueError(f"unknown table {table!r} (tables: {', '.join(manifest.get('tables', []))})")
    committed = {p.stem for p in (kind_dir / "records").glob("*.parquet")}
    files = sorted(p for p in (kind_dir / table).glob("*.parquet") if p.stem in committed)
    return kind, files


def _read(files: list[Path]) -> pd.DataFrame:
    tables = [pq.read_table(f) for f in files]
    tables = [t for t in tables if t.num_columns]
    if not tables:
        return pd.DataFrame()
    return pa.concat_tables(tables, promote_options="permissive").to_pandas()


def load_results(root: str | Path, kind: str | None = None) -> pd.DataFrame:
    """All trial records of a results directory as one DataFrame, in plan (shard) order.

    Args:
        kind: trial kind to load (default: the campaign's kind, e.g. ``"async"``;
            ``"prealloc"`` for the pre-allocation protocol).
    """
    root = Path(root)
    kind, files = _table_files(root, "records", kind)
    frame = _read(files)
    if frame.empty and kind == "async":
        from ..metrics.record import EXTRA_COLUMNS, RECORD_COLUMNS
        return pd.DataFrame(columns=list(RECORD_COLUMNS + EXTRA_COLUMNS))
    return frame


def load_table(root: str | Path, table: str, kind: str | None = None) -> pd.DataFrame:
    """A detail table (``"robots"``, ``"targets"``) of the committed shards, linked by ``trial_id``."""
    root = Path(root)
    _, files = _table_files(root, table, kind)
    return _read(files)
