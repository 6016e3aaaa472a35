"""The learning environments: PettingZoo and Gymnasium conformance, equivalence, determinism."""

import hashlib
import warnings

import numpy as np
import pytest

pettingzoo = pytest.importorskip("pettingzoo")
gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

from mrtabench.allocators import resolve_setting  # noqa: E402
from mrtabench.allocators.policy.policies import RandomPolicy, follow_suggestion  # noqa: E402
from mrtabench.envs import GYM_ID, gym_env, parallel_env  # noqa: E402
from mrtabench.scenarios import nominal_scenarios  # noqa: E402
from mrtabench.sim.engine import TrialSpec, run_trial  # noqa: E402

from tests.policy_fixtures import greedy, outcome, policy_registered  # noqa: F401,E402


@pytest.mark.parametrize("options", [dict(channel="bernoulli:0.25"), dict(message_size=3, channel="rayleigh:-50")])
def test_pettingzoo_api_and_seed_tests_pass(options):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # PettingZoo reports convention breaks as warnings
        parallel_api_test(parallel_env(n_scenarios=5, **options), num_cycles=400)
        parallel_seed_test(lambda: parallel_env(n_scenarios=5, **options), num_cycles=200)


@pytest.mark.parametrize("options", [dict(channel="gilbert_elliott:0.3"), dict(message_size=2)])
def test_gymnasium_env_checker_passes(options):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym_env(n_scenarios=5, **options))
    made = gymnasium.make(GYM_ID, n_scenarios=3, **options)
    made.reset(seed=1)
    assert made.unwrapped.options.n_scenarios == 3


def test_non_acting_agents_may_only_wait_and_see_their_last_observation():
    env = parallel_env(n_scenarios=3)
    obs, infos = env.reset(seed=3)
    acting = env.acting
    assert [a for a in env.agents if infos[a]["acting"]] == [acting]
    for agent in env.agents:
        if agent != acting:
            assert obs[agent]["action_mask"].tolist() == [1] + [0] * 10
    assert obs[acting]["action_mask"][1:].sum() == 10
    first = obs[acting]["observation"]
    while env.acting == acting:  # until another robot decides
        obs, rewards, *_ = env.step({agent: 1 for agent in env.agents})  # only the acting agent's counts
        first = obs[acting]["observation"] if env.acting == acting else first
    assert np.array_equal(obs[acting]["observation"], first)
    assert obs[acting]["action_mask"].tolist() == [1] + [0] * 10
    assert len(set(rewards.values())) == 1  # a team reward


def _play(env, policy, scenario_id):
    obs, _ = env.reset(options={"scenario_id": scenario_id})
    while env.agents:
        acting = env.acting
        obs, *_ = env.step({acting: policy(obs[acting])})
    return env.record()


def test_following_greedy_nearest_through_the_env_reproduces_its_records(greedy):
    for channel in ("ideal", "bernoulli:0.3"):
        env = parallel_env(protocol="greedy_nearest", channel=channel, n_scenarios=4)
        for scenario in nominal_scenarios(4).scenarios:
            expected = run_trial(TrialSpec(scenario, resolve_setting("greedy_nearest"), channel)).record
            assert outcome(_play(env, follow_suggestion, scenario.scenario_id)) == outcome(expected)
    single = gym_env(protocol="greedy_nearest", n_scenarios=4)
    obs, _ = single.reset(options={"scenario_id": 2})
    done = False
    while not done:
        obs, _, terminated, truncated, _ = single.step(follow_suggestion(obs))
        done = terminated or truncated
    expected = run_trial(TrialSpec(nominal_scenarios(4).scenarios[2], resolve_setting("greedy_nearest"),
                                   "ideal")).record
    assert outcome(single.record()) == outcome(expected)


def trajectory_hash(seed: int, channel: str = "bernoulli:0.25", episodes: int = 2) -> str:
    env = parallel_env(channel=channel, n_scenarios=50, message_size=1)
    policy = RandomPolicy().seeded(np.random.Generator(np.random.PCG64(seed)))
    digest = hashlib.sha256()
    obs, _ = env.reset(seed=seed)
    for _ in range(episodes):
        while env.agents:
            acting = env.acting
            target = policy(obs[acting])
            obs, rewards, terms, truncs, infos = env.step({acting: {"target": target, "message": [target / 10]}})
            digest.update(acting.encode())
            for agent in sorted(obs):
                digest.update(obs[agent]["observation"].tobytes())
                digest.update(repr((rewards[agent], terms[agent], truncs[agent], infos[agent])).encode())
        obs, _ = env.reset()
    return digest.hexdigest()


def test_same_seed_same_trajectory_hash():
    first = trajectory_hash(5)
    np.random.seed(123)  # global state must not matter
    assert trajectory_hash(5) == first
    assert trajectory_hash(6) != first


def test_rewards_telescope_to_the_objective():
    for reward in ("minmax", "minsum"):
        env = parallel_env(reward=reward, n_scenarios=3)
        obs, _ = env.reset(options={"scenario_id": 1})
        total = 0.0
        while env.agents:
            acting = env.acting
            mask = obs[acting]["action_mask"]
            obs, rewards, *_ = env.step({acting: int(np.flatnonzero(mask[1:])[0]) + 1})
            total += rewards[acting]
        record = env.record()
        assert record["completed"]
        assert total == -(record["s_max"] if reward == "minmax" else record["s_sum"])


def test_truncation_at_the_event_cap_and_the_incomplete_penalty():
    env = parallel_env(n_scenarios=2, max_events=60, incomplete_penalty=7.0)
    obs, _ = env.reset(seed=0)
    total, truncs = 0.0, {}
    while env.agents:
        acting = env.acting
        obs, rewards, terms, truncs, infos = env.step({acting: 0})  # always wait
        total += rewards[acting]
    assert all(truncs.values()) and not any(terms.values())
    assert infos[acting]["termination"] == "event_cap"
    assert total == -7.0 * 10


def test_bad_options_and_masked_actions_are_clear_errors():
    with pytest.raises(ValueError, match="reward"):
        parallel_env(reward="makespan")
    with pytest.raises(ValueError, match="unknown"):
        gym_env(channel="carrier_pigeon")
    env = gym_env(n_scenarios=2, invalid_action="raise")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="masked out"):
        env.step(99)
    lenient = gym_env(n_scenarios=2)
    lenient.reset(seed=0)
    *_, info = lenient.step(99)
    assert info["invalid_actions"] == 1


def test_dynamic_and_capability_missions_keep_one_observation_size(greedy):
    """Released targets fill the next slots (the first view holds only the initial ones and the
    serviceable ones); the observation keeps its size, and following greedy_nearest still gives
    that allocator's records, in the environment and through PolicyAllocator in a trial."""
    from mrtabench.scenarios.dynamic import apply_dynamics
    scenarios = apply_dynamics(nominal_scenarios(3), "initial:3,poisson:0.2", None, "split:0.5").scenarios
    assert all(max(s.release_s) > 0 for s in scenarios)
    env = parallel_env(protocol="greedy_nearest", scenarios=scenarios, channel="bernoulli:0.25")
    size = env.observation_space(env.possible_agents[0])["observation"].shape

    def checked_follow(obs):
        assert obs["observation"].shape == size and len(obs["action_mask"]) == 11
        return follow_suggestion(obs)

    for scenario in scenarios:
        expected = run_trial(TrialSpec(scenario, resolve_setting("greedy_nearest"), "bernoulli:0.25")).record
        assert outcome(_play(env, checked_follow, scenario.scenario_id)) == outcome(expected)
        setting = resolve_setting("policy", policy="follow", protocol="greedy_nearest")
        got = run_trial(TrialSpec(scenario, setting, "bernoulli:0.25")).record
        assert got["error"] == "" and outcome(got) == outcome(expected)


def test_the_action_space_samples_a_mask_as_gymnasiums_discrete():
    """``MaskedDiscrete.sample(mask)`` skips ``Generator.choice``: the same actions, types
    and generator state as Gymnasium's ``Discrete`` for every mask (all-zero included)."""
    from gymnasium.spaces import Discrete
    ours = parallel_env().action_space("robot_0")
    theirs = Discrete(ours.n)
    ours.seed(11)
    theirs.seed(11)
    rng = np.random.default_rng(5)
    for _ in range(3000):
        mask = (rng.random(ours.n) < rng.random()).astype(np.int8)
        a, b = ours.sample(mask), theirs.sample(mask)
        assert a == b and type(a) is type(b)
    assert ours.sample() == theirs.sample()  # no mask: Gymnasium's own draw
    assert ours.np_random.bit_generator.state == theirs.np_random.bit_generator.state
    with pytest.raises(AssertionError):
        ours.sample(np.full(ours.n, 2, np.int8))  # a mask Gymnasium refuses, refused the same way
