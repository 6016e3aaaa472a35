"""The compiled PCG64 block fill gives NumPy's values and leaves NumPy's state."""

from __future__ import annotations

import numpy as np
import pytest

from mrtabench.allocators.dga.pcg64 import fill_random
from mrtabench.allocators.dga.search import DrawBuffer


@pytest.mark.parametrize("seed", [0, 1, 7, 2026, 2**63 + 11])
def test_fill_matches_numpy_values_and_state_over_many_blocks(seed):
    ours, numpy = (np.random.Generator(np.random.PCG64(seed)) for _ in range(2))
    for n in (1, 2, 3, 17, 1024, 16869, 0, 5, 40_000):
        out = np.full(n, -1.0)
        fill_random(ours, out)
        assert np.array_equal(out, numpy.random(n))
        assert ours.bit_generator.state == numpy.bit_generator.state
    assert ours.random() == numpy.random()  # the streams go on together


def test_fill_after_other_draws_and_jumps_matches_numpy():
    """Any state, not only fresh seeds: after integer draws and a jump ahead."""
    ours, numpy = (np.random.Generator(np.random.PCG64(99)) for _ in range(2))
    for g in (ours, numpy):
        g.integers(0, 10**12, size=33)
        g.bit_generator.advance(123_456_789)
    out = np.empty(777)
    fill_random(ours, out)
    assert np.array_equal(out, numpy.random(777))
    assert ours.bit_generator.state == numpy.bit_generator.state


def test_a_buffered_32_bit_half_and_other_generators_take_numpys_fill():
    """``advance`` would drop PCG64's buffered 32-bit half, so that state goes to NumPy;
    so do other bit generators; a non-contiguous output fails as it does there."""
    ours, numpy = (np.random.Generator(np.random.PCG64(5)) for _ in range(2))
    for g in (ours, numpy):
        g.integers(0, 2**31, dtype=np.int32)  # leaves has_uint32 = 1
    assert ours.bit_generator.state["has_uint32"] == 1
    out = np.empty(50)
    fill_random(ours, out)
    assert np.array_equal(out, numpy.random(50))
    assert ours.bit_generator.state == numpy.bit_generator.state
    for bit_generator in (np.random.MT19937, np.random.Philox, np.random.PCG64DXSM):
        a, b = np.random.Generator(bit_generator(3)), np.random.Generator(bit_generator(3))
        fill_random(a, out)
        assert np.array_equal(out, b.random(50))
        assert a.random() == b.random()
    with pytest.raises(ValueError, match="contiguous"):  # as NumPy's own fill
        fill_random(np.random.Generator(np.random.PCG64(8)), np.zeros(40)[::2])


def test_draw_buffer_compiled_and_reference_give_the_same_blocks():
    fast, reference = DrawBuffer(), DrawBuffer(compiled=False)
    a, b = (np.random.Generator(np.random.PCG64(12)) for _ in range(2))
    for n in (16869, 300, 20_000, 1):
        assert np.array_equal(fast.draw(a, n), reference.draw(b, n))
    assert a.bit_generator.state == b.bit_generator.state
