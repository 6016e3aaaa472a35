"""CBAA completion releases (docs/allocators_consensus.md, "CBAA") and their named opt-out."""

import pytest

from mrtabench.allocators.cbaa import CbaaDelta

from ._consensus_helpers import make, view

A, B = (3, 3), (10, 10)


def claimed_pair(**params):
    """Robot 0 holds A; robot 1 knows it (it received robot 0's claim)."""
    r0, r1 = make("cbaa", 0, **params), make("cbaa", 1, **params)
    assert r0.plan(view(0, (3, 5), [A, B])) == A
    for message in r0.flush(view(0, (3, 5), [A, B])):
        r1.receive(message, view(1, (12, 12), [A, B]))
    assert r1.winner[A] == 0
    return r0, r1


def test_completer_releases_its_entry_in_the_flush_after_its_visit():
    r0, _ = claimed_pair()
    bid = r0.bid[A]
    r0.on_target_removed(A, True, view(0, A, [B]))
    out = r0.flush(view(0, A, [B]))
    assert CbaaDelta(0, A, 0, bid, True) in out


def test_a_robot_that_learned_the_completion_releases_after_its_next_call():
    _, r1 = claimed_pair()
    after = view(1, (12, 12), [B])
    r1.on_target_removed(A, False, after)
    assert not [m for m in r1.flush(after) if m.cell == A]      # not before its next call
    r1.plan(after)
    releases = [m for m in r1.flush(after) if m.cell == A]
    assert releases == [CbaaDelta(1, A, 0, 5.0 - 2, True)]   # robot 0's entry: winner 0, bid 5 - d1


def test_a_peer_that_missed_the_report_learns_the_cell_is_free():
    r0, r1 = claimed_pair()
    r0.on_target_removed(A, True, view(0, A, [B]))
    for message in r0.flush(view(0, A, [B])):
        r1.receive(message, view(1, (12, 12), [A, B]))   # A still active at robot 1
    assert A not in r1.winner


def test_no_entry_no_release():
    r0 = make("cbaa", 0)
    r0.plan(view(0, (3, 5), [A, B]))
    r0.flush(view(0, (3, 5), [A, B]))
    r0.on_target_removed(B, False, view(0, (3, 5), [A]))
    r0.plan(view(0, (3, 5), [A]))
    assert not [m for m in r0.flush(view(0, (3, 5), [A])) if m.cell == B]


def test_option_off_drops_the_entry_silently():
    r0, r1 = claimed_pair(completion_releases=False)
    r0.on_target_removed(A, True, view(0, A, [B]))
    assert not [m for m in r0.flush(view(0, A, [B])) if m.cell == A]
    r1.on_target_removed(A, False, view(1, (12, 12), [B]))
    r1.plan(view(1, (12, 12), [B]))
    assert not [m for m in r1.flush(view(1, (12, 12), [B])) if m.cell == A]


def test_option_must_be_boolean():
    with pytest.raises(ValueError, match="completion_releases"):
        make("cbaa", 0, completion_releases="yes")


def test_a_relayed_release_is_still_sent_when_the_report_follows():
    """The completer's release reaches robot 1 before the state report: robot 1 clears the entry
    and queues the relay; the report (the target leaves robot 1's active set) must not unsend it."""
    r0, r1 = claimed_pair()
    r0.on_target_removed(A, True, view(0, A, [B]))
    for message in r0.flush(view(0, A, [B])):
        r1.receive(message, view(1, (12, 12), [A, B]))
    r1.on_target_removed(A, False, view(1, (12, 12), [B]))
    relays = [m for m in r1.flush(view(1, (12, 12), [B])) if m.cell == A]
    assert len(relays) == 1 and relays[0].release and relays[0].winner == 0


def test_option_off_drops_a_queued_relay_too():
    r0, r1 = claimed_pair(completion_releases=False)
    r1.receive(CbaaDelta(0, A, 0, r1.bid[A], True), view(1, (12, 12), [A, B]))   # a release, relayed
    r1.on_target_removed(A, False, view(1, (12, 12), [B]))
    assert not [m for m in r1.flush(view(1, (12, 12), [B])) if m.cell == A]
