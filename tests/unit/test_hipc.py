"""HIPC (Johnson et al. 2016): team greedy, prediction checking, plan consensus."""

from mrtabench.allocators.hipc import HipcRecord, greedy_team_assignment
from mrtabench.allocators.routes import NO_WINNER

from ._consensus_helpers import make, view

TARGETS = [(1, 0), (9, 0), (5, 5), (15, 15), (18, 0), (10, 5)]


def test_greedy_ties_go_to_lower_robot_then_smaller_cell():
    plans = greedy_team_assignment({0: (0, 0), 1: (4, 0)}, [(2, 0)], 2)
    assert plans == {0: [(2, 0)], 1: []}
    plans = greedy_team_assignment({0: (5, 5)}, [(4, 5), (5, 4), (5, 6), (6, 5)], 1)
    assert plans == {0: [(4, 5)]}


def test_greedy_chains_from_route_ends_and_respects_depth_per_robot():
    ends = {0: (0, 0), 1: (18, 0)}
    cells = [(1, 0), (2, 0), (3, 0), (17, 0)]
    assert greedy_team_assignment(ends, cells, 2) == {0: [(1, 0), (2, 0)], 1: [(17, 0), (3, 0)]}
    assert greedy_team_assignment(ends, cells, 1) == {0: [(1, 0)], 1: [(17, 0)]}


def test_greedy_skips_pairs_beaten_by_known_claims():
    claims = {(1, 0): (1, 4.5)}   # robot 1 claims (1, 0) with a bid robot 0's 4.0 cannot beat
    plans = greedy_team_assignment({0: (0, 0), 1: (5, 0)}, [(1, 0), (6, 0)], 2, claims)
    assert plans == {0: [], 1: [(6, 0), (1, 0)]}
    assert greedy_team_assignment({0: (0, 0), 1: (5, 0)}, [(1, 0), (6, 0)], 2) == {
        0: [(1, 0)], 1: [(6, 0)]}


def test_plan_keeps_own_part_and_predicts_peers():
    a = make("hipc", 0, depth=2)
    v = view(0, (0, 0), TARGETS, peers={1: (10, 0)})
    assert a.plan(v) == (1, 0)
    assert a.path == [(1, 0), (5, 5)]
    assert [a.table.get(c).bid for c in a.path] == [4.0, -4.0]    # 5 - appended distance
    assert a.tracker._predicted == {1: (9, 0)}
    out = a.flush(v)
    assert [(m.cell, m.order, m.bundle) for m in out] == [((1, 0), 0, ((1, 0), (5, 5))),
                                                       ((5, 5), 1, ((1, 0), (5, 5)))]
    assert not a.flush(v)


def test_cells_won_by_robots_outside_the_team_are_skipped():
    a = make("hipc", 0, n_robots=4, depth=2)
    v = view(0, (0, 0), TARGETS, peers={1: (10, 0)}, n_robots=4)
    a.receive(HipcRecord(3, (1, 0), 3, -30.0, 1, 0, ((1, 0),)), v)   # robot 3: position unknown
    a.plan(v)
    assert (1, 0) not in a.path


def test_peer_excluded_after_three_mispredictions_and_readmitted_on_a_match():
    a = make("hipc", 0, depth=2)
    v = view(0, (0, 0), TARGETS, peers={1: (10, 0)})
    a.plan(v)
    a.flush(v)
    assert a.tracker._predicted[1] == (9, 0)
    for stamp, cell in enumerate([(15, 15), (18, 0), (10, 5)], start=1):
        a.receive(HipcRecord(1, cell, 1, -10.0, stamp, 0, (cell,)), v)
    assert a.tracker.bad[1] == 3 and not a.tracker.predictable(1)
    assert 1 not in a.neighbourhood(v)
    a.plan(v)
    # planning alone: it now takes (9, 0), which it used to leave to robot 1 ...
    assert a.path == [(1, 0), (9, 0)]
    assert (10, 5) not in a.path            # ... and respects robot 1's claim as it is
    # predictions are still made for the excluded peer (from a greedy over everyone known)
    assert a.tracker._predicted[1] == (9, 0)
    a.receive(HipcRecord(1, (9, 0), 1, 4.0, 9, 0, ((9, 0),)), v)
    assert a.tracker.bad[1] == 2 and a.tracker.predictable(1)
    assert 1 in a.neighbourhood(v)
    assert a.path == [(1, 0)]               # robot 1's stronger claim took (9, 0)


def test_same_bundle_is_checked_once_and_matches_decrement():
    a = make("hipc", 0, depth=2)
    v = view(0, (0, 0), TARGETS, peers={1: (10, 0)})
    a.plan(v)
    a.receive(HipcRecord(1, (18, 0), 1, -3.0, 1, 0, ((18, 0), (10, 5))), v)
    a.receive(HipcRecord(1, (10, 5), 1, -3.0, 2, 1, ((18, 0), (10, 5))), v)
    assert a.tracker.bad[1] == 1
    a.receive(HipcRecord(1, (9, 0), 1, 4.0, 3, 0, ((9, 0),)), v)
    assert a.tracker.bad[1] == 0


def test_outbid_claim_releases_suffix_and_clears_goal():
    a = make("hipc", 0, depth=2)
    v = view(0, (0, 0), TARGETS, peers={1: (10, 0)})
    a.plan(v)
    a.flush(v)
    assert a.receive(HipcRecord(1, (5, 5), 1, 1.0, 1, 0, ((5, 5),)), v) is False
    assert a.path == [(1, 0)]
    assert a.receive(HipcRecord(1, (1, 0), 1, 4.5, 2, 0, ((1, 0),)), v) is True
    assert a.path == []
    assert a.table.get((5, 5)).winner == NO_WINNER


def test_weaker_or_stale_claims_are_rejected_equal_bid_goes_to_lower_id():
    a = make("hipc", 1, depth=1)
    v = view(1, (0, 0), TARGETS, peers={0: (18, 18)})
    a.plan(v)
    assert a.path == [(1, 0)]
    a.receive(HipcRecord(2, (1, 0), 2, 4.0, 1, 0, ((1, 0),)), v)
    assert a.path == [(1, 0)]                     # equal bid, 1 < 2 keeps it
    assert a.receive(HipcRecord(0, (1, 0), 0, 4.0, 1, 0, ((1, 0),)), v) is True   # equal, 0 < 1 wins


def test_empty_bundle_sends_removal_records_for_pending_releases():
    a = make("hipc", 0, depth=2)
    v = view(0, (0, 0), TARGETS, peers={1: (10, 0)})
    a.plan(v)
    a.flush(v)
    claim_stamps = {c: a.table.get(c).stamp for c in a.path}
    assert a.on_collision_event(v) is True
    out = a.flush(v)
    assert {m.cell for m in out} == {(1, 0), (5, 5)}
    assert all(m.is_release and m.bundle == () for m in out)
    assert all(m.timestamp > claim_stamps[m.cell] for m in out)   # the release's own stamp
    b = make("hipc", 1, depth=2)
    w = view(1, (10, 0), TARGETS, peers={0: (0, 0)})
    for m in [HipcRecord(0, (1, 0), 0, 4.0, 1, 0, ((1, 0), (5, 5))), *out]:
        b.receive(m, w)
    assert b.table.get((1, 0)).winner == NO_WINNER


def test_recover_plans_alone_until_predictions_match():
    a = make("hipc", 0, depth=2)
    v = view(0, (0, 0), TARGETS, peers={1: (10, 0)})
    a.plan(v)
    a.recover(v)
    assert not a.tracker.predictable(1)
    a.plan(v)
    assert a.path == [(1, 0), (9, 0)]


def test_objective_selects_default_depth():
    from mrtabench.allocators import resolve_setting
    assert resolve_setting("hipc", "minsum").param_dict["depth"] == 8
    assert resolve_setting("hipc", "minmax").param_dict["depth"] == 2
    assert resolve_setting("hipc", "minsum", depth=12).param_dict["depth"] == 12


def test_idle_replan_shortcut_is_exact():
    """Whole trials with and without the unchanged-inputs shortcut give identical records."""
    from mrtabench.allocators import ALLOCATORS, resolve_setting
    from mrtabench.allocators.hipc import HIPC
    from mrtabench.scenarios import nominal_scenarios
    from mrtabench.sim.engine import TrialSpec, run_trial

    class HipcAlwaysReplan(HIPC):
        name = "hipc_always_replan"

        def plan(self, view):
            self._plan_key = None
            return super().plan(view)

    ALLOCATORS.add(HipcAlwaysReplan.name, HipcAlwaysReplan)
    try:
        for scenario in nominal_scenarios(500).scenarios[40:44]:
            for objective, channel in (("minsum", "ideal"), ("minmax", "bernoulli:0.5")):
                fast = run_trial(TrialSpec(scenario, resolve_setting("hipc", objective), channel)).record
                slow = run_trial(TrialSpec(scenario, resolve_setting(HipcAlwaysReplan.name, objective),
                                           channel)).record
                for key in ("s_max", "s_sum", "m_alloc", "alloc_calls", "events", "duplicate_visits",
                            "mission_time_s", "stall_recoveries", "copies_delivered"):
                    assert fast[key] == slow[key], (key, scenario.scenario_id, objective, channel)
    finally:
        ALLOCATORS.remove(HipcAlwaysReplan.name)
