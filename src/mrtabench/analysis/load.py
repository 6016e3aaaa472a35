"""Read results directories through the campaign store (the analysis' only I/O).

The store is imported lazily so that the analysis package works, and is tested, on
DataFrames alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd


@dataclass(frozen=True)
class CampaignData:
    """Records of one or more results directories, concatenated."""

    trials: pd.DataFrame
    prealloc: pd.DataFrame
    manifests: tuple[dict, ...]


def _store():
    try:
        from ..campaigns import store
    except ImportError as exc:  # the runner is not installed in this build
        raise ValueError(f"the campaign store is not available ({exc})") from None
    return store


def _optional(store, loader, *args, **kwargs) -> pd.DataFrame:
    try:
        frame = loader(*args, **kwargs)
    except store.DamagedResultsError:
        raise
    except (FileNotFoundError, KeyError, ValueError, LookupError):
        return pd.DataFrame()
    return frame if frame is not None else pd.DataFrame()


def load_campaigns(directories) -> CampaignData:
    """Load trial records, pre-allocation records and manifests of every directory.

    Raises:
        FileNotFoundError: a directory does not exist.
        ValueError: a directory holds neither trial nor pre-allocation records, or a
            results file is damaged (``DamagedResultsError``, naming the file).
    """
    store = _store()
    trials, prealloc, manifests = [], [], []
    for directory in map(Path, directories):
        if not directory.is_dir():
            raise FileNotFoundError(f"results directory {directory} does not exist")
        manifest = dict(store.load_manifest(directory))
        if manifest.get("kind") == "prealloc":
            tr, pre = pd.DataFrame(), _optional(store, store.load_results, directory)
        else:
            tr, pre = (_optional(store, store.load_results, directory),
                       _optional(store, store.load_results, directory, kind="prealloc"))
        if tr.empty and pre.empty:
            raise ValueError(f"{directory} holds no trial or pre-allocation records yet "
                             f"('mrtabench status {directory}' shows its progress)")
        from ..reference.campaign import attach_references
        tr, pre = attach_references(directory, tr, pre)  # opt_j_max/opt_j_sum and ratios, if stored
        manifest.setdefault("source", str(directory))
        trials.append(tr)
        prealloc.append(pre)
        manifests.append(manifest)
    cat = lambda frames: pd.concat([f for f in frames if not f.empty], ignore_index=True) \
        if any(not f.empty for f in frames) else pd.DataFrame()  # noqa: E731
    return CampaignData(cat(trials), cat(prealloc), tuple(manifests))
