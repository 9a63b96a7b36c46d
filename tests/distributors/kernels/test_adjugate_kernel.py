"""The compiled adj(Aᵀ)w (``distributors.kernels.paper.adjugate``) against cofactors, known factorisations and the SVD adjugate.

Every expected value is computed here independently of the kernel: from the cofactor definition (determinants of
minors by LAPACK), from adj(A) = det(A)·A⁻¹ where A is well conditioned, or from matrices built as U·diag(σ)·Vᵀ with
known orthogonal U, V, whose adjugate is det U · det V · V·diag(∏_{k≠i} σ_k)·Uᵀ exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from distributors.geometry.primary_sets import adjugate_by_svd
from distributors.kernels.paper.adjugate import adjugate_transpose_times

EPS = np.finfo(float).eps


def _cofactor_adjugate(matrix: np.ndarray) -> np.ndarray:
    size = matrix.shape[0]
    out = np.empty_like(matrix)
    for i in range(size):
        for j in range(size):
            minor = np.delete(np.delete(matrix, j, axis=0), i, axis=1)
            out[i, j] = (-1) ** (i + j) * (np.linalg.det(minor) if size > 1 else 1.0)
    return out


def _orthogonal(rng: np.random.Generator, count: int, size: int) -> np.ndarray:
    return np.linalg.qr(rng.normal(size=(count, size, size)))[0]


def _from_factors(rng: np.random.Generator, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Matrices U·diag(σ)·Vᵀ and their exact adjugates (up to the rounding of building them)."""
    count, size = sigma.shape
    left, right = _orthogonal(rng, count, size), _orthogonal(rng, count, size)
    matrices = np.einsum("nij,nj,nkj->nik", left, sigma, right)
    others = np.stack([np.prod(np.delete(sigma, i, axis=1), axis=1) for i in range(size)], axis=1)
    signs = np.linalg.det(left) * np.linalg.det(right)
    adjugates = signs[:, None, None] * np.einsum("nij,nj,nkj->nik", right, others, left)
    return matrices, adjugates


@pytest.mark.parametrize("size", [2, 3, 4, 5, 6, 7])
def test_equals_the_cofactor_adjugate(size: int) -> None:
    rng = np.random.default_rng(size)
    matrices = rng.normal(size=(40, size, size))
    vectors = rng.normal(size=(40, size))
    expected = np.array([_cofactor_adjugate(m).T @ v for m, v in zip(matrices, vectors)])
    got = adjugate_transpose_times(matrices, vectors)
    scale = np.abs(matrices).max() ** (size - 1) * np.abs(vectors).max()
    assert np.abs(got - expected).max() <= 50 * size**2 * EPS * scale


@pytest.mark.parametrize("size", [3, 4, 6])
def test_is_det_times_the_solve_where_well_conditioned(size: int) -> None:
    rng = np.random.default_rng(10 + size)
    matrices = rng.normal(size=(60, size, size)) + 3 * np.eye(size)
    vectors = rng.normal(size=(60, size))
    expected = np.linalg.det(matrices)[:, None] * np.linalg.solve(np.swapaxes(matrices, 1, 2), vectors[..., None])[..., 0]
    got = adjugate_transpose_times(matrices, vectors)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


@pytest.mark.parametrize("size", [4, 5, 6])
def test_nearly_and_exactly_singular_matrices_to_rounding(size: int) -> None:
    """The limit-form case: σ_min from 1e-17 to 1e-9, and exactly 0, where det·solve would lose every digit."""
    rng = np.random.default_rng(20 + size)
    sigma = np.sort(rng.uniform(0.3, 1.0, size=(200, size)), axis=1)[:, ::-1].copy()
    sigma[:, -1] = 10.0 ** rng.uniform(-17, -9, 200)
    sigma[::7, -1] = 0.0
    matrices, adjugates = _from_factors(rng, sigma)
    vectors = rng.normal(size=(200, size))
    expected = np.einsum("nji,nj->ni", adjugates, vectors)
    got = adjugate_transpose_times(matrices, vectors)
    tolerance = 20 * size**2 * EPS * np.abs(vectors).max(axis=1)  # ‖A‖ ≤ 1, ∏ σ_k ≤ 1
    assert (np.abs(got - expected).max(axis=1) <= tolerance).all()
    by_svd = np.einsum("nji,nj->ni", adjugate_by_svd(matrices), vectors)  # numpy's reference path, the same limit
    assert (np.abs(got - by_svd).max(axis=1) <= 2 * tolerance).all()


def test_rank_two_short_gives_zero() -> None:
    """Rank ≤ d − 2: every (d − 1)-minor vanishes, so adj(A) = 0 (exactly, where a pivot ahead of the last is 0)."""
    rng = np.random.default_rng(3)
    size = 5
    sigma = np.sort(rng.uniform(0.5, 1.0, size=(50, size)), axis=1)[:, ::-1].copy()
    sigma[:, -2:] = 0.0
    matrices, _ = _from_factors(rng, sigma)
    vectors = rng.normal(size=(50, size))
    assert np.abs(adjugate_transpose_times(matrices, vectors)).max() <= 100 * EPS
    exact = np.zeros((2, size, size))
    exact[0, :3, :3] = rng.normal(size=(3, 3))
    exact[1, 0] = rng.normal(size=size)
    exact[1, 1] = 2 * exact[1, 0]
    assert (adjugate_transpose_times(exact, vectors[:2]) == 0.0).all()


def test_sign_is_continuous_through_a_singular_matrix() -> None:
    """adj is a polynomial in A: along A(t) = A₀ + tE through det = 0 the numerators change by O(t), not in sign."""
    rng = np.random.default_rng(4)
    sigma = np.array([[1.0, 0.9, 0.7, 0.5, 0.0]])
    singular, _ = _from_factors(rng, sigma)
    direction = rng.normal(size=(1, 5, 5))
    vector = rng.normal(size=(1, 5))
    steps = np.array([-1e-9, -1e-12, 0.0, 1e-12, 1e-9])
    matrices = singular + steps[:, None, None] * direction
    got = adjugate_transpose_times(matrices, np.repeat(vector, 5, axis=0))
    assert np.abs(got - got[2]).max() <= 1e-7
    assert np.abs(got[2]).max() > 1e-3  # rank d − 1: the adjugate is rank one, not 0


def test_permuted_and_scaled_inputs() -> None:
    """Swapping two rows of A flips adj(Aᵀ)w's sign and permutes it; scaling A by c scales it by c^{d−1}."""
    rng = np.random.default_rng(5)
    matrices = rng.normal(size=(30, 6, 6))
    vectors = rng.normal(size=(30, 6))
    base = adjugate_transpose_times(matrices, vectors)
    swapped = matrices[:, [1, 0, 2, 3, 4, 5]]
    np.testing.assert_allclose(adjugate_transpose_times(swapped, vectors), -base[:, [1, 0, 2, 3, 4, 5]], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(adjugate_transpose_times(1e-3 * matrices, vectors), 1e-15 * base, rtol=1e-10, atol=1e-27)


def test_empty_batch_and_shape_errors() -> None:
    assert adjugate_transpose_times(np.zeros((0, 4, 4)), np.zeros((0, 4))).shape == (0, 4)
    with pytest.raises(ValueError, match=r"\(3, 4, 5\)"):
        adjugate_transpose_times(np.zeros((3, 4, 5)), np.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"\(3, 5\)"):
        adjugate_transpose_times(np.zeros((3, 4, 4)), np.zeros((3, 5)))
