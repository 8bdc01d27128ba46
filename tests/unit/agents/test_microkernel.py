"""The register-tiled product ``c += a @ b`` of the fits against float64 numpy products."""

from __future__ import annotations

import numpy as np
import pytest
from numba.core.errors import TypingError

from kutta.agents.microkernel import accumulate_product

#: Largest relative error of a float64 / float32 product with K <= 40 terms of unit size,
#: against the float64 numpy product (a few units in the last place of the sum).
TOLERANCE = {np.float64: 1e-13, np.float32: 2e-6}

#: Every path of the kernel: full two-vector tiles, a one-vector tile, leftover columns,
#: leftover rows, the fits' shapes (40 x 40 weights, 32 samples, 5 inputs, 1 output), empty K.
SHAPES = [
    (40, 40, 32),
    (40, 32, 40),
    (32, 40, 40),
    (40, 5, 32),
    (1, 40, 32),
    (32, 1, 40),
    (32, 40, 5),
    (3, 7, 5),
    (8, 3, 24),
    (7, 9, 19),
    (4, 0, 16),
    (0, 4, 16),
]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("shape", SHAPES)
def test_product_matches_numpy(shape: tuple[int, int, int], dtype: type) -> None:
    m, k, n = shape
    rng = np.random.default_rng(m * 10_000 + k * 100 + n)
    a = rng.standard_normal((m, k)).astype(dtype)
    b = rng.standard_normal((k, n)).astype(dtype)
    c = rng.standard_normal((m, n)).astype(dtype)
    expected = c.astype(np.float64) + a.astype(np.float64) @ b.astype(np.float64)
    accumulate_product(a, b, c)
    scale = 1.0 + np.abs(a).astype(np.float64) @ np.abs(b).astype(np.float64)
    assert c.dtype == dtype
    assert np.all(np.abs(c - expected) <= TOLERANCE[dtype] * scale)


def test_product_adds_to_what_is_there() -> None:
    a = np.ones((4, 2))
    b = np.ones((2, 8))
    c = np.full((4, 8), 10.0)
    accumulate_product(a, b, c)
    assert np.array_equal(c, np.full((4, 8), 12.0))


def test_strided_arrays_are_refused() -> None:
    a = np.ones((8, 8))[:, ::2]
    with pytest.raises(TypingError):
        accumulate_product(a, np.ones((4, 8)), np.zeros((8, 8)))
