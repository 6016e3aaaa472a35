"""Complete paired blocks (docs/benchmark.md, "Statistics"): the scenario is the replicate.

Within one outcome, condition and objective view, a *block* is the set of records of
one ``scenario_id``, one per method. Only complete blocks enter the statistics; every
dropped block is reported with its reason, so that a reader can see whether a method's
failures, not its performance, shaped a comparison:

* ``missing algorithm`` -- some method has no record for the scenario (a lost shard,
  a trial that never ran);
* ``incomplete trial`` -- some method's trial did not complete (event cap, stagnation,
  error): its outcome does not measure the same mission;
* ``missing outcome`` -- the outcome is NaN for some method (e.g. an untimed run).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

DROP_REASONS: tuple[str, ...] = ("missing algorithm", "incomplete trial", "missing outcome")


@dataclass(frozen=True)
class Blocks:
    """Complete blocks of one outcome in one condition.

    Attributes:
        values: complete blocks only; index ``scenario_id`` (sorted), one column per method.
        dropped: one row per dropped block: ``scenario_id``, ``reason``, ``detail``.
        methods: the methods every complete block contains (column order of ``values``).
    """

    values: pd.DataFrame
    dropped: pd.DataFrame
    methods: tuple[str, ...]

    @property
    def n_blocks(self) -> int:
        return len(self.values)

    @property
    def n_dropped(self) -> int:
        return len(self.dropped)

    def matrix(self) -> np.ndarray:
        """Values as a float array (blocks x methods)."""
        return self.values.to_numpy(dtype=float)

    def drop_counts(self) -> dict[str, int]:
        """Dropped blocks per reason (every reason present, zero if none)."""
        counts = self.dropped["reason"].value_counts() if self.n_dropped else {}
        return {reason: int(counts.get(reason, 0)) for reason in DROP_REASONS}

    def drop_text(self) -> str:
        """``"3 missing algorithm, 1 incomplete trial"`` or ``""`` when nothing was dropped."""
        return ", ".join(f"{n} {reason}" for reason, n in self.drop_counts().items() if n)


def complete_blocks(df: pd.DataFrame, outcome: str, methods=None, key: str = "scenario_id",
                    usable: str = "usable") -> Blocks:
    """Split the records of one condition into complete blocks and dropped ones.

    Args:
        df: records of one condition and objective view, with ``method``, ``key``,
            ``usable`` and ``outcome`` columns (see :func:`frames.prepare_trials`).
        outcome: the outcome column.
        methods: methods a complete block must contain; default: every method in ``df``.
        key: the pairing column.
        usable: boolean column, False for trials that must not enter a block.

    Raises:
        ValueError: two records share ``(key, method)`` (the pairing is ambiguous) or a
            column is missing.
    """
    return condition_blocks(df, (outcome,), methods, key, usable)[outcome]


def condition_blocks(df: pd.DataFrame, outcomes, methods=None, key: str = "scenario_id",
                     usable: str = "usable") -> dict[str, Blocks]:
    """:func:`complete_blocks` of several outcomes of one condition (one pivot for all)."""
    outcomes = tuple(outcomes)
    for column in (key, "method", usable, *outcomes):
        if column not in df.columns:
            raise ValueError(f"records lack column {column!r}")
    methods = tuple(sorted(df["method"].unique())) if methods is None else tuple(methods)
    dup = df.duplicated([key, "method"], keep=False)
    if dup.any():
        first = df.loc[dup, [key, "method"]].iloc[0]
        raise ValueError(f"{int(dup.sum())} records share (scenario, method), e.g. {first[key]}/{first['method']}: "
                         "filter the records to one setting per method and condition")
    if df.empty:
        empty = Blocks(pd.DataFrame(columns=list(methods), dtype=float),
                       pd.DataFrame(columns=[key, "reason", "detail"]), methods)
        return {outcome: empty for outcome in outcomes}
    sub = df[df["method"].isin(methods)]
    scenarios = np.sort(df[key].unique())
    wide = sub.set_index([key, "method"])[[usable, *outcomes]].unstack("method")
    present = wide[usable].reindex(index=scenarios, columns=list(methods))
    missing = present.isna()
    incomplete = ~missing & ~present.eq(True)
    out = {}
    for outcome in outcomes:
        values = wide[outcome].reindex(index=scenarios, columns=list(methods))
        values = values.apply(pd.to_numeric, errors="coerce").astype(float)
        nan_value = ~missing & ~incomplete & values.isna()
        rows, taken = [], np.zeros(len(scenarios), dtype=bool)
        for reason, mask in zip(DROP_REASONS, (missing, incomplete, nan_value)):
            hit = mask.to_numpy().any(axis=1) & ~taken  # earlier reasons take precedence
            taken |= hit
            for pos in np.flatnonzero(hit):
                names = [m for m, bad in zip(methods, mask.to_numpy()[pos]) if bad]
                rows.append((scenarios[pos], reason, ",".join(names)))
        dropped = pd.DataFrame(rows, columns=[key, "reason", "detail"]).sort_values(key, ignore_index=True)
        complete = values.loc[scenarios[~taken]]
        complete.columns.name = None
        out[outcome] = Blocks(complete, dropped, methods)
    return out
