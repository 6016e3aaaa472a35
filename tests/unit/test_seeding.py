"""The trial's streams made in bulk (:mod:`mrtabench.sim.seeding`) are NumPy's spawned children."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import trial_streams
from mrtabench.sim.seeding import spawned_generators, spawned_generators_reference

SEEDS = [0, 1, 7, 490763307, 2**31, 2**32 - 1, 2**32, 2**40 + 5, 2**63 - 1, 2**64 + 3, 2**130 + 99]


def _seeds():
    rng = np.random.default_rng(20261217)
    return SEEDS + [int(v) for v in rng.integers(0, 2**63, 40)] + [s.seed for s in nominal_scenarios(20).scenarios]


def test_the_streams_have_numpys_states_and_draws():
    for seed in _seeds():
        fast, reference = spawned_generators(seed, 9), spawned_generators_reference(seed, 9)
        for a, b in zip(fast, reference):
            assert a.bit_generator.state == b.bit_generator.state, seed
        assert [g.random(3).tolist() for g in fast] == [g.random(3).tolist() for g in reference]


def test_a_child_reports_spawns_and_pickles_as_numpys_child():
    fast, reference = spawned_generators(490763307, 5), spawned_generators_reference(490763307, 5)
    for a, b in zip(fast, reference):
        fa, fb = a.bit_generator.seed_seq, b.bit_generator.seed_seq
        assert (fa.entropy, fa.spawn_key, fa.pool_size) == (fb.entropy, fb.spawn_key, fb.pool_size)
        assert list(fa.pool) == list(fb.pool)  # from the real sequence, made on demand
        assert np.array_equal(fa.generate_state(6), fb.generate_state(6))
        first, second = a.spawn(2), a.spawn(1)  # grandchildren, counted across calls
        assert [g.random() for g in first + second] == [g.random() for g in b.spawn(2) + b.spawn(1)]
        assert fa.n_children_spawned == fb.n_children_spawned == 3
        copy = pickle.loads(pickle.dumps(a))
        assert copy.random(4).tolist() == a.random(4).tolist()
        assert copy.bit_generator.seed_seq.n_children_spawned == 3
        assert [g.random() for g in copy.spawn(1)] == [g.random() for g in b.spawn(1)]


def test_trial_streams_are_the_spawned_generators():
    for seed in SEEDS[:6]:
        for a, b in zip(trial_streams(seed, 4), spawned_generators_reference(seed, 7), strict=True):
            assert a.bit_generator.state == b.bit_generator.state


def test_a_negative_seed_fails_as_numpy_fails():
    with pytest.raises(ValueError):
        spawned_generators_reference(-1, 2)
    with pytest.raises(ValueError):
        spawned_generators(-1, 2)
