"""Integrity of a results directory: file digests, shard verification, quarantine.

Every shard file's size and SHA-256 are recorded in the manifest when the shard is
committed, so a file that was later truncated, emptied or overwritten (a full disk, a
bad copy, a stray editor) is found by comparing, not by hoping the Parquet reader
trips over it. A shard with a damaged file is moved aside whole, into
``DIR/damaged/<utc>/``, so nothing is deleted and the run that finds it redoes it.
Directories written before digests existed are checked by reading each file.
"""

from __future__ import annotations

import hashlib
import json
import os
from datetime import datetime, timezone
from pathlib import Path

import pyarrow.parquet as pq

MANIFEST = "manifest.json"
DAMAGED_DIR = "damaged"


class DamagedResultsError(ValueError):
    """A results file is damaged; the message names it and says how to recover."""


def file_digest(path: Path) -> dict:
    """``{"bytes": size, "sha256": hex}`` of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            h.update(block)
    return {"bytes": path.stat().st_size, "sha256": h.hexdigest()}


def file_problem(path: Path, digest: dict | None) -> str | None:
    """Why ``path`` does not match its recorded digest (``None`` if it does).

    Without a recorded digest the file is read as Parquet, which catches truncated,
    empty and garbage files but not a well-formed replacement.
    """
    if not path.is_file():
        return "missing"
    size = path.stat().st_size
    if digest is not None:
        if size != digest["bytes"]:
            return f"{size} bytes, {digest['bytes']} when written"
        if file_digest(path)["sha256"] != digest["sha256"]:
            return "contents changed since written (checksum differs)"
        return None
    try:
        pq.read_table(path)
    except Exception as exc:  # any reader failure means the file is unusable
        return f"unreadable Parquet ({type(exc).__name__}: {str(exc).splitlines()[0][:120]})"
    return None


def shard_problems(kind_dir: Path, shard_id: str, entry: dict, tables) -> dict[str, str]:
    """``{table: problem}`` for the files of a committed shard that fail their check."""
    digests = entry.get("files", {})
    out = {}
    for table in tables:
        problem = file_problem(kind_dir / table / f"{shard_id}.parquet", digests.get(table))
        if problem is not None:
            out[table] = problem
    return out


def move_aside(root: Path, files: list[Path], stamp: str | None = None) -> Path:
    """Move ``files`` (inside ``root``) to ``root/damaged/<stamp>/`` keeping their relative paths."""
    stamp = stamp or datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    target = root / DAMAGED_DIR / stamp
    for path in files:
        if path.exists():
            dest = target / path.relative_to(root)
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(path, dest)
    return target


def read_manifest(root: Path) -> dict:
    """The parsed manifest of ``root``.

    Raises:
        FileNotFoundError: no manifest (not a results directory).
        DamagedResultsError: the manifest exists but is not a complete JSON document.
    """
    path = Path(root) / MANIFEST
    if Path(root).exists() and not Path(root).is_dir():
        raise FileNotFoundError(f"{str(root)!r} is a file, not a results directory")
    if not path.is_file():
        raise FileNotFoundError(f"{str(root)!r} is not a results directory (no {MANIFEST})")
    text = path.read_text(errors="replace")
    try:
        manifest = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DamagedResultsError(
            f"{path} is damaged ({len(text.encode())} bytes, not valid JSON: {exc.msg} at char {exc.pos}); "
            f"the shard files are intact: rerun 'mrtabench run CONFIG --out {root}' with the config the "
            f"directory was started with, which rebuilds the manifest from them") from None
    if not isinstance(manifest, dict) or not {"kind", "shards", "campaign"} <= set(manifest):
        raise DamagedResultsError(f"{path} is not a results manifest (missing kind/shards/campaign); "
                                  f"rerun 'mrtabench run CONFIG --out {root}' to rebuild it")
    return manifest
