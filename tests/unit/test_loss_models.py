import math

import numpy as np
import pytest

from mrtabench.comms.channel import ChannelSpec, parse_channel
from mrtabench.comms.models import Bernoulli, GilbertElliott, Rayleigh


def _rng(seed=1):
    return np.random.Generator(np.random.PCG64(seed))


def _link_sequence(model, n=200_000, n_robots=2):
    model.bind(n_robots, _rng(3))
    return np.array([model.deliver(0, 1, (0, 0), (1, 0)) for _ in range(n)], dtype=bool)


@pytest.mark.parametrize("p", [0.05, 0.25, 0.7])
def test_bernoulli_realized_drop(p):
    delivered = _link_sequence(Bernoulli(p), 100_000)
    assert abs((1 - delivered.mean()) - p) < 0.01


def _lag_one_correlation(bad: np.ndarray) -> float:
    x = bad.astype(float)
    return float(np.corrcoef(x[:-1], x[1:])[0, 1])


@pytest.mark.parametrize("p", [0.1, 0.3, 0.5])
def test_gilbert_elliott_stationary_drop_and_correlation(p):
    bad = ~_link_sequence(GilbertElliott(p_drop=p, rho=0.8))
    assert abs(bad.mean() - p) < 0.02
    assert abs(_lag_one_correlation(bad) - 0.8) < 0.02
    # mean bad burst 1/((1-rho)(1-p))
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, bad.astype(int), 0])))[::2]
    assert abs(runs.mean() - 1 / (0.2 * (1 - p))) / (1 / (0.2 * (1 - p))) < 0.1


def test_gilbert_elliott_rho_zero_is_bernoulli():
    bad = ~_link_sequence(GilbertElliott(p_drop=0.3, rho=0.0))
    assert abs(bad.mean() - 0.3) < 0.01
    assert abs(_lag_one_correlation(bad)) < 0.02


def test_gilbert_elliott_frozen_form():
    model = GilbertElliott(p_gg=0.95, p_bb=0.85)
    expected = 0.05 / (0.05 + 0.15)
    assert model.stationary_bad == pytest.approx(expected)
    bad = ~_link_sequence(model)
    assert abs(bad.mean() - expected) < 0.02
    assert abs(_lag_one_correlation(bad) - (0.95 + 0.85 - 1)) < 0.02


def test_gilbert_elliott_links_are_independent_chains():
    model = GilbertElliott(p_drop=0.5, rho=0.95)
    model.bind(3, _rng(5))
    a = np.array([model.deliver(0, 1, (0, 0), (0, 1)) for _ in range(20_000)])
    b = np.array([model.deliver(1, 0, (0, 0), (0, 1)) for _ in range(20_000)])
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.05


@pytest.mark.parametrize("p_sens", [-59.40, -49.17, -32.58])
@pytest.mark.parametrize("distance", [1.0, 3.0, 7.5])
def test_rayleigh_matches_closed_form(p_sens, distance):
    model = Rayleigh(p_sens)
    model.bind(2, _rng(11))
    n = 40_000
    cell_b = (int(distance), 0) if distance == int(distance) else (6, 4.5)  # hypot(6, 4.5) = 7.5
    freq = np.mean([model.deliver(0, 1, (0, 0), cell_b) for _ in range(n)])
    expected = math.exp(-max(1.0, distance) ** 3 * 10 ** ((p_sens + 10) / 10))
    assert model.delivery_probability(distance) == pytest.approx(expected)
    assert abs(freq - expected) < 4 * math.sqrt(expected * (1 - expected) / n) + 1e-3


@pytest.mark.parametrize("text,cls,level", [
    ("ideal", "Ideal", 0.0), ("bernoulli:0.25", "Bernoulli", 0.25),
    ("gilbert_elliott:0.4", "GilbertElliott", 0.4), ("rayleigh:-50.66", "Rayleigh", -50.66),
    ("gilbert_elliott:pgg=0.95,pbb=0.85", "GilbertElliott", 0.25),
])
def test_parse_channel(text, cls, level):
    spec = parse_channel(text)
    assert isinstance(spec, ChannelSpec) and spec.text == text
    assert spec.level == pytest.approx(level)
    model = spec.build()
    assert type(model).__name__ == cls
    assert model.level == spec.level
    assert spec.build() is not model  # a fresh model (per-link state) for every run


@pytest.mark.parametrize("text,fragment", [
    ("bernoulli:1.5", "probability"), ("bernoulli", "needs"), ("bernouli:0.2", "did you mean"),
    ("rayleigh:abc", "number"), ("gilbert_elliott:pgg=0.9", "both"), ("ideal:0.3", "no level"),
])
def test_parse_channel_errors(text, fragment):
    with pytest.raises(ValueError, match=fragment):
        parse_channel(text)
