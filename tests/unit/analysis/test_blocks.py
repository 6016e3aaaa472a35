"""Complete paired blocks: which scenarios are dropped, and why."""

import numpy as np
import pandas as pd
import pytest

from mrtabench.analysis.blocks import complete_blocks
from mrtabench.analysis.frames import method_labels, prepare_trials
from mrtabench.analysis.synthetic import synthetic_trials


def frame():
    rows = [dict(scenario_id=s, method=m, usable=True, s_max=float(10 * s + i))
            for s in range(6) for i, m in enumerate("abc")]
    df = pd.DataFrame(rows)
    df = df[~((df.scenario_id == 1) & (df.method == "c"))]             # missing algorithm
    df.loc[(df.scenario_id == 2) & (df.method == "b"), "usable"] = False  # incomplete trial
    df.loc[(df.scenario_id == 3) & (df.method == "a"), "s_max"] = np.nan  # missing outcome
    df.loc[(df.scenario_id == 5) & (df.method == "a"), "usable"] = False  # incomplete and missing below
    df = df[~((df.scenario_id == 5) & (df.method == "b"))]
    return df


def test_blocks_drop_each_reason_once_with_precedence():
    blocks = complete_blocks(frame(), "s_max")
    assert blocks.methods == ("a", "b", "c")
    assert list(blocks.values.index) == [0, 4]
    np.testing.assert_array_equal(blocks.matrix(), [[0, 1, 2], [40, 41, 42]])
    reasons = dict(zip(blocks.dropped.scenario_id, blocks.dropped.reason))
    assert reasons == {1: "missing algorithm", 2: "incomplete trial", 3: "missing outcome", 5: "missing algorithm"}
    assert blocks.drop_counts() == {"missing algorithm": 2, "incomplete trial": 1, "missing outcome": 1}
    assert blocks.drop_text() == "2 missing algorithm, 1 incomplete trial, 1 missing outcome"
    assert dict(zip(blocks.dropped.scenario_id, blocks.dropped.detail))[1] == "c"


def test_blocks_require_every_listed_method():
    blocks = complete_blocks(frame(), "s_max", methods=("a", "b", "c", "d"))
    assert blocks.n_blocks == 0 and blocks.n_dropped == 6


def test_duplicate_records_are_refused():
    df = pd.concat([frame(), frame().iloc[:1]])
    with pytest.raises(ValueError, match="share"):
        complete_blocks(df, "s_max")


def test_prepare_marks_unusable_and_labels_varying_params():
    df = synthetic_trials(settings=(("cbaa", "shared"), ("acbba", "shared")), n_scenarios=2, severities=(0, 5),
                          incomplete=[("cbaa", 1, 5.0)])
    df.loc[df.index[:1], "termination"] = "error"
    prepared = prepare_trials(df)
    assert prepared["usable"].sum() == len(df) - 2
    df2 = pd.concat([df, df[df.algorithm == "acbba"].assign(params="depth=5;rate=1"),
                     df[df.algorithm == "acbba"].assign(params="depth=2;rate=1")])
    labels = method_labels(df2)
    assert set(labels) == {"cbaa", "acbba[]", "acbba[depth=5;rate=1]", "acbba[depth=2;rate=1]"}
    in_parts = df2.assign(part=["core"] * len(df) + ["depth"] * (len(df2) - len(df)))
    assert set(method_labels(in_parts)) == {"cbaa", "acbba", "acbba[depth=5]", "acbba[depth=2]"}
    with pytest.raises(ValueError, match="lack"):
        prepare_trials(df.drop(columns=["scenario_id"]))
