"""``mu`` and ``mu2`` at d ≥ 3 keep their fast path where a primary set is nearly singular (the limit form of eq. 14),
as on the real robots, where two joints of one finger make such a set at every pose."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import distributors
from distributors.prepared.call import FAST


def nearly_singular_gamma(rng, tilt: float) -> np.ndarray:
    """Γ (6, 3) whose rows 0 and 1 are parallel up to ``tilt``: every set holding both is nearly singular."""
    gamma = rng.normal(size=(6, 3))
    gamma[1] = gamma[0] + tilt * rng.normal(size=3)
    return gamma


def eq14(gamma: np.ndarray, wrench: np.ndarray, power: float, adjugate_of) -> np.ndarray:
    """Σ_S |det Γ_S|ᵖ u_S / Σ_S |det Γ_S|ᵖ with |det|ᵖ u_S = sign(det)|det|ᵖ⁻¹ adj(Γ_Sᵀ) w (eqs. 9, 14), where
    ``adjugate_of(A)`` gives adj(A) and det A of A = Γ_Sᵀ without dividing by a small determinant."""
    n_actuators, task_dim = gamma.shape
    total, weights = np.zeros(n_actuators), 0.0
    for members in itertools.combinations(range(n_actuators), task_dim):
        adjugate, det = adjugate_of(gamma[list(members)].T)
        if det == 0.0:
            continue
        total[list(members)] += np.sign(det) * abs(det) ** (power - 1.0) * (adjugate @ wrench)
        weights += abs(det) ** power
    return total / weights


def cross_adjugate(rows: np.ndarray) -> tuple[np.ndarray, float]:
    """adj(A) of a 3 × 3 A by the cross products of its rows, (a₂ × a₃, a₃ × a₁, a₁ × a₂) as columns, and det A by the
    triple product."""
    adjugate = np.column_stack([np.cross(rows[1], rows[2]), np.cross(rows[2], rows[0]), np.cross(rows[0], rows[1])])
    return adjugate, float(rows[0] @ np.cross(rows[1], rows[2]))


def cofactor_adjugate(matrix: np.ndarray) -> tuple[np.ndarray, float]:
    """adj(A)ᵢⱼ = (−1)ⁱ⁺ʲ det(A without row j and column i) for any d, and det A by Laplace along the first row: the
    minors of a nearly singular set are not themselves singular, so no digit is lost to a small determinant."""
    size = matrix.shape[0]
    adjugate = np.empty((size, size))
    for i in range(size):
        for j in range(size):
            adjugate[i, j] = (-1) ** (i + j) * np.linalg.det(np.delete(np.delete(matrix, j, axis=0), i, axis=1))
    return adjugate, float(matrix[0] @ adjugate[:, 0])


@pytest.mark.parametrize("name, power", [("mu", 1.0), ("mu2", 2.0)])
@pytest.mark.parametrize("tilt", [1e-9, 1e-11])  # Hadamard ratios below set_rcond = 1e-8: the limit form
def test_nearly_singular_sets_are_answered_on_the_fast_path(name, power, tilt, rng):
    method = distributors.get(name)
    call = method.prepare(6, 3, -50.0, 50.0)
    for _ in range(5):
        gamma, wrench = nearly_singular_gamma(rng, tilt), rng.normal(size=3)
        answer = call(gamma, wrench)
        reference = method.distribute(gamma, wrench, -50.0, 50.0)
        assert answer.answered_by == FAST and answer.ok
        np.testing.assert_array_equal(answer.torques, reference.torques)  # distribute's compiled path itself
        np.testing.assert_allclose(answer.info["weights"], reference.info["weights"], rtol=0, atol=0)
        expected = eq14(gamma, wrench, power, cross_adjugate)
        np.testing.assert_allclose(answer.torques, expected, atol=1e-6 * np.abs(expected).max())
        assert np.abs(gamma.T @ answer.torques - wrench).max() <= 1e-9 * (1 + np.abs(wrench).max())


@pytest.mark.parametrize("name, power", [("mu", 1.0), ("mu2", 2.0)])
def test_the_compiled_completion_at_d_4(name, power, rng):
    """d = 4: the limit form is completed in compiled code; it equals distribute's numpy completion and eq. (14)."""
    method = distributors.get(name)
    call = method.prepare(7, 4, -50.0, 50.0)
    for _ in range(4):
        gamma, wrench = rng.normal(size=(7, 4)), rng.normal(size=4)
        gamma[1] = gamma[0] + 1e-10 * rng.normal(size=4)  # every set holding rows 0 and 1 is nearly singular
        answer = call(gamma, wrench)
        reference = method.distribute(gamma, wrench, -50.0, 50.0)
        assert answer.answered_by == FAST and answer.ok
        np.testing.assert_allclose(answer.torques, reference.torques, rtol=1e-13, atol=1e-14)
        expected = eq14(gamma, wrench, power, cofactor_adjugate)
        np.testing.assert_allclose(answer.torques, expected, atol=1e-7 * np.abs(expected).max())
