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
"""

from __future__ import annotations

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


def _tile_intrinsic(vectors: int) -> Any:
    """The intrinsic ``tile(a, b, c, m, n)``: ``c[m:m+4, n:n+w] += a[m:m+4] @ b[:, n:n+w]``.

    ``w`` is ``vectors`` SIMD vectors of the arrays' dtype; ``a`` (M, K), ``b`` (K, N) and
    ``c`` (M, N) are C-contiguous arrays of one float dtype, and the tile must lie inside
    ``c`` (the caller's loops make sure; nothing is checked at run time).
    """

    @intrinsic
    def tile(typingctx: Any, a: Any, b: Any, c: Any, m: Any, n: Any) -> Any:
        arrays = (a, b, c)
        if not all(isinstance(x, types.Array) and x.ndim == 2 and x.layout == "C" for x in arrays):
            raise TypingError("tile needs three C-contiguous 2-d arrays")
        if not (a.dtype == b.dtype == c.dtype and a.dtype in (types.float32, types.float64)):
            raise TypingError("tile needs float32 or float64 arrays of one dtype")
        signature = types.void(a, b, c, m, n)

        def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            a_value, b_value, c_value, m_value, n_value = args
            a_array = context.make_array(sig.args[0])(context, builder, a_value)
            b_array = context.make_array(sig.args[1])(context, builder, b_value)
            c_array = context.make_array(sig.args[2])(context, builder, c_value)
            dtype = sig.args[0].dtype
            lanes = _lanes(dtype)
            element = context.get_value_type(dtype)
            vector = ir.VectorType(element, lanes)
            index = ir.IntType(64)
            align = 4 if dtype == types.float32 else 8
            suffix = f"v{lanes}f{32 if dtype == types.float32 else 64}"
            fma = cgutils.get_or_insert_function(  # type: ignore[no-untyped-call]
                builder.module, ir.FunctionType(vector, [vector] * 3), f"llvm.fma.{suffix}"
            )
            row0 = context.cast(builder, m_value, sig.args[3], types.int64)
            col0 = context.cast(builder, n_value, sig.args[4], types.int64)
            k_size = builder.extract_value(a_array.shape, 1)
            b_stride = builder.extract_value(b_array.shape, 1)
            c_stride = builder.extract_value(c_array.shape, 1)

            def constant(value: int) -> Any:
                return ir.Constant(index, value)

            def vector_at(data: Any, offset: Any) -> Any:
                return builder.bitcast(builder.gep(data, [offset]), vector.as_pointer())

            c_pointers, accumulators = [], []
            for i in range(TILE_ROWS):
                row = builder.mul(builder.add(row0, constant(i)), c_stride)
                for j in range(vectors):
                    pointer = vector_at(
                        c_array.data, builder.add(row, builder.add(col0, constant(j * lanes)))
                    )
                    slot = cgutils.alloca_once(builder, vector)  # type: ignore[no-untyped-call]
                    builder.store(builder.load(pointer, align=align), slot)
                    c_pointers.append(pointer)
                    accumulators.append(slot)
            a_rows = [builder.mul(builder.add(row0, constant(i)), k_size) for i in range(TILE_ROWS)]
            undefined = ir.Constant(vector, ir.Undefined)
            lane0 = ir.Constant(ir.IntType(32), 0)
            broadcast = ir.Constant(ir.VectorType(ir.IntType(32), lanes), [0] * lanes)
            with cgutils.for_range(builder, k_size) as loop:
                k = loop.index
                b_row = builder.add(builder.mul(k, b_stride), col0)
                b_vectors = [
                    builder.load(
                        vector_at(b_array.data, builder.add(b_row, constant(j * lanes))),
                        align=align,
                    )
                    for j in range(vectors)
                ]
                for i in range(TILE_ROWS):
                    scalar = builder.load(builder.gep(a_array.data, [builder.add(a_rows[i], k)]))
                    splat = builder.shuffle_vector(
                        builder.insert_element(undefined, scalar, lane0), undefined, broadcast
                    )
                    for j in range(vectors):
                        slot = accumulators[i * vectors + j]
                        builder.store(
                            builder.call(fma, [splat, b_vectors[j], builder.load(slot)]), slot
                        )
            for pointer, slot in zip(c_pointers, accumulators, strict=True):
                builder.store(builder.load(slot), pointer, align=align)
            return context.get_dummy_value()

        return signature, codegen

    return tile


_tile_two = _tile_intrinsic(2)
_tile_one = _tile_intrinsic(1)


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
            _tile_two(a, b, c, m, n)
        if one_end > two_end:
            _tile_one(a, b, c, m, two_end)
        if n_size > one_end:
            for i in range(m, m + TILE_ROWS):
                for k in range(k_size):
                    value = a[i, k]
                    for n in range(one_end, n_size):
                        c[i, n] += value * b[k, n]
    _remaining_rows(a, b, c, rows_end)
