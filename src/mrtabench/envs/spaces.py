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


class MaskedDiscrete(spaces.Discrete):
    """Gymnasium's ``Discrete`` whose masked ``sample`` makes its draw without ``Generator.choice``.

    PettingZoo's random agent is ``action_space(agent).sample(mask)``. Gymnasium picks
    ``np_random.choice(valid indices)``, and ``choice`` is a long Python-level function:
    ~80 us per call here, half the environment's own time per decision. NumPy's
    ``choice`` of a 1-d array (uniform, with replacement, one value) draws
    ``integers(0, len(a), dtype=int64)`` and indexes with it, so the same draw is made
    directly: the same action and the same generator state for every seed and mask
    (``tests/integration/test_envs.py`` compares them with ``Discrete.sample``). Any
    other call (no mask, a probability mask, or a mask Gymnasium would refuse) is
    Gymnasium's own.
    """

    def sample(self, mask=None, probability=None):
        if (probability is not None or type(mask) is not np.ndarray or mask.dtype != np.int8
                or mask.shape != (self.n,) or mask.view(np.uint8).max() > 1):
            return super().sample(mask) if probability is None else super().sample(mask, probability)
        valid = mask.nonzero()[0]
        if not len(valid):
            return self.start
        return self.start + self.dtype.type(valid[self.np_random.integers(0, len(valid), dtype=np.int64)])


def action_space(layout: ObservationLayout) -> spaces.Space:
    """``Discrete(M + 1)`` (0 = wait), or with learned messages ``{target, message}``."""
    target = MaskedDiscrete(layout.n_actions)
    if not layout.message_size:
        return target
    return spaces.Dict({"target": target,
                        "message": spaces.Box(-1.0, 1.0, (layout.message_size,), np.float32)})
