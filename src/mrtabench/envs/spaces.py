"""Gymnasium spaces of the environments (imported only with the ``rl`` extra)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..allocators.policy.observation import ObservationLayout


MASK_KEY = ("action_mask", "target_mask")


def mask_key(layout: ObservationLayout) -> str:
    return MASK_KEY[bool(layout.message_size)]


def observation_space(layout: ObservationLayout) -> spaces.Dict:
    """``observation`` in ``[-1, 1]`` (payloads may be negative; the rest is in ``[0, 1]``),
    and one int8 flag per action: ``action_mask`` (PettingZoo's masking convention) or,
    with learned messages, ``target_mask`` (see :func:`~.observation.observation_dict`)."""
    return spaces.Dict({
        "observation": spaces.Box(-1.0, 1.0, (layout.size,), np.float32),
        mask_key(layout): spaces.Box(0, 1, (layout.n_actions,), np.int8),
    })


def info_mask(layout: ObservationLayout, mask: np.ndarray):
    """The mask in ``info["action_mask"]``: the array, or ``{target, message: None}`` for a dict action."""
    return {"target": mask, "message": None} if layout.message_size else mask


def action_space(layout: ObservationLayout) -> spaces.Space:
    """``Discrete(M + 1)`` (0 = wait), or with learned messages ``{target, message}``."""
    target = spaces.Discrete(layout.n_actions)
    if not layout.message_size:
        return target
    return spaces.Dict({"target": target,
                        "message": spaces.Box(-1.0, 1.0, (layout.message_size,), np.float32)})
