"""A register-blocked matrix-product tile for the fits' small products, written in LLVM IR.

The fits' products are tiny (40 x 40 weights against 32 samples), so their speed is set by
how often each operand moves between memory and registers, not by arithmetic. Loops
written in numba leave that to LLVM's loop vectoriser, which vectorises the innermost loop
and reloads and restores the accumulator on every pass. :func:`accumulate_product` instead
keeps a tile of ``c`` -- 4 rows by one or two SIMD vectors (8 float32 or 4 float64 lanes
each, one 256-bit AVX register) -- in registers for the whole k loop: per k it loads the
tile's row of ``b`` once, broadcasts the 4 entries of ``a``'s column and issues fused
multiply-adds, so each of ``b``'s loads serves 4 products instead of 1. The tile is a numba
``intrinsic`` that emits the vector loads, broadcasts and ``llvm.fma`` calls directly; on a
machine without 256-bit vectors LLVM splits them into narrower ones (correct, less fast).

Rows and columns that do not fill a tile go through plain loops. The sums run over k in
order with one rounding per fused multiply-add; ``tests/unit/agents/test_microkernel.py``
checks every shape class against float64 numpy products.

The fits also use variants of the tile (:class:`_Tile`) that do a layer's other work on
the tile while it is in registers: start from the bias and apply the ReLU
(:func:`dense_relu_product`), read ``a`` transposed, apply ReLU's derivative as a mask and
store the result in both layouts (:func:`masked_back_product`), or store it transposed
(:func:`transposed_weight_gradient`). Each makes the same sums as
:func:`accumulate_product` of the same product, bit for bit, so the fits' numbers do not
depend on which path ran; the tests check that too.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numba
from llvmlite import ir  # type: ignore[import-untyped]
from numba import types
from numba.core import cgutils
from numba.core.errors import TypingError
from numba.extending import intrinsic

#: Rows of ``c`` held in registers by one tile.
TILE_ROWS = 4
#: Bytes of one SIMD register the tile is shaped for (AVX2's 256 bits).
VECTOR_BYTES = 32


def _lanes(dtype: Any) -> int:
    return VECTOR_BYTES // (4 if dtype == types.float32 else 8)


@dataclass(frozen=True)
class _Tile:
    """One variant of the register tile (all its choices are fixed at compile time).

    Attributes:
        rows: rows of ``c`` in the tile, 1 to :data:`TILE_ROWS`.
        vectors: SIMD vectors per row (1 or 2), or columns when ``scalar``.
        scalar: one column of plain scalars instead of SIMD vectors (leftover columns).
        a_transposed: ``a`` is passed as its transpose, a (K, M) array (only scalars of
            ``a`` are read, so its layout costs nothing).
        init: what the accumulators start from: ``"load"`` (``c``, so ``c += a @ b``),
            ``"zero"``, or ``"bias"`` (row ``m + i`` starts at ``aux[m + i]``, 1-d ``aux``).
        epilogue: ``"none"``, ``"relu"`` (a value ``<= 0`` becomes 0) or ``"mask"`` (the
            value becomes 0 where ``aux``, 2-d and shaped as ``c``, is ``<= 0``: ReLU').
        store_c: write the tile into ``c``.
        store_t: write the tile transposed into ``ct``, an (N, M) array.
    """

    rows: int = TILE_ROWS
    vectors: int = 2
    scalar: bool = False
    a_transposed: bool = False
    init: str = "load"
    epilogue: str = "none"
    store_c: bool = True
    store_t: bool = False


def _tile_intrinsic(spec: _Tile) -> Any:
    """The intrinsic ``tile(a, b, c, m, n, aux, ct)`` of one :class:`_Tile` variant.

    It computes ``t = init + a[m:m+r] @ b[:, n:n+w]`` for ``r = spec.rows`` rows and ``w``
    columns (``spec.vectors`` SIMD vectors of the arrays' dtype, or one column if
    ``spec.scalar``), one fused multiply-add per k in order, applies the epilogue and
    stores it. ``a`` (M, K), ``b`` (K, N) and ``c`` (M, N) (and ``aux``, ``ct`` when the
    variant uses them) are C-contiguous arrays of one float dtype; the tile must lie inside
    ``c`` (the caller's loops make sure; nothing is checked at run time). Unused ``aux`` and
    ``ct`` may be any such array (``c`` itself).
    """

    @intrinsic
    def tile(typingctx: Any, a: Any, b: Any, c: Any, m: Any, n: Any, aux: Any, ct: Any) -> Any:
        arrays = (a, b, c, ct)
        if not all(isinstance(x, types.Array) and x.ndim == 2 and x.layout == "C" for x in arrays):
            raise TypingError("tile needs C-contiguous 2-d arrays")
        if not (isinstance(aux, types.Array) and aux.layout == "C"):
            raise TypingError("tile needs a C-contiguous aux array")
        if not (
            a.dtype == b.dtype == c.dtype == aux.dtype == ct.dtype
            and a.dtype in (types.float32, types.float64)
        ):
            raise TypingError("tile needs float32 or float64 arrays of one dtype")
        signature = types.void(a, b, c, m, n, aux, ct)

        def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            a_value, b_value, c_value, m_value, n_value, aux_value, ct_value = args
            a_array = context.make_array(sig.args[0])(context, builder, a_value)
            b_array = context.make_array(sig.args[1])(context, builder, b_value)
            c_array = context.make_array(sig.args[2])(context, builder, c_value)
            aux_array = context.make_array(sig.args[5])(context, builder, aux_value)
            ct_array = context.make_array(sig.args[6])(context, builder, ct_value)
            dtype = sig.args[0].dtype
            lanes = 1 if spec.scalar else _lanes(dtype)
            element = context.get_value_type(dtype)
            vector = element if spec.scalar else ir.VectorType(element, lanes)
            index = ir.IntType(64)
            align = 4 if dtype == types.float32 else 8
            bits = 32 if dtype == types.float32 else 64
            suffix = f"f{bits}" if spec.scalar else f"v{lanes}f{bits}"
            fma = cgutils.get_or_insert_function(  # type: ignore[no-untyped-call]
                builder.module, ir.FunctionType(vector, [vector] * 3), f"llvm.fma.{suffix}"
            )
            row0 = context.cast(builder, m_value, sig.args[3], types.int64)
            col0 = context.cast(builder, n_value, sig.args[4], types.int64)
            a_stride = builder.extract_value(a_array.shape, 1)
            k_size = builder.extract_value(a_array.shape, 0 if spec.a_transposed else 1)
            b_stride = builder.extract_value(b_array.shape, 1)
            c_stride = builder.extract_value(c_array.shape, 1)
            ct_stride = builder.extract_value(ct_array.shape, 1)
            zero = (
                ir.Constant(element, 0.0)
                if spec.scalar
                else ir.Constant(vector, [ir.Constant(element, 0.0)] * lanes)
            )

            def constant(value: int) -> Any:
                return ir.Constant(index, value)

            def vector_at(data: Any, offset: Any) -> Any:
                pointer = builder.gep(data, [offset])
                return pointer if spec.scalar else builder.bitcast(pointer, vector.as_pointer())

            undefined = ir.Constant(vector, ir.Undefined)
            lane0 = ir.Constant(ir.IntType(32), 0)

            def splat(scalar: Any) -> Any:
                if spec.scalar:
                    return scalar
                broadcast = ir.Constant(ir.VectorType(ir.IntType(32), lanes), [0] * lanes)
                return builder.shuffle_vector(
                    builder.insert_element(undefined, scalar, lane0), undefined, broadcast
                )

            def c_offset(i: int, j: int, stride: Any) -> Any:
                row = builder.mul(builder.add(row0, constant(i)), stride)
                return builder.add(row, builder.add(col0, constant(j * lanes)))

            accumulators = []
            for i in range(spec.rows):
                for j in range(spec.vectors):
                    slot = cgutils.alloca_once(builder, vector)  # type: ignore[no-untyped-call]
                    if spec.init == "load":
                        start = builder.load(
                            vector_at(c_array.data, c_offset(i, j, c_stride)), align=align
                        )
                    elif spec.init == "bias":
                        row = builder.add(row0, constant(i))
                        start = splat(builder.load(builder.gep(aux_array.data, [row])))
                    else:
                        start = zero
                    builder.store(start, slot)
                    accumulators.append(slot)
            a_rows = [builder.add(row0, constant(i)) for i in range(spec.rows)]
            if not spec.a_transposed:
                a_rows = [builder.mul(row, a_stride) for row in a_rows]
            with cgutils.for_range(builder, k_size) as loop:
                k = loop.index
                b_row = builder.add(builder.mul(k, b_stride), col0)
                b_vectors = [
                    builder.load(
                        vector_at(b_array.data, builder.add(b_row, constant(j * lanes))),
                        align=align,
                    )
                    for j in range(spec.vectors)
                ]
                k_row = builder.mul(k, a_stride)
                for i in range(spec.rows):
                    if spec.a_transposed:
                        at = builder.add(k_row, a_rows[i])
                    else:
                        at = builder.add(a_rows[i], k)
                    scalar = builder.load(builder.gep(a_array.data, [at]))
                    broadcast = splat(scalar)
                    for j in range(spec.vectors):
                        slot = accumulators[i * spec.vectors + j]
                        builder.store(
                            builder.call(fma, [broadcast, b_vectors[j], builder.load(slot)]), slot
                        )
            values = []
            for i in range(spec.rows):
                for j in range(spec.vectors):
                    value = builder.load(accumulators[i * spec.vectors + j])
                    if spec.epilogue == "relu":
                        value = builder.select(builder.fcmp_ordered("<=", value, zero), zero, value)
                    elif spec.epilogue == "mask":
                        mask = builder.load(
                            vector_at(aux_array.data, c_offset(i, j, c_stride)), align=align
                        )
                        value = builder.select(builder.fcmp_ordered("<=", mask, zero), zero, value)
                    values.append(value)
                    if spec.store_c:
                        pointer = vector_at(c_array.data, c_offset(i, j, c_stride))
                        builder.store(value, pointer, align=align)
            if spec.store_t:
                place = (row0, col0, ct_stride, ct_array.data)
                _store_transposed(builder, spec, values, (lanes, element, align), place)
            return context.get_dummy_value()

        return signature, codegen

    return tile


def _store_transposed(
    builder: Any, spec: _Tile, values: list[Any], kind: tuple[int, Any, int], place: tuple[Any, ...]
) -> None:
    """Store a tile's ``values`` (row-major: row i, vector j) transposed into ``ct``.

    Column ``n + j*lanes + l`` of the tile becomes row ``n + j*lanes + l`` of ``ct``, its
    ``spec.rows`` values contiguous from column ``m``: one vector store per column when the
    tile has :data:`TILE_ROWS` rows, scalar stores otherwise. ``kind`` is (lanes, LLVM
    element type, alignment), ``place`` (first row m, first column n, row stride of ``ct``,
    data pointer of ``ct``).
    """
    index = ir.IntType(64)
    lanes, element, align = kind
    row0, col0, ct_stride, ct_data = place
    group = ir.VectorType(element, spec.rows)
    for j in range(spec.vectors):
        for lane in range(lanes):
            column = builder.add(col0, ir.Constant(index, j * lanes + lane))
            start = builder.add(builder.mul(column, ct_stride), row0)
            parts = []
            for i in range(spec.rows):
                value = values[i * spec.vectors + j]
                if not spec.scalar:
                    value = builder.extract_element(value, ir.Constant(ir.IntType(32), lane))
                parts.append(value)
            if spec.rows == TILE_ROWS:
                packed = ir.Constant(group, ir.Undefined)
                for i, part in enumerate(parts):
                    packed = builder.insert_element(packed, part, ir.Constant(ir.IntType(32), i))
                pointer = builder.bitcast(builder.gep(ct_data, [start]), group.as_pointer())
                builder.store(packed, pointer, align=align)
            else:
                for i, part in enumerate(parts):
                    offset = builder.add(start, ir.Constant(index, i))
                    builder.store(part, builder.gep(ct_data, [offset]), align=align)


_tile_two = _tile_intrinsic(_Tile(vectors=2))
_tile_one = _tile_intrinsic(_Tile(vectors=1))


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _remaining_rows(a: Any, b: Any, c: Any, first: int) -> None:
    """``c[first:] += a[first:] @ b``: four k at a time, the inner loop over contiguous N."""
    m_size, k_size = a.shape
    n_size = b.shape[1]
    for m in range(first, m_size):
        k = 0
        while k + 4 <= k_size:
            a0, a1, a2, a3 = a[m, k], a[m, k + 1], a[m, k + 2], a[m, k + 3]
            for n in range(n_size):
                c[m, n] += a0 * b[k, n] + a1 * b[k + 1, n] + a2 * b[k + 2, n] + a3 * b[k + 3, n]
            k += 4
        while k < k_size:
            a0 = a[m, k]
            for n in range(n_size):
                c[m, n] += a0 * b[k, n]
            k += 1


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def accumulate_product(a: Any, b: Any, c: Any) -> None:
    """``c += a @ b`` for C-contiguous (M, K), (K, N) and (M, N) arrays of one float dtype.

    Blocks of 4 rows go through register tiles two vectors wide, then one vector wide, then
    column by column; the last ``M % 4`` rows through :func:`_remaining_rows`.
    """
    m_size, k_size = a.shape
    n_size = b.shape[1]
    lanes = 8 if a.itemsize == 4 else 4
    rows_end = m_size - m_size % TILE_ROWS
    two_end = n_size - n_size % (2 * lanes)
    one_end = n_size - n_size % lanes
    for m in range(0, rows_end, TILE_ROWS):
        for n in range(0, two_end, 2 * lanes):
            _tile_two(a, b, c, m, n, c, c)
        if one_end > two_end:
            _tile_one(a, b, c, m, two_end, c, c)
        if n_size > one_end:
            for i in range(m, m + TILE_ROWS):
                for k in range(k_size):
                    value = a[i, k]
                    for n in range(one_end, n_size):
                        c[i, n] += value * b[k, n]
    _remaining_rows(a, b, c, rows_end)


# The fused products of the fits: the same sums as accumulate_product (one fused
# multiply-add per k, in order, from the same start), with the bias, the ReLU, its
# derivative's mask and the transposes done on the tile in registers instead of in separate
# passes over memory.
_DENSE = _Tile(init="bias", epilogue="relu")
_dense_two = _tile_intrinsic(_DENSE)
_dense_one = _tile_intrinsic(replace(_DENSE, vectors=1))
_dense_column = _tile_intrinsic(replace(_DENSE, vectors=1, scalar=True))
_BACK = _Tile(a_transposed=True, init="zero", epilogue="mask", store_t=True)
_back_two = _tile_intrinsic(_BACK)
_back_one = _tile_intrinsic(replace(_BACK, vectors=1))
_back_column = _tile_intrinsic(replace(_BACK, vectors=1, scalar=True))
_back_two_row = _tile_intrinsic(replace(_BACK, rows=1))
_back_one_row = _tile_intrinsic(replace(_BACK, rows=1, vectors=1))
_back_column_row = _tile_intrinsic(replace(_BACK, rows=1, vectors=1, scalar=True))
_GRADIENT = _Tile(init="zero", store_c=False, store_t=True)
_gradient_two = _tile_intrinsic(_GRADIENT)
_gradient_one = _tile_intrinsic(replace(_GRADIENT, vectors=1))
_gradient_column = _tile_intrinsic(replace(_GRADIENT, vectors=1, scalar=True))
_gradient_two_row = _tile_intrinsic(replace(_GRADIENT, rows=1))
_gradient_one_row = _tile_intrinsic(replace(_GRADIENT, rows=1, vectors=1))
_gradient_column_row = _tile_intrinsic(replace(_GRADIENT, rows=1, vectors=1, scalar=True))
#: Rows of the tall one-vector tile, for a last vector of columns (40 float32 columns).
_TALL = 8
_gradient_tall = _tile_intrinsic(replace(_GRADIENT, rows=_TALL, vectors=1))


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _column_ends(n_size: int, itemsize: int) -> tuple[int, int]:
    """Where the two-vector tiles end and where the one-vector tile ends, for N columns."""
    lanes = 8 if itemsize == 4 else 4
    return n_size - n_size % (2 * lanes), n_size - n_size % lanes


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def dense_relu_product(a: Any, b: Any, c: Any, bias: Any) -> None:
    """``c = relu(bias[:, None] + a @ b)`` (a value ``<= 0`` becomes 0), one pass.

    ``a`` (M, K), ``b`` (K, N), ``c`` (M, N) and ``bias`` (M,) are C-contiguous arrays of one
    float dtype. The same numbers as filling ``c`` with the bias, :func:`accumulate_product`
    and the ReLU in turn.
    """
    m_size, n_size = c.shape
    rows_end = m_size - m_size % TILE_ROWS
    two_end, one_end = _column_ends(n_size, a.itemsize)
    lanes = 8 if a.itemsize == 4 else 4
    for m in range(0, rows_end, TILE_ROWS):
        for n in range(0, two_end, 2 * lanes):
            _dense_two(a, b, c, m, n, bias, c)
        if one_end > two_end:
            _dense_one(a, b, c, m, two_end, bias, c)
        for n in range(one_end, n_size):
            _dense_column(a, b, c, m, n, bias, c)
    if rows_end < m_size:  # the last rows as accumulate_product sums them
        for m in range(rows_end, m_size):
            for n in range(n_size):
                c[m, n] = bias[m]
        _remaining_rows(a, b, c, rows_end)
        zero = c[:0, :0].sum()
        for m in range(rows_end, m_size):
            for n in range(n_size):
                if c[m, n] <= 0.0:
                    c[m, n] = zero


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def masked_back_product(
    weights: Any, delta_t: Any, delta: Any, mask_t: Any, out_t: Any, out: Any, scratch: Any
) -> None:
    """One layer's backward step of the deltas, in both layouts.

    ``out = where(mask_t.T <= 0, 0, delta @ weights)`` (rows, K) and ``out_t`` its
    transpose (K, rows), from ``weights`` (J, K), the layer above's deltas ``delta``
    (rows, J) and ``delta_t`` (J, rows), and ``mask_t`` (K, rows) (the layer's inputs: ReLU'
    is 0 where they are ``<= 0``). ``scratch`` is (rows, K), overwritten. Each sum is the
    one :func:`accumulate_product` makes of ``delta @ weights``, bit for bit: the tiles run
    over the transposed product ``weights.T @ delta_t`` (``weights`` read transposed), the
    last ``rows % 4`` rows as :func:`accumulate_product` sums them.
    """
    m_size, n_size = out_t.shape
    rows_end = m_size - m_size % TILE_ROWS
    two_end, one_end = _column_ends(n_size, out.itemsize)
    lanes = 8 if out.itemsize == 4 else 4
    for m in range(0, rows_end, TILE_ROWS):
        for n in range(0, two_end, 2 * lanes):
            _back_two(weights, delta_t, out_t, m, n, mask_t, out)
        if one_end > two_end:
            _back_one(weights, delta_t, out_t, m, two_end, mask_t, out)
        for n in range(one_end, n_size):
            _back_column(weights, delta_t, out_t, m, n, mask_t, out)
    for m in range(rows_end, m_size):
        for n in range(0, two_end, 2 * lanes):
            _back_two_row(weights, delta_t, out_t, m, n, mask_t, out)
        if one_end > two_end:
            _back_one_row(weights, delta_t, out_t, m, two_end, mask_t, out)
        for n in range(one_end, n_size):
            _back_column_row(weights, delta_t, out_t, m, n, mask_t, out)
    first = n_size - n_size % TILE_ROWS  # sample rows that accumulate_product sums apart
    if first < n_size:
        for i in range(first, n_size):
            for k in range(m_size):
                scratch[i, k] = 0
        _remaining_rows(delta, weights, scratch, first)
        zero = out[:0, :0].sum()
        for i in range(first, n_size):
            for k in range(m_size):
                value = scratch[i, k]
                if mask_t[k, i] <= 0.0:
                    value = zero
                out[i, k] = value
                out_t[k, i] = value


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def transposed_weight_gradient(inputs_t: Any, delta: Any, gradient: Any) -> None:
    """``gradient = (inputs_t @ delta).T``: a layer's weight gradient (J, K), overwritten.

    ``inputs_t`` (K, rows) are the layer's inputs feature-major, ``delta`` (rows, J) the
    deltas of its outputs batch-major. Each entry is the sum that
    ``accumulate_product(delta.T, inputs_t.T, gradient)`` makes from zero when J is a
    multiple of 4 (the caller keeps that path otherwise): one fused multiply-add per sample,
    in order.
    """
    m_size, n_size = inputs_t.shape[0], delta.shape[1]
    rows_end = m_size - m_size % TILE_ROWS
    two_end, one_end = _column_ends(n_size, delta.itemsize)
    lanes = 8 if delta.itemsize == 4 else 4
    tall_end = m_size - m_size % _TALL if one_end > two_end else 0
    for m in range(0, tall_end, _TALL):  # the last vector of columns, 8 rows at a time
        _gradient_tall(inputs_t, delta, gradient, m, two_end, gradient, gradient)
    for m in range(0, rows_end, TILE_ROWS):
        for n in range(0, two_end, 2 * lanes):
            _gradient_two(inputs_t, delta, gradient, m, n, gradient, gradient)
        if one_end > two_end and m >= tall_end:
            _gradient_one(inputs_t, delta, gradient, m, two_end, gradient, gradient)
        for n in range(one_end, n_size):
            _gradient_column(inputs_t, delta, gradient, m, n, gradient, gradient)
    for m in range(rows_end, m_size):
        for n in range(0, two_end, 2 * lanes):
            _gradient_two_row(inputs_t, delta, gradient, m, n, gradient, gradient)
        if one_end > two_end:
            _gradient_one_row(inputs_t, delta, gradient, m, two_end, gradient, gradient)
        for n in range(one_end, n_size):
            _gradient_column_row(inputs_t, delta, gradient, m, n, gradient, gradient)
