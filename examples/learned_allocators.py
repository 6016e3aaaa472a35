"""The worked learning example's allocators, registered as a campaign plugin.

``learned_slot`` is the policy ``learn_allocation.py train`` saves; ``random_policy``
picks uniformly among the valid targets (the floor a learned policy must clear). Both
are :class:`~mrtabench.allocators.policy.PolicyAllocator` settings under their own
names, so the report keeps them apart from each other and from the six methods.
Paths are relative to the repository root (run campaigns from there with
``PYTHONPATH=examples``).
"""

from __future__ import annotations

from mrtabench.allocators import register
from mrtabench.allocators.policy import PolicyAllocator

POLICY_FILE = "examples/learned/slot_policy.npz"


@register
class LearnedSlot(PolicyAllocator):
    name = "learned_slot"
    default_params = {"shared": {"policy": POLICY_FILE, "message_size": 0, "protocol": ""}}

    def __init__(self, *, policy: str = POLICY_FILE, message_size: int = 0, protocol: str = ""):
        super().__init__(policy=policy, message_size=message_size, protocol=protocol)


@register
class RandomTargets(PolicyAllocator):
    name = "random_policy"
    default_params = {"shared": {"policy": "random", "message_size": 0, "protocol": ""}}
