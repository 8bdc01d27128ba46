"""Dense linear algebra of the panel method in a fixed order (numba, single-threaded).

Threaded BLAS and LAPACK round differently with the number of threads, so the same run in a
process-pool worker and in the main process would drift apart; these kernels do not.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def matrix_columns(matrix: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """(N, K) product matrix (N, N) @ columns (N, K), single-threaded (no BLAS threads)."""
    n, k = matrix.shape[0], columns.shape[1]
    transposed = np.ascontiguousarray(columns.T)
    out = np.empty((n, k))
    for i in range(n):
        for c in range(k):
            total = 0.0
            for j in range(matrix.shape[1]):
                total += matrix[i, j] * transposed[c, j]
            out[i, c] = total
    return out


@numba.njit(cache=True)
def inverse(matrix: np.ndarray) -> np.ndarray:
    """(N, N) inverse of a square matrix by Gauss-Jordan elimination with partial pivoting.

    Single-threaded and in a fixed order, so the result does not depend on how many BLAS
    threads a process runs (a threaded LAPACK solve rounded differently in a pool worker
    than in the main process at 200 panels). Raises ZeroDivisionError if singular.
    """
    n = matrix.shape[0]
    work = matrix.copy()
    out = np.eye(n)
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(work[row, col]) > abs(work[pivot, col]):
                pivot = row
        if work[pivot, col] == 0.0:
            raise ZeroDivisionError("singular matrix")
        if pivot != col:
            for k in range(n):
                work[col, k], work[pivot, k] = work[pivot, k], work[col, k]
                out[col, k], out[pivot, k] = out[pivot, k], out[col, k]
        scale = 1.0 / work[col, col]
        for k in range(n):
            work[col, k] *= scale
            out[col, k] *= scale
        for row in range(n):
            if row == col:
                continue
            factor = work[row, col]
            if factor == 0.0:
                continue
            for k in range(n):
                work[row, k] -= factor * work[col, k]
                out[row, k] -= factor * out[col, k]
    return out
