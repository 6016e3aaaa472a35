"""A loss model and an allocator defined only in this file run through the whole package.

``trial`` (the CLI), a small campaign, the analysis and the conformance suite pick them
up from their own declarations, with no edit anywhere in ``mrtabench`` (docs/extending.md).
"""

import json
import math
import textwrap

import pytest

from mrtabench.allocators import ALLOCATORS, Allocator, register
from mrtabench.comms.models import LOSS_MODELS, LossModel, register_loss_model
from mrtabench.params import Param


class RangeCutoff(LossModel):
    """Delivers a copy iff the robots are within ``range_cells`` (Euclidean), else drops it;
    beyond half the range a copy is also lost with probability ``fringe``."""

    name = "t_cutoff"
    label = "Cutoff"
    example_level = "6"
    level_unit = "cells"

    def __init__(self, range_cells: float, fringe: float = 0.2):
        if not math.isfinite(range_cells) or range_cells <= 0:
            raise ValueError(f"t_cutoff range must be a positive number of cells, got {range_cells!r}")
        self.range_cells, self.fringe = float(range_cells), fringe

    @property
    def level(self):
        return self.range_cells

    @classmethod
    def from_level(cls, text):
        if not text:
            raise ValueError("t_cutoff needs a range in cells, e.g. t_cutoff:6")
        try:
            return cls(float(text))
        except ValueError as exc:
            raise ValueError(f"t_cutoff: {exc}") from None

    @classmethod
    def severity_level(cls, severity):
        return 20.0 * (1.0 - severity / 100.0)  # q = 0 -> 20 cells (the whole nominal grid)

    def deliver(self, sender, receiver, sender_cell, receiver_cell):
        distance = math.hypot(sender_cell[0] - receiver_cell[0], sender_cell[1] - receiver_cell[1])
        if distance > self.range_cells:
            return False
        return distance <= self.range_cells / 2 or self.uniform() >= self.fringe


class SpreadOut(Allocator):
    """Among the ``candidates`` nearest valid targets, take the one farthest from the
    nearest known peer (ties: lower cell)."""

    name = "t_spread"
    parameters = (Param("candidates", "int", 1, 20, doc="nearest targets considered"),)
    default_params = {"shared": {"candidates": 3}}

    def __init__(self, *, candidates: int = 3):
        self.candidates = candidates

    def plan(self, view):
        if not view.valid_targets:
            return None
        near = sorted(view.valid_targets, key=lambda c: (view.distance(view.cell, c), c))
        peers = list(view.peer_positions.values())

        def room(cell):
            return min((view.distance(cell, p) for p in peers), default=0)
        return max(near[:self.candidates], key=lambda c: (room(c), -c[0], -c[1]))


@pytest.fixture
def plugins():
    register_loss_model(RangeCutoff)
    register(SpreadOut)
    yield
    LOSS_MODELS.remove(RangeCutoff.name)
    ALLOCATORS.remove(SpreadOut.name)


def test_trial_command_runs_the_test_plugins(plugins, capsys):
    from mrtabench.cli import main
    assert main(["trial", "--algorithm", "t_spread", "--param", "candidates=2", "--comm", "t_cutoff:5",
                 "--scenario-id", "1", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["completed"] and record["comm_model"] == "t_cutoff" and record["comm_level"] == 5.0
    assert record["implementation"] == "t_spread/1" and record["params"] == "candidates=2"
    assert record["copies_dropped"] > 0
    assert main(["trial", "--algorithm", "t_spread", "--param", "candidates=0", "--scenario-id", "1"]) == 2
    assert "candidates must be an integer in [1, 20], got 0" in capsys.readouterr().err


def test_a_small_campaign_and_the_analysis_use_the_declarations(plugins, tmp_path):
    from mrtabench.analysis.frames import condition_label, condition_sort_key
    from mrtabench.analysis.run import analyse
    from mrtabench.campaigns import load_config
    from mrtabench.campaigns.runner import run_campaign
    from mrtabench.campaigns.store import load_results

    from .campaign_helpers import InProcessExecutor

    path = tmp_path / "plugins.toml"
    path.write_text(textwrap.dedent("""
        [campaign]
        name = "plugins"
        shard_size = 4
        [[scenarios]]
        targets = 8
        trials = 6
        [[algorithms]]
        name = "t_spread"
        sweep = { candidates = [1, 4] }
        [[algorithms]]
        name = "cbaa"
        [[conditions]]
        model = "ideal"
        [[conditions]]
        model = "t_cutoff"
        severity = [50, 75]
    """))
    config = load_config(str(path))
    assert [c.channel for c in config.parts[0].conditions] == ["ideal", "t_cutoff:10.0", "t_cutoff:5.0"]
    summary = run_campaign(config, tmp_path / "out", executor=InProcessExecutor(), progress=False)
    assert summary.ran_trials == 3 * 3 * 6
    records = load_results(tmp_path / "out")
    assert set(records.comm_model) == {"ideal", "t_cutoff"}
    assert set(records.implementation) == {"t_spread/1", "cbaa/3"}
    assert (records.termination != "error").all()

    conditions = [{"comm_model": m, "comm_level": lv} for m, lv in (("t_cutoff", 5.0), ("ideal", 0.0))]
    assert [condition_label(c) for c in sorted(conditions, key=condition_sort_key)] == ["ideal", "Cutoff 5.00 cells"]
    analysis = analyse(records)
    stats = analysis.stats_table()
    assert len(stats) > 0
    assert any("Cutoff" in str(v) or "t_cutoff" in str(v) for v in stats.astype(str).values.ravel())


def test_conformance_suite_runs_over_the_test_plugins(plugins):
    from mrtabench.testing import check_allocator, check_loss_model
    from mrtabench.testing import conformance as cf
    check_loss_model("t_cutoff")
    assert "t_cutoff:6" in cf._channels()  # every allocator's trials now include the new model
    check_allocator("t_spread")
