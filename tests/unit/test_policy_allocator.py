"""PolicyAllocator: the observation encoder, policies and the allocator in real trials."""


import numpy as np
import pytest

from mrtabench.allocators import make_view, resolve_setting
from mrtabench.allocators.policy import LearnedMessage, PolicyAllocator
from mrtabench.allocators.policy.observation import ObservationEncoder, ObservationLayout, encode_reference
from mrtabench.allocators.policy.policies import RandomPolicy, SlotPolicy, load_policy, random_choice_reference
from mrtabench.comms.encoding import encoded_size
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial
from mrtabench.testing import check_allocator

from tests.policy_fixtures import greedy, outcome, policy_registered  # noqa: F401


def view(**changes):
    fields = dict(robot_id=0, n_robots=3, grid_size=11, time_s=2.0, cell=(0, 0), heading=1, start_cell=(0, 0),
                  active_targets=((2, 3), (5, 5)), quarantined=(), valid_targets=((2, 3), (5, 5)),
                  peer_positions={1: (4, 4)})
    fields.update(changes)
    return make_view(**fields)


def test_following_greedy_nearest_reproduces_its_records_bit_for_bit(greedy):
    for channel in ("ideal", "bernoulli:0.25", "gilbert_elliott:0.4"):
        for scenario in nominal_scenarios(4).scenarios:
            expected = run_trial(TrialSpec(scenario, resolve_setting("greedy_nearest"), channel)).record
            setting = resolve_setting("policy", policy="follow", protocol="greedy_nearest")
            got = run_trial(TrialSpec(scenario, setting, channel)).record
            assert got["error"] == "" and outcome(got) == outcome(expected)
            assert got["params"] == "message_size=0;policy=follow;protocol=greedy_nearest"


def test_policy_allocator_passes_conformance():
    check_allocator("policy")


def test_encoder_layout_and_mask():
    layout = ObservationLayout(3, 3, message_size=2, suggestion=True)
    encoder = ObservationEncoder(3, 2, True)
    # a target removed (peer report) before the robot's first view still owns its slot
    encoder.note_removed((1, 0), False, view(active_targets=((2, 3), (5, 5))))
    obs, mask = encoder.encode(view(quarantined=((5, 5),), valid_targets=((2, 3),)), suggestion=2)
    assert encoder.mission == ((1, 0), (2, 3), (5, 5)) and obs.shape == (layout.size,)
    assert mask.tolist() == [1, 0, 1, 0]  # wait, (1,0) gone, (2,3) valid, (5,5) quarantined
    targets = layout.targets(obs)
    assert targets[1].tolist() == pytest.approx([1, 1, 0.2, 0.3, 5 / 20])
    assert targets[2][:2].tolist() == [0, 1] and targets[0].tolist() == [0] * 5
    assert layout.peers(obs)[0].tolist() == pytest.approx([1, 0.4, 0.4, 8 / 20, 0.0])
    assert layout.summary(obs)[0] == pytest.approx(1 / 3)
    assert layout.suggested(obs).tolist() == [0, 0, 1, 0]
    encoder.note_payload(np.array([1.0, -0.5]))
    encoder.note_payload(np.array([0.0, 0.5]))
    later, _ = encoder.encode(view(time_s=32.0))
    assert layout.payload(later).tolist() == pytest.approx([0.5, 0.0])
    assert layout.peers(later)[0][4] == pytest.approx(0.5)  # peer unchanged for 30 s of 60
    again, _ = encoder.encode(view(time_s=32.0))
    assert np.array_equal(later, again)  # encoding does not change the encoder
    encoder.commit(32.0)
    assert layout.payload(encoder.encode(view(time_s=33.0))[0]).tolist() == [0, 0]


def _trials_checking_the_encoder(monkeypatch, settings, scenarios, channels):
    """Run every trial with each encoding also done by ``encode_reference``; count the
    decisions whose arrays differ from it in bytes, dtype or shape."""
    fast = ObservationEncoder.encode_noted
    seen, differing = [], []

    def checked(encoder, view, suggestion=None):
        got = fast(encoder, view, suggestion)
        expected = encode_reference(encoder, view, suggestion)
        seen.append(view.time_s)
        if any(a.dtype != b.dtype or a.shape != b.shape or a.tobytes() != b.tobytes()
               for a, b in zip(got, expected)):
            differing.append((view.robot_id, view.time_s))
        return got

    monkeypatch.setattr(ObservationEncoder, "encode_noted", checked)
    for setting in settings:
        for channel in channels:
            for scenario in scenarios:
                assert run_trial(TrialSpec(scenario, setting, channel)).record["error"] == ""
    return seen, differing


def test_encoder_fast_path_equals_the_reference_on_real_decisions(monkeypatch):
    """Static missions under three channels, learned messages (payload) and a companion
    (suggestion one-hot): every decision's observation and mask are the reference's."""
    settings = [resolve_setting("policy", policy="random"),
                resolve_setting("policy", policy="random", message_size=2),
                resolve_setting("policy", policy="follow", protocol="cbaa")]
    seen, differing = _trials_checking_the_encoder(
        monkeypatch, settings, nominal_scenarios(3).scenarios, ("ideal", "bernoulli:0.25", "gilbert_elliott:0.4"))
    assert len(seen) > 1000 and differing == []


def test_encoder_fast_path_equals_the_reference_on_dynamic_maps_and_mixed_teams(monkeypatch):
    """Released targets (a growing layout for ``random``, which declares no slot count),
    speed factors, capability tags and a map's path distances."""
    from mrtabench.maps.generators import random_obstacles
    from mrtabench.scenarios import generate_map_scenarios
    from mrtabench.scenarios.dynamic import apply_dynamics
    dynamic = apply_dynamics(nominal_scenarios(3), "initial:3,poisson:0.2", "1,1.5,1,0.5", "split:0.5").scenarios
    mapped = generate_map_scenarios(random_obstacles(15, 15, 0.2, 3), 3, 6, 3, 11).scenarios
    settings = [resolve_setting("policy", policy="random"),
                resolve_setting("policy", policy="follow", protocol="cbaa")]
    seen, differing = _trials_checking_the_encoder(monkeypatch, settings, dynamic + mapped,
                                                   ("ideal", "bernoulli:0.25"))
    assert len(seen) > 500 and differing == []


def test_random_policy_draws_what_the_reference_draws():
    """Same actions and the same generator state after every draw, on masks of every kind
    (wait only, one target, all targets, dict observations with either mask key)."""
    masks = np.random.Generator(np.random.PCG64(7)).integers(0, 2, size=(3000, 12)).astype(np.int8)
    masks[:, 0] = 1
    masks[:200, 1:] = 0
    masks[200:400, 1:] = 1
    policy = RandomPolicy().seeded(np.random.Generator(np.random.PCG64(3)))
    reference_rng = np.random.Generator(np.random.PCG64(3))
    for i, mask in enumerate(masks):
        obs = {"observation": np.zeros(3, np.float32), "target_mask" if i % 3 else "action_mask": mask[:4 + i % 9]}
        assert policy(obs) == random_choice_reference(obs, reference_rng)
        assert policy.rng.bit_generator.state == reference_rng.bit_generator.state


def test_learned_messages_travel_through_the_bus_and_the_loss_model():
    scenario = nominal_scenarios(1).scenarios[0]
    setting = resolve_setting("policy", policy="random", message_size=3)
    ideal = run_trial(TrialSpec(scenario, setting, "ideal")).record
    assert ideal["completed"] and ideal["m_alloc"] == ideal["alloc_calls"]
    assert ideal["bytes_alloc"] == ideal["m_alloc"] * encoded_size(LearnedMessage(0, None, (0.0, 0.0, 0.0)))
    lossy = run_trial(TrialSpec(scenario, setting, "bernoulli:0.5")).record
    assert lossy["copies_dropped"] > 0 and lossy["m_alloc"] > 0
    plain = run_trial(TrialSpec(scenario, resolve_setting("policy"), "ideal")).record
    assert plain["m_alloc"] == 0


def test_slot_policy_saves_loads_and_picks_a_valid_target(tmp_path):
    layout = ObservationLayout(4, 10)
    params = np.zeros(SlotPolicy.n_params(0))
    params[0] = -5.0  # prefer near targets
    params[-1] = -10.0  # never wait
    path = tmp_path / "p.npz"
    SlotPolicy(layout, params).save(path)
    policy = load_policy(str(path))
    assert policy.layout == layout and np.array_equal(policy.params, params)
    setting = resolve_setting("policy", policy=str(path))
    record = run_trial(TrialSpec(nominal_scenarios(1).scenarios[0], setting, "bernoulli:0.25")).record
    assert record["error"] == "" and record["completed"]
    with pytest.raises(ValueError, match="parameters"):
        SlotPolicy(layout, np.zeros(3))


@pytest.mark.parametrize("params, message", [
    (dict(message_size=-1), "message_size"),
    (dict(message_size=65), "message_size"),
    (dict(protocol="policy"), "itself"),
    (dict(protocol="nosuch"), "unknown allocator"),
    (dict(policy="nosuch"), "unknown policy"),
    (dict(policy="missing.npz"), "does not exist"),
    (dict(policy="math:pi"), "not callable"),
])
def test_validate_params_names_the_problem(params, message):
    with pytest.raises(ValueError, match=message):
        PolicyAllocator.validate_params(params)


def test_a_policy_choosing_a_masked_action_is_an_error_record():
    setting = resolve_setting("policy", policy="tests.unit.test_policy_allocator:always_first_target")
    record = run_trial(TrialSpec(nominal_scenarios(1).scenarios[0], setting, "ideal")).record
    assert record["termination"] == "error" and "mask forbids" in record["error"]


def always_first_target(obs):
    return 1
