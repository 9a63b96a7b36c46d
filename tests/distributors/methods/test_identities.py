"""The paper's equations against each other, and against independent computations."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import distributors
from distributors import Status
from distributors.geometry.primary_sets import (
    adjugate,
    adjugate_by_svd,
    basic_solutions,
    determinants,
    scaled_basic_solutions_by_solve,
)
from tests.conftest import no_limits, well_conditioned

QP_NAMES = [n for n in distributors.names() if n.startswith("qp")]


def eq14_by_loops(gamma: np.ndarray, wrench: np.ndarray, weight) -> np.ndarray:
    """Eq. (14) for one instance, written out with itertools and np.linalg.solve."""
    n_actuators, task_dim = gamma.shape
    total, weights = np.zeros(n_actuators), 0.0
    for subset in itertools.combinations(range(n_actuators), task_dim):
        rows = gamma[list(subset)]
        rho = weight(rows)
        if rho == 0:
            continue
        u = np.zeros(n_actuators)
        u[list(subset)] = np.linalg.solve(rows.T, wrench)
        total += rho * u
        weights += rho
    return total / weights


@pytest.mark.parametrize("shape", [(4, 2), (5, 3), (6, 3), (7, 4)])
def test_mu2_is_min_norm_by_cauchy_binet(shape, rng):
    gamma, wrench = well_conditioned(rng, 25, *shape)
    mu2 = distributors.get("mu2").distribute(gamma, wrench).torques
    min_norm = np.einsum("nrd,nd->nr", gamma, np.linalg.solve(np.einsum("nrd,nre->nde", gamma, gamma), wrench[..., None])[..., 0])
    np.testing.assert_allclose(mu2, min_norm, rtol=0, atol=1e-12 * np.abs(min_norm).max())
    np.testing.assert_allclose(
        distributors.get("min-norm").distribute(gamma, wrench).torques, min_norm, rtol=0, atol=1e-12 * np.abs(min_norm).max()
    )


@pytest.mark.parametrize("shape", [(4, 2), (6, 3)])
def test_weighted_averages_match_eq14_written_out(shape, rng):
    gamma, wrench = well_conditioned(rng, 10, *shape)
    cases = {
        "mu": lambda rows: abs(np.linalg.det(rows)),
        "r": lambda rows: 1.0 / np.linalg.cond(rows),
        "mu2": lambda rows: np.linalg.det(rows) ** 2,
    }
    for name, weight in cases.items():
        result = distributors.get(name).distribute(gamma, wrench).torques
        for k in range(len(gamma)):
            np.testing.assert_allclose(result[k], eq14_by_loops(gamma[k], wrench[k], weight), rtol=1e-10, atol=1e-12)
    cubed = distributors.get("mu", power=3).distribute(gamma, wrench).torques
    for k in range(len(gamma)):
        expected = eq14_by_loops(gamma[k], wrench[k], lambda rows: abs(np.linalg.det(rows)) ** 3)
        np.testing.assert_allclose(cubed[k], expected, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("shape", [(4, 2), (6, 3), (6, 4)])
def test_mu_adjugate_equals_mu(shape, rng):
    gamma, wrench = well_conditioned(rng, 30, *shape)
    mu = distributors.get("mu").distribute(gamma, wrench).torques
    adjugate_form = distributors.get("mu-adjugate").distribute(gamma, wrench).torques
    np.testing.assert_allclose(adjugate_form, mu, rtol=0, atol=1e-12 * np.abs(mu).max())


def test_mu_jumps_across_a_static_singularity_and_mu2_does_not():
    """μ_S u_S = sign(det Γ_S) adj(Γ_Sᵀ) w flips sign where det Γ_S crosses 0: μ jumps, μ² does not."""
    gamma = np.array([[1.0, 0.0], [0.0, 1.0], [2.0, 0.0]])  # set 1,3 singular at the tilt ε = 0
    wrench = np.array([1.0, 2.0])
    tilted = gamma[None].repeat(2, axis=0)
    tilted[0, 2, 1], tilted[1, 2, 1] = 1e-9, -1e-9
    # by hand at ε = 0: adj([[1,0],[2,0]]) = [[0,0],[-2,1]], adjᵀw = (-4, 2) on actuators 1, 3;
    # Σμ = |det Γ_12| + |det Γ_23| = 1 + 2 = 3; the jump is 2 · (-4, 0, 2) / 3
    mu = distributors.get("mu").distribute(tilted, wrench).torques
    np.testing.assert_allclose(mu[0] - mu[1], 2 * np.array([-4.0, 0.0, 2.0]) / 3, atol=1e-7)
    at_zero = distributors.get("mu").distribute(gamma, wrench).torques
    np.testing.assert_allclose(at_zero, (mu[0] + mu[1]) / 2, atol=1e-7)
    mu2 = distributors.get("mu2").distribute(tilted, wrench).torques
    np.testing.assert_allclose(mu2[0], mu2[1], atol=1e-7)
    for name in ("mu", "mu-adjugate"):
        assert distributors.get(name).distribute(tilted, wrench).all_ok()


def test_eq15_as_printed_violates_equilibrium_exactly_when_signs_mix():
    wrench = np.array([1.0, 2.0])
    angles_same_sign = np.radians([0.0, 50.0, 100.0, 150.0])  # every pairwise det sin(θj − θi) > 0
    angles_mixed = np.radians([0.0, 100.0, 50.0, 150.0])
    for angles, mixed in ((angles_same_sign, False), (angles_mixed, True)):
        gamma = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        signs = np.sign(determinants(gamma))
        assert (len(set(signs)) > 1) == mixed
        printed = distributors.get("eq15-as-printed").distribute(gamma, wrench)
        mu = distributors.get("mu").distribute(gamma, wrench)
        if mixed:
            assert printed.residual > 1e-3
        else:
            assert printed.residual < 1e-14
            np.testing.assert_allclose(printed.torques, mu.torques, atol=1e-14)


def test_eq15_as_printed_residual_has_a_closed_form(rng):
    """Σ adj(Γ_Sᵀ)w = Σ det_S u_S, so Γᵀτ = w · Σ det_S / Σ |det_S|: wrong unless every det ≥ 0."""
    gamma, wrench = well_conditioned(rng, 200, 4, 2)
    dets = determinants(gamma)
    factor = dets.sum(axis=1) / np.abs(dets).sum(axis=1)
    printed = distributors.get("eq15-as-printed").distribute(gamma, wrench)
    expected = np.abs(1 - factor) * np.abs(wrench).max(axis=1)
    np.testing.assert_allclose(printed.residual, expected, rtol=1e-9, atol=1e-14)
    mixed = (dets > 0).any(axis=1) & (dets < 0).any(axis=1)
    assert mixed.sum() > 50
    assert np.all(printed.relative_residual[mixed] > 1e-8)
    all_positive = (dets > 0).all(axis=1)
    assert all_positive.sum() > 0
    assert np.all(printed.relative_residual[all_positive] < 1e-12)


def test_eq15_literal_without_transpose_fails_even_with_equal_signs():
    angles = np.radians([0.0, 50.0, 100.0, 150.0])
    gamma = np.stack([np.cos(angles), 2.0 * np.sin(angles)], axis=1)
    assert np.all(determinants(gamma) > 0)
    literal = distributors.get("eq15-as-printed", transpose=False).distribute(gamma, np.array([1.0, 2.0]))
    assert literal.residual > 1e-3


def test_hand_computed_three_actuator_case():
    """Γ rows (1,0), (0,1), (1,1), w = (1,2); worked out by hand in the comments."""
    gamma = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    wrench = np.array([1.0, 2.0])
    # u12 = (1,2,0), u13 = (-1,0,2), u23 = (0,1,1); every μ = 1, so mu = mu2 = mean = (0,1,1)
    for name in ("mu", "mu2", "mu-adjugate", "min-norm", "qp", "qp-cvxpy"):
        np.testing.assert_allclose(distributors.get(name).distribute(gamma, wrench).torques, [0, 1, 1], atol=1e-9)
    # r12 = 1, r13 = r23 = 1/φ² (σ of [[1,0],[1,1]] are φ and 1/φ)
    r = 1.0 / ((1 + np.sqrt(5)) / 2) ** 2
    expected_r = np.array([1 - r, 2 + r, 3 * r]) / (1 + 2 * r)
    np.testing.assert_allclose(distributors.get("r").distribute(gamma, wrench).torques, expected_r, atol=1e-14)
    # det Γ_23 = -1: as printed, u23 enters with the wrong sign: τ = (0, 1/3, 1/3), Γᵀτ = (1/3, 2/3)
    printed = distributors.get("eq15-as-printed").distribute(gamma, wrench)
    np.testing.assert_allclose(printed.torques, [0, 1 / 3, 1 / 3], atol=1e-15)
    np.testing.assert_allclose(printed.residual, 4 / 3, atol=1e-15)
    # ties in μ go to the first set: u12; set 1,2 also has the best r
    for name in ("switch-mu", "switch-r", "master-slave"):
        np.testing.assert_allclose(distributors.get(name).distribute(gamma, wrench).torques, [1, 2, 0], atol=1e-15)
    np.testing.assert_allclose(
        distributors.get("master-slave", primary=(1, 2)).distribute(gamma, wrench).torques, [0, 1, 1], atol=1e-15
    )
    # min-max: τ = u12 + α(1, 1, -1) (the null space); max(|1+α|, |2+α|, |α|) is least at α = -1: peak 1
    assert distributors.get("min-max").distribute(gamma, wrench).info["peak"] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("name", [n for n in distributors.names() if n != "eq15-as-printed"])
def test_square_gamma_every_method_returns_the_unique_solution(name, rng):
    gamma, wrench = well_conditioned(rng, 5, 3, 3)
    expected = np.linalg.solve(np.swapaxes(gamma, 1, 2), wrench[..., None])[..., 0]
    result = distributors.get(name).distribute(gamma, wrench, **no_limits(name))
    np.testing.assert_allclose(result.torques, expected, rtol=1e-8, atol=1e-8)


def test_eq15_as_printed_on_square_gamma_flips_the_sign_of_negative_determinants(rng):
    gamma, wrench = well_conditioned(rng, 20, 2, 2)
    expected = np.linalg.solve(np.swapaxes(gamma, 1, 2), wrench[..., None])[..., 0]
    sign = np.sign(np.linalg.det(gamma))
    printed = distributors.get("eq15-as-printed").distribute(gamma, wrench).torques
    np.testing.assert_allclose(printed, sign[:, None] * expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", QP_NAMES)
def test_qp_with_loose_limits_equals_min_norm(name, rng):
    gamma, wrench = well_conditioned(rng, 8, 5, 2)
    min_norm = distributors.get("min-norm").distribute(gamma, wrench).torques
    limit = 10 * np.abs(min_norm).max()
    result = distributors.get(name).distribute(gamma, wrench, -limit, limit)
    np.testing.assert_allclose(result.torques, min_norm, atol=1e-7)


def test_qp_backends_agree_with_active_limits(rng):
    import qpsolvers

    gamma, wrench = well_conditioned(rng, 10, 5, 2)
    peaks = distributors.get("min-max").distribute(gamma, wrench).info["peak"]
    limit = 1.2 * peaks[:, None] * np.ones(5)
    reference = distributors.get("qp-quadprog").distribute(gamma, wrench, -limit, limit)
    min_norm = distributors.get("min-norm").distribute(gamma, wrench).torques
    assert np.any(np.abs(min_norm) > limit + 1e-6), "the limits should bind somewhere"
    assert reference.all_ok()
    solvers = [s for s in ("daqp", "osqp", "clarabel", "proxqp", "piqp", "highs") if s in qpsolvers.available_solvers]
    assert {"daqp", "osqp", "clarabel"} <= set(solvers)
    for solver in solvers:
        other = distributors.get("qp", solver=solver).distribute(gamma, wrench, -limit, limit)
        assert other.all_ok(), (solver, other.messages)
        np.testing.assert_allclose(other.torques, reference.torques, atol=1e-6, err_msg=solver)
    via_cvxpy = distributors.get("qp-cvxpy").distribute(gamma, wrench, -limit, limit)
    np.testing.assert_allclose(via_cvxpy.torques, reference.torques, atol=1e-6)
    via_cvxpy_osqp = distributors.get("qp-cvxpy", solver="OSQP").distribute(gamma, wrench, -limit, limit)
    np.testing.assert_allclose(via_cvxpy_osqp.torques, reference.torques, atol=1e-6)


def test_min_max_is_a_lower_bound_on_every_peak(rng):
    gamma, wrench = well_conditioned(rng, 15, 4, 2)
    peak = distributors.get("min-max").distribute(gamma, wrench).info["peak"]
    for name in distributors.names():
        if not distributors.capabilities(name).balances_wrench:
            continue
        torques = distributors.get(name).distribute(gamma, wrench, **no_limits(name)).torques
        assert np.all(peak <= np.abs(torques).max(axis=1) + 1e-9), name


def test_min_max_against_a_one_dimensional_search(rng):
    """r = 3, d = 2: τ = τ₀ + α n over the null space n; min_α ‖τ‖∞ is a convex 1-D problem."""
    gamma, wrench = well_conditioned(rng, 10, 3, 2)
    peak = distributors.get("min-max").distribute(gamma, wrench).info["peak"]
    for k in range(10):
        particular = np.linalg.lstsq(gamma[k].T, wrench[k], rcond=None)[0]
        null = np.linalg.svd(gamma[k].T)[2][-1]
        search = minimize_scalar(
            lambda a: np.abs(particular + a * null).max(), bounds=(-1e3, 1e3), method="bounded", options={"xatol": 1e-12}
        )
        assert peak[k] == pytest.approx(search.fun, rel=1e-7)


def test_min_max_with_limits_is_a_lower_bound_on_limit_honouring_methods(rng):
    gamma, wrench = well_conditioned(rng, 10, 4, 2)
    lower = np.array([-0.2, -np.inf, -0.3, -np.inf])
    peak = distributors.get("min-max").distribute(gamma, wrench, lower, np.inf)
    for name in ("qp", "qp-cvxpy", "smooth-qp"):
        other = distributors.get(name).distribute(gamma, wrench, lower, np.inf)
        both = (peak.status == Status.OK) & (other.status == Status.OK)
        np.testing.assert_array_equal(peak.status, other.status)
        assert np.all(peak.info["peak"][both] <= np.abs(other.torques[both]).max(axis=1) + 1e-9)


@pytest.mark.parametrize("task_dim", [1, 2, 3, 4, 5])
def test_adjugate_closed_forms_against_svd_and_inverse(task_dim, rng):
    matrices = rng.normal(size=(20, task_dim, task_dim))
    by_inverse = np.linalg.det(matrices)[:, None, None] * np.linalg.inv(matrices)
    np.testing.assert_allclose(adjugate(matrices), by_inverse, atol=1e-10)
    np.testing.assert_allclose(adjugate_by_svd(matrices), by_inverse, atol=1e-10)
    singular = matrices.copy()
    singular[:, -1] = 0.0 if task_dim == 1 else singular[:, 0]
    product = np.einsum("nij,njk->nik", adjugate(singular), singular)
    np.testing.assert_allclose(product, 0, atol=1e-10)


@pytest.mark.parametrize("transpose", [True, False])
@pytest.mark.parametrize("shape", [(6, 4), (7, 5)])
def test_numerators_by_solve_against_cofactor_adjugates(shape, transpose, rng):
    """adj(Γ_Sᵀ)w (or adj(Γ_S)w) of every set, where some sets are exactly singular (two parallel rows) and some
    nearly so (Hadamard ratio ≈ 1e-10, below the threshold, so they take the adjugate branch), against cofactors."""
    n_actuators, task_dim = shape
    gamma, wrench = well_conditioned(rng, 4, n_actuators, task_dim)
    gamma[0, 1] = 2.0 * gamma[0, 0]
    gamma[1, 2] = gamma[1, 0] + 1e-10 * rng.normal(size=task_dim)
    numerators, dets = scaled_basic_solutions_by_solve(gamma, wrench, 1e-8, transpose=transpose)
    for k in range(4):
        for c, members in enumerate(itertools.combinations(range(n_actuators), task_dim)):
            block = gamma[k, list(members)]
            expected = _cofactor_adjugate(block.T if transpose else block) @ wrench[k]
            np.testing.assert_allclose(numerators[k, c], expected, rtol=0, atol=1e-9 * max(1.0, np.abs(expected).max()))
            np.testing.assert_allclose(dets[k, c], np.linalg.det(block), rtol=1e-12, atol=1e-14)


def test_basic_solutions_solve_eq9(rng):
    gamma, wrench = well_conditioned(rng, 6, 5, 3)
    solutions = basic_solutions(gamma, wrench)
    assert solutions.shape == (6, 10, 5)
    np.testing.assert_allclose(np.einsum("ncr,nrd->ncd", solutions, gamma), wrench[:, None, :].repeat(10, 1), atol=1e-9)
    assert np.all((solutions != 0).sum(axis=2) <= 3)


def test_qp_cvxpy_builds_one_dpp_problem_per_shape_and_reuses_it(rng):
    gamma, wrench = well_conditioned(rng, 4, 4, 2)
    distributor = distributors.get("qp-cvxpy")
    distributor.distribute(gamma, wrench, -5.0, 5.0)
    distributor.distribute(gamma[::-1], wrench, -5.0, 5.0)
    assert len(distributor._local.problems) == 1  # this thread's problems
    ((problem, *_),) = distributor._local.problems.values()
    assert problem.is_dcp(dpp=True)


@pytest.mark.parametrize("shape", [(4, 2), (6, 3)])
def test_min_max_warm_started_agrees_with_fresh_linprog(shape, rng):
    """The in-place updated HiGHS model and scipy's fresh LP per instance: same peaks, same statuses."""
    gamma, wrench = well_conditioned(rng, 60, *shape)
    for limits in (None, 1.0):
        lower = None if limits is None else -limits * np.ones(shape[0])
        upper = None if limits is None else limits * np.ones(shape[0])
        warm = distributors.get("min-max").distribute(gamma, wrench, lower, upper)
        fresh = distributors.get("min-max", method="highs-ds").distribute(gamma, wrench, lower, upper)
        np.testing.assert_array_equal(warm.status, fresh.status)
        ok = fresh.ok
        np.testing.assert_allclose(warm.info["peak"][ok], fresh.info["peak"][ok], rtol=1e-9, atol=1e-12)
        if limits is not None:
            assert 0 < ok.sum() < ok.size  # both feasible and infeasible instances were met


def _cofactor_adjugate(matrix):
    size = matrix.shape[0]
    cofactors = np.empty_like(matrix)
    for i in range(size):
        for j in range(size):
            minor = np.delete(np.delete(matrix, i, axis=0), j, axis=1)
            cofactors[i, j] = (-1) ** (i + j) * np.linalg.det(minor)
    return cofactors.T


@pytest.mark.parametrize("power", [1.0, 2.0, 3.0])
def test_generic_mu_with_a_nearly_singular_set_against_the_adjugate_form(power, rng):
    """Eq. (14) as Σ sign(det)|det|^(p−1) adj(Γ_Sᵀ)w / Σ|det|^p, by cofactors, for d = 3 with one set near-singular."""
    gamma, wrench = well_conditioned(rng, 5, 5, 3)
    gamma[:, 2] = gamma[:, 0] + gamma[:, 1] + 1e-11 * rng.normal(size=(5, 3))  # set {1, 2, 3} nearly dependent
    result = distributors.get("mu", power=power, kernel="generic").distribute(gamma, wrench)
    assert result.all_ok()
    for k in range(5):
        numerator, total = np.zeros(5), 0.0
        for members in itertools.combinations(range(5), 3):
            block = gamma[k, list(members)]
            det = np.linalg.det(block)
            numerator[list(members)] += np.sign(det) * abs(det) ** (power - 1) * (_cofactor_adjugate(block.T) @ wrench[k])
            total += abs(det) ** power
        np.testing.assert_allclose(result.torques[k], numerator / total, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("power", [1.0, 2.0])
@pytest.mark.parametrize("shape", [(5, 3), (6, 4)])
def test_r_with_a_nearly_singular_set_against_the_adjugate_form(shape, power, rng):
    """Eq. (14) with ρ = r_Sᵖ where one set is nearly singular (r_S ≈ 1e-10, below ``set_rcond``): r_Sᵖ u_S written
    as (r_Sᵖ / det Γ_S)·adj(Γ_Sᵀ)w, with r_S from ``np.linalg.cond``, det Γ_S by LU and the adjugate by cofactors.
    Both ways lose about cond·eps ≈ 1e-6 of that set's term, hence the tolerance; a set dropped or of the wrong
    sign would be off by the whole term."""
    n_actuators, task_dim = shape
    gamma, wrench = well_conditioned(rng, 5, n_actuators, task_dim)
    gamma[:, task_dim - 1] = gamma[:, : task_dim - 1].sum(axis=1) + 1e-9 * rng.normal(size=(5, task_dim))
    near = 1.0 / np.linalg.cond(gamma[:, :task_dim])
    assert np.all((near > 1e-14) & (near < distributors.get("r").set_rcond))  # the limit form's range
    result = distributors.get("r", power=power).distribute(gamma, wrench)
    assert result.all_ok()
    for k in range(5):
        numerator, total = np.zeros(n_actuators), 0.0
        for members in itertools.combinations(range(n_actuators), task_dim):
            block = gamma[k, list(members)]
            weight = (1.0 / np.linalg.cond(block)) ** power
            numerator[list(members)] += weight / np.linalg.det(block) * (_cofactor_adjugate(block.T) @ wrench[k])
            total += weight
        expected = numerator / total
        np.testing.assert_allclose(result.torques[k], expected, rtol=0, atol=1e-4 * np.abs(expected).max())


@pytest.mark.parametrize("name", ["mu", "mu-adjugate"])
def test_an_exactly_singular_set_contributes_nothing_at_d3(name, rng):
    """Rows 1 and 2 parallel (row 2 = 3 × row 1): every set holding both is singular in exact arithmetic, whatever
    sign rounding gives its determinant. Eq. (14) over the other sets only, computed here by solving each."""
    gamma, wrench = well_conditioned(rng, 6, 5, 3)
    gamma[:, 1] = 3.0 * gamma[:, 0]
    result = distributors.get(name).distribute(gamma, wrench)
    for k in range(6):
        numerator, total = np.zeros(5), 0.0
        for members in itertools.combinations(range(5), 3):
            if 0 in members and 1 in members:
                continue
            block = gamma[k, list(members)]
            numerator[list(members)] += abs(np.linalg.det(block)) * np.linalg.solve(block.T, wrench[k])
            total += abs(np.linalg.det(block))
        np.testing.assert_allclose(result.torques[k], numerator / total, rtol=1e-9, atol=1e-12)
