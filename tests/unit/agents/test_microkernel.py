"""The register-tiled products of the fits against float64 numpy products and each other."""

from __future__ import annotations

import numpy as np
import pytest
from numba.core.errors import TypingError

from kutta.agents.microkernel import (
    accumulate_product,
    dense_relu_product,
    masked_back_product,
    transposed_weight_gradient,
)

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


#: Shapes (M, K, N) of the fused products: the fits' layers (40 x 40 weights, 5 or 4
#: inputs, 32-sample mini-batches and their 8- and 4-sample remainders), odd sizes that reach
#: every leftover path (rows beyond the tiles, columns beyond the vectors, the 8-row tile).
FUSED_SHAPES = [
    (40, 40, 32),
    (40, 5, 32),
    (40, 4, 8),
    (40, 40, 4),
    (40, 40, 7),
    (44, 40, 32),
    (37, 13, 19),
    (3, 9, 5),
    (40, 40, 64),
    (1, 40, 32),
]


def _arrays(dtype: type, *shapes: tuple[int, ...]) -> list[np.ndarray]:
    rng = np.random.default_rng(sum(sum(s) * 31**i for i, s in enumerate(shapes)))
    return [rng.standard_normal(shape).astype(dtype) for shape in shapes]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("shape", FUSED_SHAPES)
def test_dense_relu_product_is_bias_product_relu(shape: tuple[int, int, int], dtype: type) -> None:
    m, k, n = shape
    a, b, bias = _arrays(dtype, (m, k), (k, n), (m,))
    expected = np.repeat(bias[:, None], n, axis=1)
    accumulate_product(a, b, expected)
    expected[expected <= 0.0] = 0.0
    c = np.full((m, n), np.nan, dtype=dtype)
    dense_relu_product(a, b, c, bias)
    assert np.array_equal(c, expected)  # the same sums, bit for bit
    reference = np.maximum(bias[:, None] + a.astype(np.float64) @ b, 0.0)
    scale = 1.0 + np.abs(bias)[:, None] + np.abs(a).astype(np.float64) @ np.abs(b)
    assert np.all(np.abs(c - reference) <= TOLERANCE[dtype] * scale)
    assert np.any(c > 0.0)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("shape", FUSED_SHAPES)
def test_masked_back_product_is_product_and_mask(shape: tuple[int, int, int], dtype: type) -> None:
    outputs, inputs, rows = shape  # weights (J, K), deltas (rows, J)
    weights, delta, mask_t = _arrays(dtype, (outputs, inputs), (rows, outputs), (inputs, rows))
    expected = np.zeros((rows, inputs), dtype=dtype)
    accumulate_product(delta, weights, expected)
    expected[mask_t.T <= 0.0] = 0.0
    out = np.full((rows, inputs), np.nan, dtype=dtype)
    out_t = np.full((inputs, rows), np.nan, dtype=dtype)
    scratch = np.zeros((rows, inputs), dtype=dtype)
    delta_t = np.ascontiguousarray(delta.T)
    masked_back_product(weights, delta_t, delta, mask_t, out_t, out, scratch)
    assert np.array_equal(out, expected)
    assert np.array_equal(out_t, expected.T)
    reference = np.where(mask_t.T <= 0.0, 0.0, delta.astype(np.float64) @ weights)
    scale = 1.0 + np.abs(delta).astype(np.float64) @ np.abs(weights)
    assert np.all(np.abs(out - reference) <= TOLERANCE[dtype] * scale)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("shape", FUSED_SHAPES)
def test_transposed_weight_gradient_is_the_product(
    shape: tuple[int, int, int], dtype: type
) -> None:
    outputs, inputs, rows = shape
    inputs_t, delta = _arrays(dtype, (inputs, rows), (rows, outputs))
    expected = np.zeros((outputs, inputs), dtype=dtype)
    accumulate_product(np.ascontiguousarray(delta.T), np.ascontiguousarray(inputs_t.T), expected)
    gradient = np.full((outputs, inputs), np.nan, dtype=dtype)
    transposed_weight_gradient(inputs_t, delta, gradient)
    if outputs % 4 == 0:  # the sums of accumulate_product (the fit keeps it for the others)
        assert np.array_equal(gradient, expected)
    reference = delta.T.astype(np.float64) @ inputs_t.T
    scale = 1.0 + np.abs(delta.T).astype(np.float64) @ np.abs(inputs_t.T)
    assert np.all(np.abs(gradient - reference) <= TOLERANCE[dtype] * scale)
