"""DGA complete-plan frames: a plan is adopted only when all its fragments arrived."""

import numpy as np
import pytest

from mrtabench.allocators import ALLOCATORS, resolve_setting
from mrtabench.prealloc import PreallocSpec, run_prealloc
from mrtabench.prealloc.adapters import PlanFrameAdapter
from mrtabench.prealloc.frames import FrameAssembler, fragment
from mrtabench.prealloc.protocol import _views, non_binding
from mrtabench.scenarios import generate_scenarios

pytestmark = pytest.mark.skipif("dga" not in ALLOCATORS, reason="DGA not registered")


def _plan():
    from mrtabench.allocators.dga.plans import TeamPlan
    return TeamPlan(((0, ((1, 1), (2, 2), (3, 3))), (1, ((5, 5),)), (2, ()), (3, ((9, 9), (8, 8)))))


def test_fragments_reassemble_only_when_complete():
    plan = _plan()
    parts = fragment(2, 7, plan, fragment_entries=2)
    assert len(parts) == 3 and all(p.count == 3 for p in parts)
    asm = FrameAssembler()
    assert asm.add(parts[0]) is None and asm.add(parts[2]) is None
    rebuilt = asm.add(parts[1])
    assert rebuilt.routes == plan.routes and rebuilt.source == 2 and rebuilt.solution_id == 7
    assert asm.add(parts[0]) is None  # an assembled version is not offered twice


def test_newer_version_discards_partial_older_frame():
    plan = _plan()
    asm = FrameAssembler()
    old = fragment(1, 1, plan, 2)
    new = fragment(1, 2, plan, 2)
    asm.add(old[0])
    asm.add(new[0])
    assert asm.add(old[1]) is None and asm.add(old[2]) is None  # stale fragments ignored
    asm.add(new[1])
    assert asm.add(new[2]) is not None


def _two_dga_robots():
    scenario = generate_scenarios(19, 2, 8, 1, 99).by_id(0)
    setting = non_binding(resolve_setting("dga", "minmax"), scenario.n_targets)
    adapters = []
    for rid in range(2):
        allocator = setting.build()
        allocator.setup(rid, 2, "minmax", np.random.Generator(np.random.PCG64(rid + 10)))
        adapters.append(PlanFrameAdapter(allocator, rid, 2))
    return scenario, adapters


def test_fragment_loss_prevents_adoption():
    scenario, (a, b) = _two_dga_robots()
    views = _views(scenario, 1)
    a.update(views[0])
    b.update(views[1])
    # make b's plan worse than a's so that a's complete frame would be adopted
    from mrtabench.allocators.dga.plans import TeamPlan
    worst = TeamPlan(((0, ()), (1, tuple(sorted(scenario.targets)))), fitness=1e9)
    b.allocator.best = worst
    before = b.allocator.export_plan()
    frame = fragment(0, 1, a.allocator.export_plan(), 3)
    assert len(frame) >= 2
    for part in frame[:-1]:  # the last fragment is lost
        b.incoming(part, views[1])
    assert b.allocator.export_plan() is before
    b.incoming(frame[-1], views[1])  # now complete: validated, fitness recomputed, adopted
    adopted = b.allocator.export_plan()
    assert adopted is not before and adopted.routes == a.allocator.export_plan().routes
    assert adopted.fitness < before.fitness


def test_dga_prealloc_trial_runs_under_loss():
    scenario = generate_scenarios(19, 4, 10, 1, 20260630).by_id(0)
    record = run_prealloc(PreallocSpec(scenario, resolve_setting("dga", "minsum"), "bernoulli:0.25"))
    assert record["error"] == ""
    assert record["messages_delivered"] + record["messages_dropped"] == 3 * record["messages_sent"]
    assert record["objective"] == "minsum"


def test_adapters_follow_declared_capabilities_not_names():
    from mrtabench.allocators import Allocator, resolve_setting
    from mrtabench.prealloc.adapters import FullAssignmentAdapter, NativeAdapter, adapter_for

    class Exchanger(Allocator):
        name = "t_exchanger"

        def export_plan(self):
            return None

        def offer_plan(self, plan, view):
            return False

    assert adapter_for(resolve_setting("dga").build()) is PlanFrameAdapter
    assert adapter_for(resolve_setting("dmchba").build()) is FullAssignmentAdapter
    assert adapter_for(resolve_setting("cbaa").build()) is NativeAdapter
    assert adapter_for(Exchanger()) is PlanFrameAdapter
