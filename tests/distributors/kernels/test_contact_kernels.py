"""The compiled helpers of the prepared contact calls against their numpy references (distributors.kernels.contact)."""

from __future__ import annotations

import numpy as np
import pytest

from distributors.geometry.cones import FrictionCones, cone_scale, cone_violations, pyramid_rows
from distributors.kernels import contact
from distributors.methods.contact.socp import conic_data


def random_cones(rng, count=3, n_actuators=9, offsets=True):
    normals = rng.normal(size=(1, count, 3))
    normals[0, 0] = [0.95, 0.1, 0.0]  # near x̂: the other tangent rule
    return FrictionCones(
        rng.normal(size=(1, count, 3, n_actuators)),
        normals,
        rng.uniform(0.3, 1.2, count),
        rng.uniform(0, 0.2, count),
        rng.normal(size=(1, count, 3)) if offsets else None,
    )


def offsets_of(cones):
    return cones.offset_rows(0).copy()


@pytest.mark.parametrize("seed", range(5))
def test_frames_are_the_tangents_of_the_cones(seed):
    cones = random_cones(np.random.default_rng(seed))
    axes = np.empty((cones.count, 3, 3))
    contact.contact_frames(cones.normals[0], axes)
    first, second = cones.tangents()
    np.testing.assert_allclose(axes[:, 0], cones.normals[0], atol=1e-15)
    np.testing.assert_allclose(axes[:, 1], first[0], atol=1e-14)
    np.testing.assert_allclose(axes[:, 2], second[0], atol=1e-14)


@pytest.mark.parametrize("seed", range(5))
def test_conic_rows_are_those_of_conic_data(seed):
    rng = np.random.default_rng(seed)
    n_actuators, task_dim = 9, 6
    cones = random_cones(rng)
    gamma, wrench = rng.normal(size=(n_actuators, task_dim)), rng.normal(size=task_dim)
    upper, lower = rng.uniform(1, 2, n_actuators), -rng.uniform(1, 2, n_actuators)
    upper[2], lower[4] = np.inf, -np.inf
    upper_index, lower_index = np.flatnonzero(np.isfinite(upper)), np.flatnonzero(np.isfinite(lower))
    matrix_ref, right_ref, kinds = conic_data(gamma[None], wrench[None], lower[None], upper[None], cones, 0)
    matrix, right = np.zeros_like(matrix_ref), np.zeros_like(right_ref)
    start = task_dim
    for index, sign in ((upper_index, 1.0), (lower_index, -1.0)):  # the ±1 entries the caller writes once
        matrix[start + np.arange(index.size), index] = sign
        start += index.size
    axes = np.empty((cones.count, 3, 3))

    def fill(gamma_scale: float, wrench_scale: float, into: np.ndarray, right: np.ndarray) -> None:
        contact.fill_conic(gamma, wrench, gamma_scale, wrench_scale, upper_index, upper, lower_index, lower,
                           cones.force_maps[0], cones.normals[0], offsets_of(cones), cones.friction, cones.min_normal,
                           axes, start, start + cones.count, into, right)  # fmt: skip

    fill(1.0, 1.0, matrix, right)
    np.testing.assert_allclose(matrix, matrix_ref, atol=1e-13)
    np.testing.assert_allclose(right, right_ref, atol=1e-13)
    # at another scale: Γ/a, w/b and every bound times a/b
    scaled_matrix, scaled_right = matrix.copy(), right.copy()
    fill(4.0, 0.5, scaled_matrix, scaled_right)
    np.testing.assert_allclose(scaled_matrix[:task_dim], matrix_ref[:task_dim] / 4.0, atol=1e-13)
    np.testing.assert_allclose(scaled_right[:task_dim], right_ref[:task_dim] / 0.5, atol=1e-13)
    np.testing.assert_allclose(scaled_right[task_dim:], right_ref[task_dim:] * 8.0, atol=1e-12)


@pytest.mark.parametrize("facets", [3, 4, 8])
def test_pyramid_rows_are_those_of_pyramid_rows(facets):
    rng = np.random.default_rng(facets)
    n_actuators, task_dim = 9, 6
    cones = random_cones(rng)
    gamma, wrench = rng.normal(size=(n_actuators, task_dim)), rng.normal(size=task_dim)
    upper, lower = np.full(n_actuators, 1.5), np.full(n_actuators, -np.inf)
    rows_ref, right_ref = pyramid_rows(cones, facets)
    general = task_dim + rows_ref.shape[1]
    matrix, high, low = np.zeros((general, n_actuators)), np.zeros(n_actuators + general), np.zeros(n_actuators + general)
    axes = np.empty((cones.count, 3, 3))
    contact.fill_pyramid(gamma, wrench, 1.0, 1.0, upper, lower, cones.force_maps[0], cones.normals[0], offsets_of(cones),
                         cones.friction, cones.min_normal, facets, axes, matrix, high, low, 1e30)  # fmt: skip
    np.testing.assert_allclose(matrix[:task_dim], gamma.T, atol=1e-15)
    np.testing.assert_allclose(matrix[task_dim:], rows_ref[0], atol=1e-13)
    np.testing.assert_allclose(high[n_actuators + task_dim :], right_ref[0], atol=1e-13)
    np.testing.assert_allclose(high[:n_actuators], upper)
    assert (low[:n_actuators] == -1e30).all()
    np.testing.assert_allclose(high[n_actuators : n_actuators + task_dim], wrench)


@pytest.mark.parametrize("seed", range(8))
def test_cone_excess_is_cone_violations(seed):
    rng = np.random.default_rng(seed)
    cones = random_cones(rng, offsets=seed % 2 == 0)
    torques = rng.normal(size=9)
    violation, scale = contact.cone_excess(
        cones.force_maps[0], cones.normals[0], offsets_of(cones), cones.friction, cones.min_normal, torques
    )
    assert max(violation, 0.0) == pytest.approx(float(cone_violations(cones, torques[None])[0]), abs=1e-13)
    assert scale == pytest.approx(float(cone_scale(cones, torques[None])[0]), abs=1e-13)
    torques[3] = np.nan
    assert np.isnan(
        contact.cone_excess(cones.force_maps[0], cones.normals[0], offsets_of(cones), cones.friction, cones.min_normal, torques)[0]
    )


def test_pyramid_kkt_accepts_the_optimum_and_refuses_a_wrong_sign():
    """min ½x² s.t. x ≥ 1 (a lower side): x = 1 with λ = −1 (daqp: x + λ = 0); λ = +1 claims an upper side."""
    matrix = np.zeros((0, 1))
    high, low = np.array([1e30]), np.array([1.0])
    assert contact.pyramid_kkt(np.array([1.0]), np.array([-1.0]), matrix, high, low, 0, 1e-6, 1e30)
    assert not contact.pyramid_kkt(np.array([1.0]), np.array([1.0]), matrix, high, low, 0, 1e-6, 1e30)
    assert not contact.pyramid_kkt(np.array([2.0]), np.array([-2.0]), matrix, high, low, 0, 1e-6, 1e30)  # not active
