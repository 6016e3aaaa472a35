"""Depth selection on synthetic records with known answers.

The rule: docs/benchmark.md, "Objectives and planning depth".
"""

import pandas as pd

from mrtabench.campaigns.tuning import select_depth, selection_overrides

CONDITIONS = ("ideal", "bernoulli:0.25")


def records(algorithm, objective, views, table, n_scen=4, incomplete=()):
    """table: {B: (s_max, s_sum) per condition as a function of scenario id}."""
    rows = []
    for depth, fn in table.items():
        for channel in CONDITIONS:
            for sid in range(n_scen):
                s_max, s_sum = fn(sid, channel)
                done = (depth, channel, sid) not in incomplete
                rows.append(dict(algorithm=algorithm, objective=objective, views=views, channel=channel,
                                 params=f"depth={depth}", scenario_set="g19_n4_m10", scenario_id=sid,
                                 termination="all_visited" if done else "event_cap", s_max=s_max, s_sum=s_sum))
    return rows


def test_minimum_mean_is_selected_per_objective():
    table = {2: lambda i, c: (10 + i, 40), 3: lambda i, c: (9 + i, 45), 5: lambda i, c: (12, 35 + (c == "ideal"))}
    df = pd.DataFrame(records("acbba", "shared", "minmax,minsum", table))
    sel = select_depth(df)
    best = {row.objective: row.depth for row in sel[sel.selected].itertuples()}
    assert best == {"minmax": 3, "minsum": 5}
    score = sel[(sel.objective == "minsum") & (sel.depth == 5)].score.item()
    assert abs(score - 35.5) < 1e-12
    assert selection_overrides(sel) == {"acbba": {"minmax": {"depth": 3}, "minsum": {"depth": 5}}}


def test_ties_go_to_the_smaller_depth():
    table = {8: lambda i, c: (10, 40), 2: lambda i, c: (10, 40), 5: lambda i, c: (10 + 1e-12, 40)}
    sel = select_depth(pd.DataFrame(records("pi", "minmax", "minmax", table)))
    assert sel[sel.selected].depth.tolist() == [2]
    assert set(sel.objective) == {"minmax"}


def test_views_keep_objective_specific_records_apart():
    rows = records("pi", "minmax", "minmax", {2: lambda i, c: (10, 99), 3: lambda i, c: (11, 1)})
    rows += records("pi", "minsum", "minsum", {2: lambda i, c: (1, 50), 3: lambda i, c: (1, 60)})
    sel = select_depth(pd.DataFrame(rows))
    best = {row.objective: row.depth for row in sel[sel.selected].itertuples()}
    assert best == {"minmax": 2, "minsum": 2}


def test_only_complete_blocks_are_scored():
    # scenario 0 is incomplete for B=3 under Bernoulli: it is dropped for every B
    table = {2: lambda i, c: (10 if i else 1000, 0), 3: lambda i, c: (11, 0)}
    sel = select_depth(pd.DataFrame(records("hipc", "minmax", "minmax", table,
                                            incomplete={(3, "bernoulli:0.25", 0)})))
    assert sel.n_blocks.unique().tolist() == [3]
    assert sel[sel.selected].depth.tolist() == [2]


def test_part_filter_scores_only_that_part():
    tuned = records("pi", "minmax", "minmax", {2: lambda i, c: (10, 0), 3: lambda i, c: (12, 0)})
    other = records("pi", "minmax", "minmax", {3: lambda i, c: (1, 0)})
    frame = pd.DataFrame([dict(r, part="depth") for r in tuned] + [dict(r, part="core") for r in other])
    assert select_depth(frame, part="depth").query("selected").depth.tolist() == [2]
    assert select_depth(frame).query("selected").depth.tolist() == [3]
