"""Cable robots and the tension distributors, checked against formulas and independent computations."""

from __future__ import annotations

import itertools

import cvxpy as cp
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection

import distributors
from benchmarks.mechanisms import GEOMETRIES, CableDrivenPlatform
from benchmarks.suite import cases
from distributors import Status
from distributors.geometry.zonotope import capacity_margin, wrench_closure


def skew(vector):
    return np.array([[0, -vector[2], vector[1]], [vector[2], 0, -vector[0]], [-vector[1], vector[0], 0]])


@pytest.mark.parametrize("robot", ["IPAnema 2", "CoGiRo"])
def test_spatial_gamma_is_minus_the_length_rates_under_a_twist(robot, rng):
    mechanism = CableDrivenPlatform.published(robot)
    pose = np.array([0.3, -0.2, 2.5, 0.1, -0.2, 0.15])
    gamma = mechanism.gamma(pose).gamma[0]
    twist, step = rng.normal(size=6), 1e-6
    _, rotation, _ = mechanism._placed(pose[None])

    def lengths(eps):  # move the platform by the twist itself: p + εv, exp(ε[ω]×)R
        turned = expm(eps * skew(twist[3:])) @ rotation[0]
        return np.linalg.norm(mechanism.anchors - (pose[:3] + eps * twist[:3]) - mechanism.attachments @ turned.T, axis=1)

    rates = (lengths(step) - lengths(-step)) / (2 * step)
    np.testing.assert_allclose(rates, -gamma @ twist, atol=1e-7)


def test_planar_gamma_is_minus_the_length_rates(rng):
    mechanism = CableDrivenPlatform.published("KNTU planar")
    pose, rate, step = np.array([0.3, 0.2, 0.1]), rng.normal(size=3), 1e-6
    gamma = mechanism.gamma(pose).gamma[0]
    rates = (mechanism.lengths(pose + step * rate) - mechanism.lengths(pose - step * rate))[0] / (2 * step)
    np.testing.assert_allclose(rates, -gamma @ rate, atol=1e-8)


def test_weight_wrench_from_first_principles():
    mechanism = CableDrivenPlatform.published("IPAnema 2")  # m = 10 kg, centre of mass 0.5 m above the origin
    level = mechanism.weight_wrench(np.zeros((1, 6)))[0]
    np.testing.assert_allclose(level, [0, 0, 98.1, 0, 0, 0], atol=1e-12)  # straight above the origin: no moment
    rolled = mechanism.weight_wrench(np.array([[0, 0, 0, np.pi / 2, 0, 0]]))[0]  # the centre of mass now at (0, -0.5, 0)
    np.testing.assert_allclose(rolled, [0, 0, 98.1, -0.5 * 98.1, 0, 0], atol=1e-12)


def test_published_geometries_as_in_their_model_files():
    assert GEOMETRIES["IPAnema 2"].max_tension == 200 and GEOMETRIES["IPAnema 2"].mass == 10
    assert (GEOMETRIES["CoGiRo"].min_tension, GEOMETRIES["CoGiRo"].max_tension) == (100, 5000)
    with pytest.raises(ValueError, match="unknown cable geometry 'nope'"):
        CableDrivenPlatform.published("nope")
    with pytest.raises(ValueError, match="min_tension < max_tension"):
        CableDrivenPlatform([[0, 0], [1, 0], [0, 1]], [[0, 0]] * 3, min_tension=5, max_tension=1)


def bounded_problems(rng, count, n_actuators, task_dim, scale=0.8):
    gamma = rng.normal(size=(count, n_actuators, task_dim))
    wrench = scale * rng.normal(size=(count, task_dim))
    return gamma, wrench, np.full(n_actuators, 0.05), np.full(n_actuators, 3.0)


def test_closed_form_is_the_formula_where_it_stays_in_bounds(rng):
    gamma, wrench, lower, upper = bounded_problems(rng, 200, 8, 6, scale=0.2)
    result = distributors.get("cable-closed-form").distribute(gamma, wrench, lower, upper)
    middle = 0.5 * (lower + upper)
    for k in range(200):
        formula = middle + gamma[k] @ np.linalg.inv(gamma[k].T @ gamma[k]) @ (wrench[k] - gamma[k].T @ middle)
        if np.all((formula >= lower - 1e-12) & (formula <= upper + 1e-12)):
            assert result.status[k] == Status.OK
            np.testing.assert_allclose(result.torques[k], formula, rtol=1e-10, atol=1e-12)
        else:
            assert result.status[k] in (Status.FAILED, Status.INFEASIBLE)


def polygon_centroid(gamma, wrench, lower, upper):
    """The centroid of the feasible tensions for r = d + 2 by scipy: half-space intersection, hull, triangle fan."""
    basis = np.linalg.svd(gamma.T)[2][gamma.shape[1] :].T
    start = np.linalg.lstsq(gamma.T, wrench, rcond=None)[0]
    normals = np.vstack([basis, -basis])
    offsets = np.concatenate([upper - start, start - lower])
    inner = linprog(np.r_[0, 0, -1], A_ub=np.c_[normals, np.linalg.norm(normals, axis=1)], b_ub=offsets, bounds=[(None, None)] * 3)
    if inner.status != 0 or inner.x[2] <= 1e-9:
        return None
    hull = ConvexHull(HalfspaceIntersection(np.c_[normals, -offsets], inner.x[:2]).intersections)
    ring = hull.points[hull.vertices]
    areas, centres = [], []
    for a, b in zip(ring[1:-1], ring[2:]):
        (ax, ay), (bx, by) = a - ring[0], b - ring[0]
        areas.append(0.5 * abs(ax * by - ay * bx))
        centres.append((ring[0] + a + b) / 3)
    return start + basis @ (np.array(areas) @ np.array(centres) / np.sum(areas))


@pytest.mark.parametrize("shape", [(4, 2), (8, 6)])
def test_barycentre_against_an_independent_polygon_computation(shape, rng):
    gamma, wrench, lower, upper = bounded_problems(rng, 200, *shape, scale=0.5 if shape[1] == 2 else 0.15)
    result = distributors.get("cable-barycentre").distribute(gamma, wrench, lower, upper)
    checked = 0
    for k in range(200):
        expected = polygon_centroid(gamma[k], wrench[k], lower, upper)
        if expected is not None:
            assert result.status[k] == Status.OK
            np.testing.assert_allclose(result.torques[k], expected, rtol=1e-8, atol=1e-9)
            checked += 1
    assert checked >= 10


def test_analytic_centre_against_cvxpy_with_a_log_barrier(rng):
    gamma, wrench, lower, upper = bounded_problems(rng, 40, 6, 3, scale=0.4)
    result = distributors.get("analytic-centre").distribute(gamma, wrench, lower, upper)
    checked = 0
    for k in np.flatnonzero(result.status == Status.OK)[:12]:
        tau = cp.Variable(6)
        problem = cp.Problem(
            cp.Maximize(cp.sum(cp.log(tau - lower)) + cp.sum(cp.log(upper - tau))), [gamma[k].T @ tau == wrench[k]]
        )
        problem.solve(solver=cp.CLARABEL)
        ours = result.torques[k]
        barrier = np.sum(np.log(ours - lower)) + np.sum(np.log(upper - ours))
        assert barrier >= problem.value - 1e-8  # at least as central as cvxpy's answer
        np.testing.assert_allclose(ours, tau.value, rtol=1e-3, atol=1e-4)
        # optimality, derived: the barrier's gradient is in the range of Γ (no component in the null space of Γᵀ)
        gradient = 1 / (ours - lower) - 1 / (upper - ours)
        basis = np.linalg.svd(gamma[k].T)[2][3:].T
        assert np.abs(basis.T @ gradient).max() <= 1e-6 * np.abs(gradient).max()
        checked += 1
    assert checked >= 5


def test_p_norm_against_cvxpy_and_within_its_bound_of_the_min_max(rng):
    gamma, wrench, lower, upper = bounded_problems(rng, 40, 6, 3, scale=0.4)
    result = distributors.get("p-norm").distribute(gamma, wrench, lower, upper)
    peaks = distributors.get("min-max").distribute(gamma, wrench, lower, upper).info["peak"]
    checked = 0
    for k in np.flatnonzero(result.status == Status.OK)[:12]:
        tau = cp.Variable(6)
        problem = cp.Problem(cp.Minimize(cp.pnorm(tau, 10)), [gamma[k].T @ tau == wrench[k], tau >= lower, tau <= upper])
        problem.solve(solver=cp.CLARABEL)
        ours = np.linalg.norm(result.torques[k], 10)
        assert ours <= problem.value * (1 + 1e-6) + 1e-9  # as good as cvxpy's optimum, to its tolerance
        np.testing.assert_allclose(result.torques[k], tau.value, rtol=1e-3, atol=1e-4)
        # ‖τ‖∞ ≤ ‖τ‖_p ≤ r^(1/p) ‖τ‖∞: the p-norm optimum's peak is within r^(1/p) of the least peak
        assert np.abs(result.torques[k]).max() <= 6**0.1 * peaks[k] * (1 + 1e-9)
        checked += 1
    assert checked >= 5


@pytest.mark.parametrize(
    "name", ["cable-closed-form", "cable-improved-closed-form", "cable-puncture", "cable-barycentre", "analytic-centre", "p-norm"]
)
def test_every_feasibility_verdict_against_the_min_max_lp(name, rng):
    gamma, wrench, lower, upper = bounded_problems(rng, 150, 5, 3)
    result = distributors.get(name).distribute(gamma, wrench, lower, upper)
    feasible = []
    for k in range(150):
        lp = linprog(np.zeros(5), A_eq=gamma[k].T, b_eq=wrench[k], bounds=list(zip(lower, upper)), method="highs")
        feasible.append(lp.status == 0)
    feasible = np.array(feasible)
    assert np.array_equal(result.status == Status.INFEASIBLE, ~feasible)  # INFEASIBLE exactly where the LP says so
    min_max = distributors.get("min-max").distribute(gamma, wrench, lower, upper)
    assert np.array_equal(result.status == Status.INFEASIBLE, min_max.status == Status.INFEASIBLE)  # and the min-max LP
    if distributors.capabilities(name).complete:
        assert np.all(result.status[feasible] == Status.OK)
    assert np.all(result.limit_violation[result.status == Status.OK] <= 1e-9 * 3)


def test_capacity_margin_against_the_convex_hull_of_the_zonotope_corners(rng):
    for n_actuators, task_dim in [(4, 2), (5, 3), (6, 3)]:
        gamma = rng.normal(size=(1, n_actuators, task_dim))
        lower = rng.uniform(-1, 0.2, (1, n_actuators))
        upper = lower + rng.uniform(0.5, 2, (1, n_actuators))
        wrench = 0.5 * rng.normal(size=(1, task_dim))
        corners = [np.where(np.array(c), upper[0], lower[0]) @ gamma[0] for c in itertools.product([0, 1], repeat=n_actuators)]
        hull = ConvexHull(np.array(corners))
        expected = -(hull.equations[:, :-1] @ wrench[0] + hull.equations[:, -1]).max()
        np.testing.assert_allclose(capacity_margin(gamma, wrench, lower, upper), [expected], rtol=1e-9, atol=1e-12)


def test_wrench_closure_against_an_lp(rng):
    for _ in range(40):
        gamma = rng.normal(size=(1, 5, 3)) + np.array([0.0, 0.0, 0.8])  # often all on one side of a plane
        lp = linprog(
            -np.r_[np.zeros(5), 1],
            A_eq=np.c_[gamma[0].T, np.zeros(3)],
            b_eq=np.zeros(3),
            A_ub=np.c_[-np.eye(5), np.ones(5)],
            b_ub=np.zeros(5),
            bounds=[(0, 1)] * 5 + [(None, 1)],
            method="highs",
        )
        positive = lp.status == 0 and -lp.fun > 1e-9 and np.linalg.matrix_rank(gamma[0]) == 3
        assert wrench_closure(gamma)[0] == positive


def test_cable_cases_hold_the_weight_and_every_run_is_a_row():
    case = cases.get_case("ipanema2-path")
    assert case.weight and case.task_wrench(0).shape == (case.count, 6)
    np.testing.assert_allclose(case.task_wrench(0)[:, 2], 98.1 + case.inertial[:, 2])  # the weight and the inertia
    kinematics = case.kinematics()
    wrench = case.wrench(0, kinematics=kinematics)
    result = distributors.get("cable-barycentre").distribute(kinematics.gamma, wrench, case.lower, case.upper)
    assert set(np.unique(result.status)) <= {Status.OK, Status.INFEASIBLE}
    # the same tensions balance the wrench in metres and newton-metres: Γ of eq. (4) and w themselves
    physical = case.mechanism.gamma(case.points)
    residual = np.einsum("nrd,nr->nd", physical.gamma, result.torques) - case.task_wrench(0)
    assert np.nanmax(np.abs(residual)) < 1e-9 * 400


def test_served_fractions_count_only_answers_for_every_load_within_the_bounds():
    import pandas as pd

    from report.workspace_figures import served_fractions

    analysis = pd.DataFrame({"wrench_feasible_loads": [2, 2, 1, 0]})  # 2 of 4 points feasible for both loads
    peaks = {
        "a": np.array([[1.0, 1.0, np.nan, np.nan], [1.0, 1.0, 1.0, np.nan]]),
        "b": np.array([[1.0, np.nan, np.nan, np.nan]] * 2),
    }
    text = served_fractions(analysis, peaks, loads=2, leaving=["c"])
    assert "at 50% of the grid" in text
    assert "a 50%, b 25%" in text  # a answers both loads at 2 points of 4, b at 1
    assert "c leaves the bounds: no share counts for it." in text


@pytest.mark.parametrize("case_name", ["ipanema2-path", "cogiro-path", "kntu-planar-path"])
def test_centre_methods_are_continuous_along_the_cable_paths(case_name):
    """No jump for the barycentre and the p-norm; the analytic centre, smooth in Γ and w inside P, not even a kink."""
    from benchmarks.analysis.continuity import features
    from benchmarks.run.prepare import prepare_case

    prepared = prepare_case(cases.get_case(case_name))
    case = prepared.case
    found = {}
    for name in ("cable-barycentre", "analytic-centre", "p-norm", "cable-improved-closed-form"):
        wrench = case.wrench(0, kinematics=prepared.kinematics)
        result = distributors.get(name).distribute(prepared.kinematics.gamma, wrench, case.lower, case.upper)
        torques = np.where(result.ok[:, None], result.torques, np.nan)
        found[name] = [feature.kind for feature in features(prepared, name, 0, torques) if feature.confirmed]
    assert "jump" not in found["cable-barycentre"] + found["p-norm"] + found["analytic-centre"]
    assert found["analytic-centre"] == []
    if case_name == "ipanema2-path":  # fixing a cable at its bound switches the answer: its slope changes
        assert "kink" in found["cable-improved-closed-form"]


def test_a_cable_geometry_of_ones_own_from_a_case_file(tmp_path):
    from benchmarks.suite.case_files import CaseFileError, load_case_file

    geometry = CableDrivenPlatform.published("IPAnema 2")
    text = f"""
[[case]]
name = "ipanema-like"
mechanism = "cable-platform"
parameters = {{ anchors = {geometry.anchors.tolist()}, attachments = {geometry.attachments.tolist()}, \
min_tension = 0.0, max_tension = 200.0, mass = 10.0, centre_of_mass = [0, 0, 0.5] }}
path = {{ start = [-2, -1, 4, 0.2, -0.4, 0.1], end = [2, 1, 2, 0.3, 0, -0.2], points = 11 }}
loads = [[0, 0, 0, 0, 0, 0]]
weight = true
"""
    (tmp_path / "cables.toml").write_text(text, encoding="utf-8")
    (case,) = load_case_file(tmp_path / "cables.toml")
    assert case.weight and case.lower.tolist() == [0.0] * 8 and case.upper.tolist() == [200.0] * 8  # the robot's bounds
    builtin = cases.get_case("ipanema2-path")  # the same robot and path: the same Γ and weight at the ends
    np.testing.assert_allclose(case.task_wrench(0)[[0, -1]], builtin.task_wrench(0)[[0, -1]], rtol=1e-12)  # at rest
    bad = '[[case]]\nname = "x"\nmechanism = "cable-robot"\npath = { start = [0, 0], end = [0.1, 0], points = 3 }\n'
    (tmp_path / "bad.toml").write_text(bad + "loads = [[0, 1]]\nweight = true\n", encoding="utf-8")
    with pytest.raises(CaseFileError, match=r"weight.*no modelled mass"):
        load_case_file(tmp_path / "bad.toml")


def test_puncture_with_nowhere_to_move_misses_cleanly(rng):
    """Symmetric bounds: τ_m = 0, so the line does not move; a min-norm τ outside the bounds is a miss, not a NaN."""
    import warnings

    gamma, wrench = rng.normal(size=(20, 4, 2)), 3.0 * rng.normal(size=(20, 2))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = distributors.get("cable-puncture").distribute(gamma, wrench, -1.0, 1.0)
    minimum_norm = distributors.get("min-norm").distribute(gamma, wrench).torques
    inside = np.abs(minimum_norm).max(axis=1) <= 1.0
    assert inside.any() and (~inside).any()
    np.testing.assert_allclose(result.torques[inside], minimum_norm[inside], rtol=1e-12, atol=1e-12)
    assert np.all(result.status[~inside] != Status.OK)
