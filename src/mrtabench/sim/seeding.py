"""A trial's random streams as ``SeedSequence(seed).spawn(k)`` makes them, made ~10x faster.

Every trial starts from ``k = 3 + N`` PCG64 generators, the children of the scenario
seed's ``SeedSequence`` (:func:`mrtabench.sim.engine.trial_streams`). NumPy makes each
child with a few dozen small-array operations: ``SeedSequence`` mixes its entropy pool
when it is created and ``PCG64`` asks it for four state words (``generate_state``).
Measured here: 300-400 us for the seven streams of a 4-robot trial, about a quarter of
an environment episode's setup and ~1-3 % of a published allocator's trial.

:func:`spawned_generators` computes the children's state words in one compiled pass,
with the hash NumPy documents for ``SeedSequence`` (M. E. O'Neill's ``seed_seq``
design: ``hashmix`` of the entropy into a pool, then ``generate_state``), and gives each
``PCG64`` a :class:`SpawnedChild` that hands those words over (NumPy accepts any
``ISeedSequence``). The generators are the same streams: same states, and a child
spawns, pickles and reports ``entropy``, ``spawn_key`` and ``pool_size`` as NumPy's child
would. ``tests/unit/test_seeding.py`` checks them against :func:`spawned_generators_reference`
(the NumPy calls) over many seeds, including multi-word ones.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit
from numpy.random.bit_generator import ISpawnableSeedSequence

_MASK32 = 0xFFFFFFFF
_INIT_A, _MULT_A = 0x43B0D7E5, 0x931E8875
_INIT_B, _MULT_B = 0x8B51F9DD, 0x58F38DED
_MIX_MULT_L, _MIX_MULT_R = 0xCA01F9DD, 0x4973F715
_XSHIFT = 16
_POOL_SIZE = 4  # NumPy's default
_STATE_WORDS = 8  # PCG64 asks for 4 uint64 = 8 uint32


def _words32(value: int) -> list[int]:
    """NumPy's entropy words of a non-negative int: 32-bit words, least significant first."""
    if value == 0:
        return [0]
    out = []
    while value:
        out.append(value & _MASK32)
        value >>= 32
    return out


@njit(cache=True, inline="always")
def _hashmix(value, h, mult):
    """``SeedSequence``'s hashmix of one word with the running hash constant ``h``:
    ``(mixed word, next h)``."""
    value ^= h
    h = (h * mult) & _MASK32
    value = (value * h) & _MASK32
    return value ^ (value >> _XSHIFT), h


@njit(cache=True, inline="always")
def _mix(x, y):
    r = (_MIX_MULT_L * x - _MIX_MULT_R * y) & _MASK32
    return r ^ (r >> _XSHIFT)


@njit(cache=True)
def _child_states(run_words, first, n_children):
    """The uint32 state words (``generate_state(4, uint64)`` before the view) of children
    ``first .. first + n_children - 1`` of ``SeedSequence(entropy)`` (``run_words``: the
    entropy's words, padded to the pool size), each with the one-word spawn key ``(i,)``.

    int64 arithmetic masked to 32 bits: products and differences wrap modulo 2**64, which
    keeps their low 32 bits those of the uint32 arithmetic NumPy does.
    """
    n_run = run_words.shape[0]
    out = np.empty((n_children, _STATE_WORDS), np.uint32)
    entropy = np.empty(n_run + 1, np.int64)
    pool = np.empty(_POOL_SIZE, np.int64)
    for c in range(n_children):
        for i in range(n_run):
            entropy[i] = run_words[i]
        entropy[n_run] = first + c
        h = _INIT_A
        for i in range(_POOL_SIZE):  # the first words into the pool
            pool[i], h = _hashmix(entropy[i], h, _MULT_A)
        for src in range(_POOL_SIZE):  # every pool word into every other
            for dst in range(_POOL_SIZE):
                if src != dst:
                    v, h = _hashmix(pool[src], h, _MULT_A)
                    pool[dst] = _mix(pool[dst], v)
        for src in range(_POOL_SIZE, n_run + 1):  # then the remaining entropy words
            for dst in range(_POOL_SIZE):
                v, h = _hashmix(entropy[src], h, _MULT_A)
                pool[dst] = _mix(pool[dst], v)
        h = _INIT_B
        for i in range(_STATE_WORDS):  # generate_state
            out[c, i], h = _hashmix(pool[i % _POOL_SIZE], h, _MULT_B)
    return out


class SpawnedChild(ISpawnableSeedSequence):
    """Child ``spawn_key`` of ``SeedSequence(entropy)`` with its PCG64 state words known.

    ``generate_state(4, uint64)`` (what ``PCG64`` asks) returns those words; anything
    else, and every other attribute (``pool``, ``state``), comes from the real
    ``SeedSequence``, made on first use. ``spawn`` makes grandchildren as NumPy's
    ``SeedSequence.spawn`` does: ``SeedSequence(entropy, spawn_key=key + (i,),
    pool_size=pool_size)``, counting the children spawned so far.
    """

    __slots__ = ("entropy", "spawn_key", "pool_size", "n_children_spawned", "_words", "_sequence")

    def __init__(self, entropy: int, spawn_key: tuple, words: np.ndarray):
        self.entropy, self.spawn_key, self.pool_size = entropy, spawn_key, _POOL_SIZE
        self.n_children_spawned = 0
        self._words = words
        self._sequence = None

    def _real(self) -> np.random.SeedSequence:
        if self._sequence is None:
            self._sequence = np.random.SeedSequence(self.entropy, spawn_key=self.spawn_key,
                                                    pool_size=self.pool_size)
        return self._sequence

    def generate_state(self, n_words, dtype=np.uint32):
        if n_words == 4 and np.dtype(dtype) == np.uint64:
            return self._words.copy()
        return self._real().generate_state(n_words, dtype)

    def spawn(self, n_children):
        start = self.n_children_spawned
        self.n_children_spawned = start + n_children
        return [np.random.SeedSequence(self.entropy, spawn_key=self.spawn_key + (i,), pool_size=self.pool_size)
                for i in range(start, start + n_children)]

    def __getattr__(self, name):  # only for what the slots do not hold (pool, state, ...)
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._real(), name)

    def __reduce__(self):
        return SpawnedChild, (self.entropy, self.spawn_key, self._words), {"n": self.n_children_spawned}

    def __setstate__(self, state):
        self.n_children_spawned = state["n"]
        self._sequence = None


def spawned_generators_reference(seed: int, n: int) -> list[np.random.Generator]:
    """``Generator(PCG64(child))`` for the ``n`` children of ``SeedSequence(seed)``: NumPy's way."""
    return [np.random.Generator(np.random.PCG64(c)) for c in np.random.SeedSequence(int(seed)).spawn(n)]


def spawned_generators(seed: int, n: int) -> list[np.random.Generator]:
    """The same generators as :func:`spawned_generators_reference`, the states computed in bulk."""
    seed = int(seed)
    if seed < 0 or sys.byteorder != "little":  # NumPy's own path (and its error for a negative seed)
        return spawned_generators_reference(seed, n)
    words = _words32(seed)
    words += [0] * (_POOL_SIZE - len(words))  # a spawn key pads the entropy to the pool size
    states = _child_states(np.array(words, np.int64), 0, n).view(np.uint64)
    return [np.random.Generator(np.random.PCG64(SpawnedChild(seed, (i,), states[i]))) for i in range(n)]
