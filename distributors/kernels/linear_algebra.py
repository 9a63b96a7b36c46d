"""Small dense linear algebra for the compiled kernels: Gaussian elimination, back substitution and Cholesky, in place."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def eliminate(matrix, vector):
    """Gaussian elimination with partial pivoting, in place (matrix → U, vector → L⁻¹Pv); returns det(matrix).

    Stops at an exactly zero pivot (the determinant is then 0).
    """
    size = vector.shape[0]
    det = 1.0
    for column in range(size):
        pivot = column
        for row in range(column + 1, size):
            if abs(matrix[row, column]) > abs(matrix[pivot, column]):
                pivot = row
        if pivot != column:
            for k in range(size):
                matrix[column, k], matrix[pivot, k] = matrix[pivot, k], matrix[column, k]
            vector[column], vector[pivot] = vector[pivot], vector[column]
            det = -det
        det *= matrix[column, column]
        if matrix[column, column] == 0.0:
            return 0.0
        for row in range(column + 1, size):
            factor = matrix[row, column] / matrix[column, column]
            for k in range(column, size):
                matrix[row, k] -= factor * matrix[column, k]
            vector[row] -= factor * vector[column]
    return det


@njit(cache=True, nogil=True, inline="always")
def back_substitute(matrix, vector, out):
    """out = U⁻¹ vector for the upper triangle U that :func:`eliminate` left in ``matrix``."""
    size = vector.shape[0]
    for row in range(size - 1, -1, -1):
        total = vector[row]
        for k in range(row + 1, size):
            total -= matrix[row, k] * out[k]
        out[row] = total / matrix[row, row]


@njit(cache=True, nogil=True, inline="always")
def solve_small(matrix, vector, out):
    """out = matrix⁻¹ vector (matrix and vector are overwritten); NaN if the matrix is exactly singular."""
    if eliminate(matrix, vector) == 0.0:
        out[:] = np.nan
        return
    back_substitute(matrix, vector, out)


@njit(cache=True, nogil=True, inline="always")
def cholesky_in_place(matrix, size, shift):
    """The lower Cholesky factor of ``matrix[:size, :size]`` − ``shift``·I, in place (the lower triangle is read);
    False at the first pivot that is not positive."""
    for j in range(size):
        pivot = matrix[j, j] - shift
        for k in range(j):
            pivot -= matrix[j, k] * matrix[j, k]
        if not pivot > 0.0:
            return False
        root = np.sqrt(pivot)
        matrix[j, j] = root
        for i in range(j + 1, size):
            total = matrix[i, j]
            for k in range(j):
                total -= matrix[i, k] * matrix[j, k]
            matrix[i, j] = total / root
    return True


@njit(cache=True, nogil=True, inline="always")
def cholesky_substitute(factor, vector, out):
    """out = (L Lᵀ)⁻¹ vector for the lower Cholesky factor L that :func:`cholesky_in_place` left in ``factor``."""
    size = vector.shape[0]
    for i in range(size):  # L z = v
        total = vector[i]
        for k in range(i):
            total -= factor[i, k] * out[k]
        out[i] = total / factor[i, i]
    for i in range(size - 1, -1, -1):  # Lᵀ y = z
        total = out[i]
        for k in range(i + 1, size):
            total -= factor[k, i] * out[k]
        out[i] = total / factor[i, i]
