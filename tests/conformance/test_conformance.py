"""The public conformance suite over every registered allocator and loss model."""

import pytest

from mrtabench.allocators import ALLOCATORS, resolve_setting
from mrtabench.comms.models import LOSS_MODELS
from mrtabench.testing import ALLOCATOR_CHECKS, LOSS_MODEL_CHECKS

SETTINGS = [(name, objective) for name in ALLOCATORS.names()
            for objective in (("minmax", "minsum") if ALLOCATORS.get(name).objective_specific else ("minmax",))]


@pytest.mark.parametrize("check", ALLOCATOR_CHECKS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("name,objective", SETTINGS)
def test_allocator_conformance(name, objective, check):
    check(resolve_setting(name, objective))


@pytest.mark.parametrize("check", LOSS_MODEL_CHECKS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("name", LOSS_MODELS.names())
def test_loss_model_conformance(name, check):
    check(name)
