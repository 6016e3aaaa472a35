"""PRDS recovers a planted slope; PRDA is 0 for a method that tracks the field mean."""

import numpy as np
import pandas as pd
import pytest

from mrtabench.analysis.bootstrap import stream
from mrtabench.analysis.config import SEVERITIES
from mrtabench.analysis.degradation import (degradation_summary, log_outcome, prda_per_trial, prds_per_trial,
                                            trajectories)
from mrtabench.analysis.frames import objective_view, prepare_trials
from mrtabench.analysis.synthetic import synthetic_trials

SETTINGS = (("cbaa", "shared"), ("acbba", "shared"), ("hipc", "minmax"))


def summary_of(df, family="bernoulli", outcome="s_max", n_boot=2000):
    view = objective_view(prepare_trials(df), "minmax")
    traj = trajectories(view, outcome, family)
    return traj, degradation_summary(traj, 0.0, stream(0, "test"), n_boot).set_index("method")


def test_prds_recovers_a_planted_slope():
    slope = 0.01
    df = synthetic_trials(SETTINGS, n_scenarios=40, slopes={"hipc": slope, "acbba": -0.004}, noise_sd=0.05)
    traj, s = summary_of(df)
    assert traj.n_trials == 40
    expected = 100 * (np.exp(slope) - 1)  # 1.005 % per severity point
    assert s.loc["hipc", "prds"] == pytest.approx(expected, abs=0.05)
    assert s.loc["hipc", "prds_low"] < expected < s.loc["hipc", "prds_high"]
    assert s.loc["acbba", "prds_low"] < 100 * (np.exp(-0.004) - 1) < s.loc["acbba", "prds_high"]
    assert s.loc["cbaa", "prds_low"] < 0.0 < s.loc["cbaa", "prds_high"]
    assert s.loc["hipc", "prds_p"] < 1e-6


def test_prds_is_exact_without_noise():
    q = np.asarray(SEVERITIES)
    z = np.log(30.0) + 0.02 * q + np.zeros((3, 2, 1))
    np.testing.assert_allclose(prds_per_trial(z, q), 100 * (np.exp(0.02) - 1))


def test_prda_is_zero_for_a_method_tracking_the_field_mean():
    df = synthetic_trials((("cbaa", "shared"), ("acbba", "shared")), n_scenarios=25,
                          slopes={"cbaa": 0.012, "acbba": -0.006}, noise_sd=0.1)
    # a third method whose log outcome is the mean of the other two: it is the field mean
    a = df[df.algorithm == "cbaa"].reset_index(drop=True)
    b = df[df.algorithm == "acbba"].reset_index(drop=True)
    mid = a.copy()
    mid["algorithm"] = "dmchba"
    mid["s_max"] = np.sqrt(a["s_max"] * b["s_max"])
    traj, s = summary_of(pd.concat([df, mid], ignore_index=True))
    assert s.loc["dmchba", "prda"] == pytest.approx(0.0, abs=1e-10)
    assert s.loc["dmchba", "prda_low"] == pytest.approx(0.0, abs=1e-10)
    assert s.loc["cbaa", "prda"] > 0 > s.loc["acbba", "prda"]
    assert s.loc["cbaa", "prda_low"] > 0 and s.loc["acbba", "prda_high"] < 0


def test_prda_hand_value_and_zero_sum():
    q = np.asarray(SEVERITIES)
    # two methods diverge linearly: Z_a - Zbar = +0.01 q, Z_b - Zbar = -0.01 q
    z = np.stack([0.01 * q, -0.01 * q])[None, :, :] + 3.0
    prda = prda_per_trial(z, q)
    # (100/70) * integral_0^70 0.01 q dq = (100/70) * 0.01 * 70^2 / 2 = 35
    np.testing.assert_allclose(prda[0], [35.0, -35.0])
    rng = np.random.default_rng(0)
    z = rng.normal(size=(7, 5, q.size))
    np.testing.assert_allclose(prda_per_trial(z, q).sum(axis=1), 0.0, atol=1e-12)


def test_trajectories_need_every_severity_and_completed_trials():
    df = synthetic_trials(SETTINGS, n_scenarios=6, incomplete=[("hipc", 2, 30.0)])
    df = df[~((df.algorithm == "cbaa") & (df.scenario_id == 4) & (df.severity == 70.0))]
    traj = trajectories(objective_view(prepare_trials(df), "minmax"), "s_max", "bernoulli")
    assert list(traj.scenarios) == [0, 1, 3, 5]
    assert dict(zip(traj.dropped.scenario_id, traj.dropped.reason)) == {4: "missing severity or algorithm",
                                                                        2: "incomplete trial"}
    assert traj.values.shape == (4, 3, len(SEVERITIES))
    partial = trajectories(objective_view(prepare_trials(df), "minmax"), "s_max", "rayleigh")
    assert partial.n_trials == 0


def test_log_offset_guards_zero_outcomes():
    with pytest.raises(ValueError, match="c_m"):
        log_outcome(np.array([0.0, 1.0]), 0.0)
    np.testing.assert_allclose(log_outcome(np.array([0.0]), 1.0), [0.0])
