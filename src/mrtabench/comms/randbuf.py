"""Buffered scalar draws from a NumPy generator.

Drawing one scalar at a time from ``numpy.random.Generator`` costs about a microsecond
of call overhead; the bus and the loss models draw several per publication. A buffer
pre-draws blocks and hands out Python floats in order, which is the same stream of
values as one draw at a time would give for ``random()``, so results stay
reproducible from the generator's seed.
"""

from __future__ import annotations

import numpy as np


class UniformBuffer:
    """Uniform ``[0, 1)`` floats from ``rng``, drawn in blocks of ``block``."""

    __slots__ = ("_rng", "_block", "_values", "_next")

    def __init__(self, rng: np.random.Generator, block: int = 1024):
        self._rng = rng
        self._block = block
        self._values: list[float] = []
        self._next = 0

    @property
    def generator(self) -> np.random.Generator:
        """The generator the blocks are drawn from (its next values follow the block's)."""
        return self._rng

    def take_rest(self) -> list[float]:
        """The values of the current block not handed out yet, handed out now: what follows
        is the generator's next block (a caller that takes the stream over continues there)."""
        rest = self._values[self._next:]
        self._next = len(self._values)
        return rest

    def __call__(self) -> float:
        i = self._next
        if i >= len(self._values):
            self._values = self._rng.random(self._block).tolist()
            i = 0
        self._next = i + 1
        return self._values[i]

    def take(self, k: int) -> list[float]:
        """The next ``k`` values: exactly ``[self() for _ in range(k)]``, in one slice when the block holds them."""
        i = self._next
        j = i + k
        values = self._values
        if j <= len(values):
            self._next = j
            return values[i:j]
        return [self() for _ in range(k)]
