"""The d ≥ 3 batch paths (distributors.kernels.any_d): the rank certificate never contradicts the SVD rank test, and the
minimum norm through the shared Cholesky factor equals the pseudo-inverse path, instance by instance and status by
status."""

from __future__ import annotations

import numpy as np
import pytest

from distributors.checks.rank import full_rank_mask
from distributors.kernels.rank import certified_full_rank
from distributors.methods.baselines.min_norm import MinimumNorm


def _planted(rng, count, n_actuators, task_dim, smallest):
    """Γ = U diag(1, …, 1, smallest) Vᵀ · 2^k: σ_min/σ_max = smallest exactly up to rounding, at any scale."""
    gammas = []
    for value in smallest:
        u = np.linalg.qr(rng.normal(size=(n_actuators, task_dim)))[0]
        v = np.linalg.qr(rng.normal(size=(task_dim, task_dim)))[0]
        sigma = np.r_[np.ones(task_dim - 1), value]
        gammas.append(u @ np.diag(sigma) @ v.T * 2.0 ** rng.integers(-60, 60))
    return np.array(gammas)


@pytest.mark.parametrize("shape", [(6, 3), (8, 6), (12, 6)])
def test_the_certificate_only_ever_certifies_what_the_svd_calls_full_rank(shape, rng):
    smallest = 10.0 ** rng.uniform(-18, 0, size=300)
    gamma = _planted(rng, 300, *shape, smallest)
    rcond = max(shape) * np.finfo(float).eps
    sigma = np.linalg.svd(gamma, compute_uv=False)
    by_svd = sigma[:, -1] > rcond * sigma[:, 0]
    certified = certified_full_rank(gamma, rcond)
    assert not (certified & ~by_svd).any()
    assert certified[smallest > 1e-3].all()  # well conditioned: certified, no SVD needed
    np.testing.assert_array_equal(full_rank_mask(gamma, rcond), by_svd)  # the screen keeps the SVD's verdicts


@pytest.mark.parametrize("shape", [(6, 3), (8, 4), (12, 6)])
def test_min_norm_through_the_shared_factor_equals_the_pseudo_inverse_path(shape, rng):
    count = 400
    smallest = np.where(rng.random(count) < 0.2, 10.0 ** rng.uniform(-17, -5, size=count), rng.uniform(0.1, 1, size=count))
    gamma = _planted(rng, count, *shape, smallest)
    wrench = rng.normal(size=(count, shape[1]))
    gamma[0] = np.outer(np.arange(shape[0]), np.ones(shape[1]))  # rank 1
    gamma[1, 0, 0] = np.nan
    wrench[2, 0] = np.inf
    for weights in (None, rng.uniform(0.5, 2.0, size=shape[0])):
        compiled = MinimumNorm(weights).distribute(gamma, wrench)
        reference = MinimumNorm(weights, kernel="generic").distribute(gamma, wrench)
        np.testing.assert_array_equal(compiled.status, reference.status)
        np.testing.assert_array_equal(compiled.messages, reference.messages)
        ok = reference.status == 0
        scale = np.abs(reference.torques[ok]).max(axis=1, keepdims=True)
        assert np.all(np.abs(compiled.torques[ok] - reference.torques[ok]) <= 1e-10 * np.maximum(scale, 1.0))
        assert np.nanmax(compiled.relative_residual) <= 1e-9


@pytest.mark.parametrize("name", ["mu-adjugate", "eq15-as-printed"])
@pytest.mark.parametrize("shape", [(4, 3), (6, 3), (8, 6)])
def test_eq15_through_lu_equals_the_adjugates(name, shape, rng):
    """adj(Γ_Sᵀ)w = det Γ_S · u_S: the compiled LU path against the minors (kernel='generic'), with a set made singular
    (its instance takes the adjugates), a rank-deficient Γ and a NaN."""
    import distributors

    count = 200
    gamma, wrench = rng.normal(size=(count, *shape)), rng.normal(size=(count, shape[1]))
    gamma[0] = np.outer(np.arange(shape[0]), np.ones(shape[1]))
    gamma[1, 0, 0] = np.nan
    gamma[2, 1] = 2.0 * gamma[2, 0]  # every set holding rows 1 and 2 is singular
    gamma[3, 1] = gamma[3, 0] * (1 + 1e-10)  # nearly
    compiled = distributors.get(name).distribute(gamma, wrench)
    reference = distributors.get(name, kernel="generic").distribute(gamma, wrench)
    np.testing.assert_array_equal(compiled.status, reference.status)
    ok = reference.status == 0
    scale = np.maximum(np.abs(reference.torques[ok]).max(axis=1, keepdims=True), 1.0)
    assert np.all(np.abs(compiled.torques[ok] - reference.torques[ok]) <= 1e-12 * scale)
    np.testing.assert_array_equal(compiled.info["det_signs"][ok], reference.info["det_signs"][ok])


def test_the_compiled_power_of_two_is_the_formula_of_distribute_everywhere(rng):
    """The single-instance and batch kernels scale by :func:`~distributors.kernels.instance._power_of_two` (a shortcut
    through frexp), ``distribute`` by :func:`~distributors.checks.verification.power_of_two` (2^round(log₂ v)): the same
    power for values over the whole float range, subnormals included, and for values within a few ulps of
    2^-½·2^k, where the rounding of log₂ decides, and of the edges of the band the shortcut leaves to the formula."""
    from distributors.checks.verification import power_of_two
    from distributors.kernels.instance import _power_of_two

    values = list(np.exp(rng.uniform(-744.0, 709.0, size=4000)))
    edge = 2.0**-0.5
    for exponent in range(-1070, 1024, 7):
        for offset in (0.0, 1.0000001e-12, 1.5e-12, 3e-12, 1e-11):  # on 2^-½, and just beyond the shortcut's band
            for steps in range(-4, 5):
                for sign in (-1.0, 1.0):
                    values.append(float(np.ldexp(edge + sign * offset + steps * np.spacing(edge), exponent)))
    values += [5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 0.0, np.inf, np.nan, -1.0]
    assert [_power_of_two(value) for value in values] == [power_of_two(value) for value in values]
    assert power_of_two(1.7976931348623157e308) == _power_of_two(1.7976931348623157e308) == 2.0**1023  # not ∞


@pytest.mark.parametrize("spec", ["r", "r(power=2.0)", "r(power=3.5)", "switch-r"])
@pytest.mark.parametrize("shape", [(4, 3), (6, 3), (8, 4), (8, 6)])
def test_r_by_jacobi_and_lu_equals_the_lapack_path(spec, shape, rng):
    """ρ = r_Sᵖ with the compiled singular values and LU sums against the numpy path (LAPACK's SVD and solve,
    kernel='generic'): the same statuses, sets and torques, with exactly singular sets (rows 1 and 2 dependent: their
    weights are 0), nearly singular ones (their terms in limit form), a rank-deficient Γ, a NaN and badly scaled Γ."""
    import distributors

    count = 300
    gamma, wrench = rng.normal(size=(count, *shape)), rng.normal(size=(count, shape[1]))
    gamma[0] = np.outer(np.arange(shape[0]), np.ones(shape[1]))
    gamma[1, 0, 0] = np.nan
    gamma[2::7, 1] = 2.0 * gamma[2::7, 0]
    gamma[3::11, 1] = gamma[3::11, 0] * (1 + 1e-10)
    gamma[5::13] *= 1e-120
    name, options = distributors.registry.parse_spec(spec)
    compiled = distributors.get(name, **options).distribute(gamma, wrench)
    reference = distributors.get(name, kernel="generic", **options).distribute(gamma, wrench)
    np.testing.assert_array_equal(compiled.status, reference.status)
    ok = reference.status == 0
    assert ok.sum() > 0.9 * count
    scale = np.abs(reference.torques[ok]).max(axis=1, keepdims=True)
    assert np.all(np.abs(compiled.torques[ok] - reference.torques[ok]) <= 1e-10 * scale)
    if name == "r":
        assert np.all(np.abs(compiled.info["weights"][ok] - reference.info["weights"][ok]) <= 1e-12)
        assert (compiled.info["weights"][2::7][ok[2::7]].min(axis=1) == 0).all()  # the exactly singular sets
    else:
        np.testing.assert_array_equal(compiled.info["chosen_set"][ok], reference.info["chosen_set"][ok])


@pytest.mark.parametrize("kernel", ["auto", "generic"])
def test_switch_r_resolves_ties_by_order_not_by_rounding(kernel, rng):
    """Rows e₁, e₂, e₃, −e₁ turned by a random rotation: sets {1,2,3} and {2,3,4} both have r_S = 1 exactly, which an
    SVD gets only to a few ulps; every instance must choose the first of them, with either SVD."""
    import distributors
    from distributors.geometry.primary_sets import primary_sets

    count = 400
    rotations = np.linalg.qr(rng.normal(size=(count, 3, 3)))[0]
    rows = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [-1.0, 0, 0]])
    gamma = (rows @ rotations) * rng.uniform(0.5, 2.0, size=(count, 1, 1))
    wrench = rng.normal(size=(count, 3))
    result = distributors.get("switch-r", kernel=kernel).distribute(gamma, wrench)
    assert result.all_ok()
    first = [tuple(s) for s in primary_sets(4, 3)].index((0, 1, 2))
    assert (result.info["chosen_set"] == first).all()
