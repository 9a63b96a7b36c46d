"""The compiled singular values (one-sided Jacobi) against LAPACK, closed forms, and themselves one matrix at a time."""

from __future__ import annotations

import numpy as np
import pytest

from distributors.geometry.primary_sets import primary_sets
from distributors.kernels.geometry.singular_values import LANES, set_singular_values, singular_values
from distributors.methods.paper.weighted_average import EXACTLY_SINGULAR

EPS = np.finfo(np.float64).eps


def _hostile(rng: np.random.Generator, count: int, size: int) -> np.ndarray:
    """Random d × d matrices with exactly singular, nearly singular and badly scaled ones among them."""
    matrices = rng.normal(size=(count, size, size))
    matrices[::7, 1] = 2.0 * matrices[::7, 0]  # a repeated row: exactly singular
    matrices[3::11, -1] = matrices[3::11, 0] + 1e-9 * matrices[3::11, 1]  # nearly singular
    matrices[5::13] *= 10.0 ** rng.uniform(-150, 150, size=(len(matrices[5::13]), 1, 1))
    matrices[6::17, :, 0] *= 1e-6  # one small column
    matrices[8::19] = np.round(matrices[8::19])  # integer entries: ties and exact zeros
    return matrices


@pytest.mark.parametrize("size", [2, 3, 4, 5, 6])
def test_the_singular_values_are_lapacks_to_a_few_eps_of_the_largest(size):
    matrices = _hostile(np.random.default_rng(size), 3 * LANES + 5, size)
    ours, lapack = singular_values(matrices), np.linalg.svd(matrices, compute_uv=False)
    assert ours.shape == lapack.shape and (np.diff(ours, axis=1) <= 0).all()
    assert (np.abs(ours - lapack).max(axis=1) <= 4 * size * EPS * lapack[:, 0]).all()


@pytest.mark.parametrize("size", [3, 4, 6])
def test_orthogonal_columns_give_their_norms(size):
    """A permuted, signed diagonal matrix has orthogonal columns: no rotation, σ = the |entries| sorted (to the
    rounding of dividing by max|A| and multiplying back)."""
    rng = np.random.default_rng(10 + size)
    entries = rng.uniform(0.1, 10.0, size=(40, size)) * rng.choice([-1.0, 1.0], size=(40, size))
    matrices = np.zeros((40, size, size))
    for n in range(40):
        matrices[n, rng.permutation(size), np.arange(size)] = entries[n]
    np.testing.assert_allclose(singular_values(matrices), -np.sort(-np.abs(entries), axis=1), rtol=4 * EPS, atol=0)


def test_two_by_two_matches_the_closed_form():
    """σ² of a 2 × 2 matrix are the roots of σ⁴ − ‖A‖_F² σ² + det² = 0."""
    matrices = np.random.default_rng(3).normal(size=(200, 2, 2))
    frobenius = (matrices**2).sum(axis=(1, 2))
    det = np.linalg.det(matrices)
    root = np.sqrt(frobenius**2 - 4 * det**2)
    largest = np.sqrt((frobenius + root) / 2)
    smallest = np.abs(det) / largest
    np.testing.assert_allclose(singular_values(matrices), np.stack([largest, smallest], axis=1), rtol=1e-13)


@pytest.mark.parametrize("count", [0, 1, LANES - 1, LANES, LANES + 1, 2 * LANES + 3])
def test_each_matrix_gets_the_numbers_it_gets_alone(count):
    """Matrices share a block of lanes, and each block sweeps until its slowest one converges: every matrix's σ are
    still those of rotating it alone, to the bit."""
    matrices = _hostile(np.random.default_rng(count), count, 4)
    batch = singular_values(matrices)
    assert batch.shape == (count, 4)
    for n in range(count):
        np.testing.assert_array_equal(batch[n], singular_values(matrices[n : n + 1])[0])


def test_exactly_singular_sets_stay_at_rounding_level():
    """A set with a repeated row has σ_min/σ_max at rounding level, below the exactly-singular floor, whatever its scale."""
    rng = np.random.default_rng(4)
    for size in (3, 4, 6):
        matrices = rng.normal(size=(100, size, size))
        matrices[:, -1] = matrices[:, 0] * rng.uniform(0.5, 2.0, size=(100, 1))
        matrices *= 10.0 ** rng.uniform(-100, 100, size=(100, 1, 1))
        sigma = singular_values(matrices)
        assert (sigma[:, -1] / sigma[:, 0] <= EXACTLY_SINGULAR).all()
        assert (sigma[:, -2] / sigma[:, 0] > 1e-6).all()  # the other σ are the matrix's, not noise


def test_non_finite_and_zero_matrices_and_bad_shapes():
    matrices = np.random.default_rng(5).normal(size=(5, 3, 3))
    matrices[1, 0, 2] = np.nan
    matrices[2, 1, 1] = -np.inf
    matrices[3] = 0.0
    sigma = singular_values(matrices)
    assert np.isnan(sigma[1:3]).all() and (sigma[3] == 0).all() and np.isfinite(sigma[[0, 4]]).all()
    assert singular_values(matrices.reshape(5, 1, 3, 3)).shape == (5, 1, 3)
    with pytest.raises(ValueError, match=r"got shape \(4, 3, 2\)"):
        singular_values(np.ones((4, 3, 2)))


@pytest.mark.parametrize("shape", [(4, 3), (8, 4), (9, 6)])
def test_the_sets_gathered_in_the_kernel_are_the_copied_sets(shape):
    """σ of every Γ_S read through the set's rows: the numbers of the same kernel on the copied Γ_S, to the bit, and
    LAPACK's to a few eps."""
    gamma = _hostile(np.random.default_rng(sum(shape)), 37, shape[0])[:, :, : shape[1]].copy()
    sets = primary_sets(*shape)
    gathered = set_singular_values(gamma, sets)
    assert gathered.shape == (37, len(sets), shape[1])
    np.testing.assert_array_equal(gathered, singular_values(gamma[:, sets]))
    lapack = np.linalg.svd(gamma[:, sets], compute_uv=False)
    assert (np.abs(gathered - lapack).max(axis=-1) <= 4 * shape[1] * EPS * lapack[..., 0]).all()
    size = shape[1]
    with pytest.raises(ValueError, match=f"rows outside 0 … {size}: 2 … {size + 1}"):
        set_singular_values(gamma[:, : size + 1], np.arange(size)[None] + 2)
    with pytest.raises(ValueError, match=r"got shapes \(3, 4\) and"):
        set_singular_values(np.ones((3, 4)), sets)
