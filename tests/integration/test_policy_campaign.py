"""PolicyAllocator settings in real campaigns: process pool, Dask, shuffled order agree."""

import numpy as np
import pytest

from mrtabench.allocators import ALLOCATORS
from mrtabench.allocators.policy import ensure_registered
from mrtabench.allocators.policy.observation import ObservationLayout
from mrtabench.allocators.policy.policies import SlotPolicy
from mrtabench.campaigns import load_config
from mrtabench.campaigns.runner import run_campaign
from mrtabench.campaigns.store import load_results

from .campaign_helpers import InProcessExecutor, assert_same_records

ALLOCATORS.remove("policy")  # the campaign's plugin import registers it (see test_envs.py)


@pytest.fixture(scope="module")
def config_path(tmp_path_factory):
    base = tmp_path_factory.mktemp("policy_campaign")
    params = np.zeros(SlotPolicy.n_params(0))
    params[0], params[-1] = -4.0, -10.0
    policy = base / "slot.npz"
    SlotPolicy(ObservationLayout(4, 10), params).save(policy)
    path = base / "policy.toml"
    path.write_text(f"""
[campaign]
name = "policy_itest"
shard_size = 4
plugins = ["mrtabench.allocators.policy"]
[[algorithms]]
name = "policy"
sweep = {{ policy = ["random", "{policy}"] }}
[[scenarios]]
grid = 19
robots = 4
targets = 10
trials = 2
[[conditions]]
model = "ideal"
[[conditions]]
model = "bernoulli"
severity = [30]
""")
    yield path
    ALLOCATORS.remove("policy")


def test_policy_settings_run_in_a_process_pool_like_in_process(config_path, tmp_path):
    ensure_registered()
    pooled = run_campaign(load_config(config_path), tmp_path / "pool", workers=1, progress=False)
    assert pooled.complete and pooled.errors == 0
    records = load_results(tmp_path / "pool")
    assert len(records) == 8 and set(records.algorithm) == {"policy"} and records.completed.all()
    assert records.params.str.contains("slot.npz").sum() == 4
    run_campaign(load_config(config_path), tmp_path / "inproc", executor=InProcessExecutor(seed=3), progress=False)
    assert_same_records(load_results(tmp_path / "inproc"), records)


@pytest.mark.slow
def test_policy_settings_on_a_dask_cluster(config_path, tmp_path):
    pytest.importorskip("distributed")
    ensure_registered()
    reference = run_campaign(load_config(config_path), tmp_path / "ref", workers=1, progress=False)
    summary = run_campaign(load_config(config_path), tmp_path / "dask", workers=2, backend="dask", progress=False)
    assert reference.complete and summary.complete and summary.errors == 0
    assert_same_records(load_results(tmp_path / "dask"), load_results(tmp_path / "ref"))
