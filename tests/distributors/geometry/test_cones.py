"""Friction cones (issue 14): the exact check, the inscribed pyramid, the SOCP through two solvers, the pyramid QP and
LP, and INFEASIBLE only with a certificate that checks."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors import Status
from distributors.geometry.cones import FrictionCones, cone_violations, friction_margins, pyramid_rows
from distributors.methods.contact.socp import certificate_checks, conic_data
from tests.benchmarks.mechanisms.test_spatial import _finger_mechanism

CONE_METHODS = ("socp", "socp-cvxpy", "min-max-socp", "qp-cones", "min-max-cones")
EXACT_CONE_METHODS = ("socp", "socp-cvxpy", "min-max-socp")


def _direct(friction=0.5, least=0.0):
    """One contact whose force is τ itself (A = I, Γ = I): w is the contact force, and the cone decides alone."""
    return np.eye(3), FrictionCones(np.eye(3)[None], np.array([[0.0, 0.0, 1.0]]), [friction], [least])


def test_cone_violation_is_the_excess_over_the_cone():
    _, cones = _direct(0.5, 0.2)
    torques = np.array([[0.3, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 0.0, 0.1], [0.3, 0.4, 1.0]])
    # ‖f_t‖ − μ f_n: −0.2, 0.5, −0.05 (but f_n = 0.1 < f_min = 0.2: 0.1), 0.5 − 0.5 = 0
    np.testing.assert_allclose(cone_violations(cones.broadcast(4), torques), [0.0, 0.5, 0.1, 0.0], atol=1e-15)
    np.testing.assert_allclose(friction_margins(cones.broadcast(4), torques)[:, 0], [0.2, -0.5, 0.05, 0.0], atol=1e-15)


@pytest.mark.parametrize("facets", [3, 4, 8])
def test_the_pyramid_is_inscribed_and_touches_the_cone(facets, rng):
    _, cones = _direct(0.7)
    rows, right = pyramid_rows(cones, facets)
    forces = rng.uniform(-1, 1, size=(20000, 3)) + np.array([0, 0, 1.0])
    inside = (forces @ rows[0].T <= right[0]).all(axis=1)
    assert inside.sum() > 1000
    assert (cone_violations(cones.broadcast(inside.sum()), forces[inside]) == 0).all()  # pyramid ⊂ cone
    # the facet planes meet at the vertices of the regular m-gon of radius μ f_n, the cone's circle, and the first
    # vertex (an edge of the pyramid) lies along the tangent axis t₁
    first, second = cones.tangents()
    angles = 2 * np.pi * np.arange(facets) / facets
    vertices = 0.7 * (np.cos(angles)[:, None] * first[0, 0] + np.sin(angles)[:, None] * second[0, 0]) + np.array([0, 0, 1.0])
    values = vertices @ rows[0][:facets].T  # rows·f − 0 ≤ 0 inside
    assert np.abs(values.max(axis=1)).max() <= 1e-12  # each vertex lies on the pyramid's boundary…
    assert ((np.abs(values) <= 1e-12).sum(axis=1) == 2).all()  # …on exactly its two facets


def test_bad_cones_name_the_value():
    with pytest.raises(distributors.InvalidProblemError, match=r"friction must be finite and > 0.*-0.5"):
        FrictionCones(np.eye(3)[None], [[0, 0, 1.0]], [-0.5])
    with pytest.raises(distributors.InvalidProblemError, match="force_maps must have shape"):
        FrictionCones(np.eye(3), [[0, 0, 1.0]], [0.5])
    gamma, cones = _direct()
    with pytest.raises(distributors.InvalidProblemError, match="r = 3 columns for gamma with r = 4"):
        distributors.get("socp").distribute(np.ones((4, 3)), np.ones(3), cones=cones)


@pytest.mark.parametrize("name", CONE_METHODS)
def test_a_load_inside_the_cone_only_the_exact_methods_balance(name):
    gamma, cones = _direct(0.5)
    first, second = (axis[0, 0] for axis in cones.tangents())
    # ‖f_t‖ = 0.49 ≤ 0.5, midway between two edges, where the 4-facet pyramid reaches 0.354 only
    inside_cone = 0.49 * (first + second) / np.sqrt(2) + np.array([0.0, 0.0, 1.0])
    result = distributors.get(name).distribute(gamma, inside_cone, cones=cones)
    if name in EXACT_CONE_METHODS:
        assert result.status == Status.OK
        np.testing.assert_allclose(result.torques, inside_cone, atol=1e-7)
    else:
        assert result.status == Status.FAILED and "conservative" in str(result.messages)


@pytest.mark.parametrize("name", CONE_METHODS)
@pytest.mark.parametrize("gamma_scale, wrench_scale", [(1.0, 1.0), (7.0, 1000.0)])
def test_a_load_outside_the_cone_is_infeasible_with_a_certificate(name, gamma_scale, wrench_scale):
    """The verdict carries the certificate, for the problem as given (not the solver's unit-scaled copy): it checks
    against that problem's own data."""
    gamma, cones = _direct(0.5)
    gamma = gamma_scale * gamma
    wrench = wrench_scale * np.array([0.6, 0.0, 1.0])
    cones = FrictionCones(cones.force_maps * gamma_scale, cones.normals, cones.friction)  # f = A τ stays the load itself
    result = distributors.get(name).distribute(gamma, wrench, cones=cones)
    assert result.status == Status.INFEASIBLE and "certificate" in str(result.messages)
    certificate = result.info["certificate"]
    matrix, right, kinds = conic_data(gamma[None], wrench[None], None, None, cones, 0)
    assert certificate_checks(matrix, right, kinds, certificate[np.isfinite(certificate)])


def test_the_certificate_is_checked_not_trusted():
    gamma, cones = _direct(0.5)
    wrench = np.array([[0.6, 0.0, 1.0]])
    matrix, right, kinds = conic_data(gamma[None], wrench, None, None, cones, 0)
    # a certificate by hand. With z = (λ, z_n, z_s) for the rows (Γᵀτ = w; f_n ≥ 0; the SOC (μ f_n, t₁·f, t₂·f)),
    # Aᵀz = 0 gives λ = μ z₀ n + z₁ t₁ + z₂ t₂ (z_n = 0), and bᵀz = wᵀλ = μ z₀ w_n + (z₁, z₂)·w_t. With
    # z_s = (1, −w_t/‖w_t‖), in the (self-dual) cone, bᵀz = μ w_n − ‖w_t‖ = 0.5 − 0.6 < 0.
    first, second = (axis[0, 0] for axis in cones.tangents())
    tangential = np.array([wrench[0] @ first, wrench[0] @ second])
    unit = -tangential / np.linalg.norm(tangential)
    lam = 0.5 * np.array([0.0, 0.0, 1.0]) + unit[0] * first + unit[1] * second
    certificate = np.concatenate([lam, [0.0], [1.0], unit])
    assert right @ certificate == pytest.approx(0.5 - 0.6)
    assert certificate_checks(matrix, right, kinds, certificate)
    assert not certificate_checks(matrix, right, kinds, -certificate)  # −z leaves the dual cone
    feasible = right.copy()
    feasible[:3] = (0.3, 0.0, 1.0)  # a load inside the cone: no certificate can prove it infeasible
    assert not certificate_checks(matrix, feasible, kinds, certificate)


@pytest.fixture(scope="module")
def finger_problem():
    mechanism = _finger_mechanism()
    poses = np.array([[0.0, 0.0, 0.06, 0, 0, 0], [0.005, -0.004, 0.065, 0.05, -0.03, 0.1], [-0.006, 0.004, 0.058, 0, 0.05, 0]])
    kinematics = mechanism.gamma(poses)
    assert kinematics.valid.all()
    return mechanism, poses, kinematics


def _finger_cones(mechanism, poses, kinematics):
    from benchmarks.mechanisms.cable_platform import rotations

    count, contacts = len(poses), len(mechanism.chains)
    maps = np.zeros((count, contacts, 3, mechanism.n_actuators))
    normals = np.zeros((count, contacts, 3))
    for k, chain in enumerate(mechanism.chains):
        transposed_inverse = np.swapaxes(np.linalg.inv(kinematics.chain_jacobians[:, k]), 1, 2)
        maps[:, k, :, 3 * k : 3 * k + 3] = transposed_inverse[:, :3, :3]  # W = J⁻ᵀ (τ, 0): its force part
        normals[:, k] = np.einsum("nij,j->ni", rotations(poses[:, 3:]), chain.normal)
    return FrictionCones(maps, normals, [0.5] * contacts, [0.05] * contacts)


def test_two_socp_solvers_agree_and_respect_everything(finger_problem):
    mechanism, poses, kinematics = finger_problem
    cones = _finger_cones(mechanism, poses, kinematics)
    wrench = mechanism.weight_wrench(poses)
    clarabel = distributors.get("socp").distribute(kinematics.gamma, wrench, -0.36, 0.36, cones=cones)
    through_cvxpy = distributors.get("socp-cvxpy").distribute(kinematics.gamma, wrench, -0.36, 0.36, cones=cones)
    assert clarabel.all_ok() and through_cvxpy.all_ok()
    np.testing.assert_allclose(clarabel.torques, through_cvxpy.torques, atol=1e-6)
    assert (clarabel.cone_violation <= 1e-9).all() and (clarabel.limit_violation <= 1e-9).all()
    assert (clarabel.relative_residual <= 1e-9).all()


def test_the_optima_are_ordered_as_their_feasible_sets(finger_problem):
    """No cones ⊃ exact cones ⊃ pyramids: the least 2-norm can only grow, and the pyramid LP's peak is at most the
    pyramid QP answer's peak (that answer is feasible for the LP)."""
    mechanism, poses, kinematics = finger_problem
    cones = _finger_cones(mechanism, poses, kinematics)
    wrench = mechanism.weight_wrench(poses)
    norms = {}
    for name in ("qp", "socp", "qp-cones"):
        result = distributors.get(name).distribute(kinematics.gamma, wrench, -0.36, 0.36, cones=cones)
        assert result.all_ok(), name
        norms[name] = np.linalg.norm(result.torques, axis=1)
    assert (norms["qp"] <= norms["socp"] * (1 + 1e-7)).all() and (norms["socp"] <= norms["qp-cones"] * (1 + 1e-7)).all()
    peak_lp = distributors.get("min-max-cones").distribute(kinematics.gamma, wrench, -0.36, 0.36, cones=cones)
    qp_cones = distributors.get("qp-cones").distribute(kinematics.gamma, wrench, -0.36, 0.36, cones=cones)
    assert (peak_lp.info["objective"] <= np.abs(qp_cones.torques).max(axis=1) * (1 + 1e-7)).all()
    assert (peak_lp.cone_violation <= 1e-9).all()


def test_the_exact_cone_peak_is_an_independent_socps_and_lies_between_the_lp_and_the_pyramids(finger_problem):
    """min-max-socp against the same problem written here in cvxpy (min t, |τᵢ| ≤ t, cp.SOC cones, the limits), and
    ordered as the feasible sets: the LP without cones ≤ exact cones ≤ the 4- and 8-facet pyramids, and ≤ socp's peak."""
    import cvxpy as cp

    mechanism, poses, kinematics = finger_problem
    cones = _finger_cones(mechanism, poses, kinematics)
    wrench = mechanism.weight_wrench(poses)
    gamma = kinematics.gamma
    result = distributors.get("min-max-socp").distribute(gamma, wrench, -0.36, 0.36, cones=cones)
    assert result.all_ok() and (result.cone_violation <= 1e-9).all() and (result.relative_residual <= 1e-9).all()
    first, second = cones.tangents()
    independent = []
    for n in range(len(poses)):
        tau, peak = cp.Variable(gamma.shape[1]), cp.Variable()
        constraints = [gamma[n].T @ tau == wrench[n], cp.abs(tau) <= peak, cp.abs(tau) <= 0.36]
        for k in range(cones.count):
            force = cones.force_maps[n, k] @ tau
            normal = cones.normals[n, k] @ force
            constraints += [normal >= 0.05, cp.SOC(0.5 * normal, cp.hstack([first[n, k] @ force, second[n, k] @ force]))]
        cp.Problem(cp.Minimize(peak), constraints).solve(solver="CLARABEL")
        independent.append(peak.value)
    np.testing.assert_allclose(result.info["peak"], independent, rtol=1e-6)
    np.testing.assert_allclose(np.abs(result.torques).max(axis=1), independent, rtol=1e-6)
    without = distributors.get("min-max").distribute(gamma, wrench, -0.36, 0.36).info["peak"]
    assert (without <= result.info["peak"] * (1 + 1e-7)).all()
    for facets in (4, 8):
        pyramid = distributors.get("min-max-cones", facets=facets).distribute(gamma, wrench, -0.36, 0.36, cones=cones)
        ok = pyramid.ok
        assert (result.info["peak"][ok] <= np.abs(pyramid.torques[ok]).max(axis=1) * (1 + 1e-7)).all()
    norm = distributors.get("socp").distribute(gamma, wrench, -0.36, 0.36, cones=cones)
    assert (result.info["peak"] <= np.abs(norm.torques).max(axis=1) * (1 + 1e-7)).all()


def test_methods_that_ignore_cones_report_how_far_they_leave_them(finger_problem):
    mechanism, poses, kinematics = finger_problem
    cones = _finger_cones(mechanism, poses, kinematics)
    wrench = mechanism.weight_wrench(poses)
    for name in ("mu", "min-norm", "qp"):
        result = distributors.get(name).distribute(kinematics.gamma, wrench, cones=cones)
        assert not distributors.get(name).capabilities.honours_cones
        np.testing.assert_allclose(result.cone_violation, cone_violations(cones, result.torques), rtol=1e-12)
        assert (result.cone_violation > 0.1).all()  # min-norm squeezes nothing: the tips would slip


def test_without_cones_socp_is_the_limits_qp(rng):
    from tests.conftest import well_conditioned

    gamma, wrench = well_conditioned(rng, 8, 5, 3)
    for lower, upper in ((None, None), (-0.8, 0.8)):
        qp = distributors.get("qp").distribute(gamma, wrench, lower, upper)
        socp = distributors.get("socp").distribute(gamma, wrench, lower, upper)
        assert (socp.status == qp.status).all()
        ok = qp.ok
        np.testing.assert_allclose(socp.torques[ok], qp.torques[ok], atol=1e-6)


def test_the_warm_pyramid_lp_gives_the_peaks_and_statuses_of_scipys_linprog(finger_problem):
    """min-max-cones keeps one HiGHS model warm across a batch; scipy's linprog, instance by instance, is the reference."""
    from distributors.methods.contact.pyramid import PyramidMinMax
    from distributors.methods.contact.socp import each_at_unit_scale

    class ThroughLinprog(PyramidMinMax):
        def _solve(self, problem):
            output = each_at_unit_scale(problem, self._one, self.capabilities.limit_atol)
            output.per_instance.update(peak=np.abs(output.torques).max(axis=1))
            return output

    mechanism, poses, kinematics = finger_problem
    factors = np.array([0.5, 1.0, 3.0, 10.0, 30.0, 1.0, 0.2])  # the last loads come after infeasible ones
    gamma = np.repeat(kinematics.gamma, len(factors), axis=0)
    wrench = np.repeat(mechanism.weight_wrench(poses), len(factors), axis=0) * np.tile(factors, len(poses))[:, None]
    cones = _finger_cones(
        mechanism, np.repeat(poses, len(factors), axis=0), mechanism.gamma(np.repeat(poses, len(factors), axis=0))
    )
    warm = PyramidMinMax().distribute(gamma, wrench, -0.36, 0.36, cones=cones)
    reference = ThroughLinprog().distribute(gamma, wrench, -0.36, 0.36, cones=cones)
    np.testing.assert_array_equal(warm.status, reference.status)
    assert {Status.OK, Status.INFEASIBLE} <= set(warm.status.tolist())
    ok = warm.ok
    np.testing.assert_allclose(np.abs(warm.torques[ok]).max(axis=1), np.abs(reference.torques[ok]).max(axis=1), rtol=1e-7)
    assert (warm.cone_violation[ok] <= 1e-9).all() and (np.abs(warm.torques[ok]) <= 0.36 + 1e-9).all()


def test_the_pyramid_feasibility_lp_agrees_with_scipys_linprog_and_the_construction(rng):
    """Feasible by construction (a τ strictly inside the limits and the rows), infeasible by construction (w beyond
    what the limits can reach), and random ones in between: the direct HiGHS LP and scipy's linprog say the same."""
    from scipy.optimize import linprog

    from distributors.core.problem import prepare_problem
    from distributors.methods.contact.pyramid import pyramid_feasible

    count, n_actuators, task_dim, extra = 60, 6, 3, 5
    gamma = rng.normal(size=(count, n_actuators, task_dim))
    lower, upper = -np.ones((count, n_actuators)), np.ones((count, n_actuators))
    inside = rng.uniform(-0.8, 0.8, (count, n_actuators))
    rows = rng.normal(size=(count, extra, n_actuators))
    right = np.einsum("nkr,nr->nk", rows, inside) + rng.uniform(0.05, 0.5, (count, extra))
    wrench = np.einsum("nrd,nr->nd", gamma, inside)
    beyond = np.abs(gamma).sum(axis=1) * 2.0  # |Γᵀτ| ≤ Σ|Γᵢ| within the limits: twice that is out of reach
    kind = np.arange(count) % 3  # 0 feasible, 1 infeasible, 2 random
    wrench[kind == 1] = beyond[kind == 1]
    wrench[kind == 2] = rng.normal(size=(np.count_nonzero(kind == 2), task_dim))
    problem = prepare_problem(gamma, wrench, lower, upper)
    for k in range(count):
        ours = pyramid_feasible(problem, rows, right, k)
        theirs = linprog(
            np.zeros(n_actuators), A_ub=rows[k], b_ub=right[k], A_eq=gamma[k].T, b_eq=wrench[k],
            bounds=list(zip(lower[k], upper[k])), method="highs",
        ).status == 0  # fmt: skip
        assert ours == theirs, k
        if kind[k] < 2:
            assert ours == (kind[k] == 0), k
    assert pyramid_feasible(problem, None, None, 0)  # the limits alone


def test_the_instances_at_unit_scale_are_those_of_one_instance_problems_to_the_bit(rng):
    """each_at_unit_scale's instances, made for the whole batch at once, are unit_scaled(problem.subset([k])): the
    same Γ, w, limits, cone axes, tangents and least normal forces, bit for bit (so the same solver calls). Random
    axes of random length: normalising one again changes its last bits now and then, which this would see."""
    from distributors.core.problem import prepare_problem
    from distributors.methods.contact.socp import _unit_scaled_instances, unit_scaled

    count, contacts, n_actuators, task_dim = 300, 4, 6, 3
    cones = FrictionCones(
        rng.normal(size=(count, contacts, 3, n_actuators)),
        rng.normal(size=(count, contacts, 3)) * 3.7,
        rng.uniform(0.3, 0.9, contacts),
        rng.uniform(0.0, 0.2, contacts),
    )
    gamma = rng.normal(size=(count, n_actuators, task_dim)) * 10.0 ** rng.uniform(-4, 4, (count, 1, 1))  # own scales
    wrench = rng.normal(size=(count, task_dim)) * 10.0 ** rng.uniform(-3, 3, (count, 1))
    problem = prepare_problem(gamma, wrench, -np.full(n_actuators, 2.5), np.full(n_actuators, 2.5), cones=cones)
    made = list(_unit_scaled_instances(problem))
    assert [index for index, *_ in made] == list(range(count))
    for index, single, factor, scales in made:
        expected, expected_factor, expected_scales = unit_scaled(problem.subset(np.array([index])))
        assert factor == expected_factor and scales == expected_scales
        for name in ("gamma", "wrench", "lower", "upper", "valid", "flat_index"):
            np.testing.assert_array_equal(getattr(single, name), getattr(expected, name))
        for name in ("force_maps", "normals", "friction", "min_normal"):
            np.testing.assert_array_equal(getattr(single.cones, name), getattr(expected.cones, name))
        for ours, theirs in zip(single.cones.tangents(), expected.cones.tangents()):
            np.testing.assert_array_equal(ours, theirs)


def test_the_cross_product_is_numpys_to_the_bit(rng):
    from distributors.geometry.cones import cross

    a, b = rng.normal(size=(50, 4, 3)), rng.normal(size=(50, 4, 3)) * 1e-3
    np.testing.assert_array_equal(cross(a, b), np.cross(a, b))
    np.testing.assert_array_equal(cross(a, b[:1]), np.cross(a, b[:1]))


@pytest.mark.parametrize(
    "field, value, says",
    [
        ("friction", [0.5, 0.5], "one value or one per contact (1)"),
        ("friction", [[0.5]], "one value or one per contact"),
        ("friction", "high", "friction must be numbers"),
        ("min_normal", [0.1, 0.2, 0.3], "min_normal must be one value or one per contact"),
        ("force_maps", [["a"]], "force_maps must be numbers"),
        ("normals", {"x": 1}, "normals must be numbers"),
    ],
)
def test_every_bad_cone_input_is_the_librarys_error_naming_the_field(field, value, says):
    arguments = {"force_maps": np.eye(3)[None], "normals": [[0.0, 0.0, 1.0]], "friction": [0.5], "min_normal": [0.0]}
    arguments[field] = value
    with pytest.raises(distributors.InvalidProblemError, match=says.replace("(", r"\(").replace(")", r"\)")):
        FrictionCones(**arguments)


@pytest.mark.parametrize("cones", [(np.eye(3)[None], [[0, 0, 1.0]], [0.5]), {"friction": 0.5}, "cones"])
def test_cones_that_are_not_friction_cones_are_refused(cones):
    with pytest.raises(distributors.InvalidProblemError, match="cones must be a FrictionCones"):
        distributors.get("socp").distribute(np.eye(3), np.array([0.0, 0.0, 1.0]), cones=cones)


def test_the_cones_keep_a_copy_of_the_callers_arrays():
    maps, normals = np.eye(3)[None].copy(), np.array([[0.0, 0.0, 1.0]])
    cones = FrictionCones(maps, normals, [0.5])
    before = distributors.get("socp").distribute(np.eye(3), np.array([0.1, 0.0, 1.0]), cones=cones)
    maps[:] = 0.0  # the caller's array changes afterwards
    normals[:] = [1.0, 0.0, 0.0]
    after = distributors.get("socp").distribute(np.eye(3), np.array([0.1, 0.0, 1.0]), cones=cones)
    np.testing.assert_array_equal(before.torques, after.torques)
    assert before.status == after.status == Status.OK
