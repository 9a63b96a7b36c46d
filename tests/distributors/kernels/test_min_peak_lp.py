"""The minimum-peak LP's compiled certificate (``kernels/baselines/min_peak_lp.py``) and ``min-max``'s daqp fast path.

The dual bound is held to hand-derived values and, for random multipliers, to the optimum of an independent LP
(scipy's HiGHS, weak duality: every bound lies below it); the polished answer's peak to the same optimum.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

import distributors
from distributors.kernels.baselines.min_peak_lp import certify_peak_lp, peak_dual_bound, peak_lp_layout
from distributors.prepared.call import FAST


def least_peak(gamma, wrench, lower, upper):
    """min t s.t. Γᵀτ = w, −t ≤ τ ≤ t, l ≤ τ ≤ u by scipy's linprog (HiGHS): the optimum, or None if infeasible."""
    n_actuators, task_dim = gamma.shape
    eye = np.eye(n_actuators)
    result = linprog(
        np.r_[np.zeros(n_actuators), 1.0],
        A_ub=np.block([[eye, -np.ones((n_actuators, 1))], [-eye, -np.ones((n_actuators, 1))]]),
        b_ub=np.zeros(2 * n_actuators),
        A_eq=np.c_[gamma.T, np.zeros(task_dim)],
        b_eq=wrench,
        bounds=[(None if np.isinf(a) else a, None if np.isinf(b) else b) for a, b in zip(lower, upper)] + [(0, None)],
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    return result.fun if result.status == 0 else None


def test_the_dual_bound_of_hand_derived_instances():
    """Three actuators, one task coordinate, Γ = (1, 1, 1), w = 3: without limits the least peak is 1, and y = 1/3
    gives φ(t) = t + 1 − t = 1; with u₁ = 0.5 it is 1.25 (τ = 0.5, 1.25, 1.25), and y = 1/2 gives φ's minimum at the
    breakpoint t = 0.5: 0.5 + 1.5 − 3·0.25 = 1.25. A y too large along the unbounded actuators gives −inf."""
    gamma, wrench = np.ones((3, 1)), np.array([3.0])
    free = np.full(3, np.inf)
    assert peak_dual_bound(gamma, wrench, -free, free, np.array([1 / 3])) == pytest.approx(1.0)
    upper = np.array([0.5, np.inf, np.inf])
    assert peak_dual_bound(gamma, wrench, -free, upper, np.array([0.5])) == pytest.approx(1.25)
    assert peak_dual_bound(gamma, wrench, -free, free, np.array([1.0])) == -np.inf


@pytest.mark.parametrize("shape", [(4, 2), (9, 6), (12, 6)])
def test_any_multipliers_bound_the_least_peak_from_below(shape, rng):
    """Weak duality: g(y) ≤ p* for every y, limits or not, p* from an independent LP."""
    n_actuators, task_dim = shape
    for _ in range(20):
        gamma, wrench = rng.normal(size=shape), rng.normal(size=task_dim)
        limit = np.full(n_actuators, rng.uniform(0.5, 3.0)) if rng.random() < 0.7 else np.full(n_actuators, np.inf)
        optimum = least_peak(gamma, wrench, -limit, limit)
        if optimum is None:
            continue
        for _ in range(10):
            y = rng.normal(size=task_dim) * rng.uniform(0.01, 2.0)
            assert peak_dual_bound(gamma, wrench, -limit, limit, y) <= optimum * (1 + 1e-9) + 1e-12


@pytest.mark.parametrize(("shape", "released"), [((4, 2), 0), ((9, 6), 0), ((12, 6), 0), ((12, 6), 6), ((9, 6), 2)])
def test_daqps_answer_polished_meets_its_bound_at_the_least_peak(shape, released, rng):
    """daqp's LP (a zero Hessian) on random instances with active limits: the polished peak and its dual bound are
    the independent optimum within 1e-9, and the bound never exceeds it; also with the last ``released`` rows of Γ
    zero (a released arm's actuators are free: fewer active constraints than columns)."""
    import daqp

    n_actuators, task_dim = shape
    certified = feasible = 0
    for _ in range(30):
        gamma, wrench = rng.normal(size=shape), rng.normal(size=task_dim)
        gamma[n_actuators - released :] = 0.0
        free = least_peak(gamma, wrench, np.full(n_actuators, -np.inf), np.full(n_actuators, np.inf))
        limit = np.full(n_actuators, 1.2 * free)
        lower, upper = -limit, limit
        lower[-1 if released else 0] = 0.5 * free  # one actuator held away from zero: its bound binds or the peak moves
        optimum = least_peak(gamma, wrench, lower, upper)
        if optimum is None:
            continue
        feasible += 1
        eye = np.eye(n_actuators)
        rows = np.vstack([np.c_[gamma.T, np.zeros(task_dim)], np.c_[eye, -np.ones(n_actuators)], np.c_[eye, np.ones(n_actuators)]])
        big = np.full(n_actuators, 1e30)
        high = np.r_[upper, 1e30, wrench, np.zeros(n_actuators), big]
        low = np.r_[lower, 0.0, wrench, -big, np.zeros(n_actuators)]
        sense = np.zeros(high.size, dtype=np.intc)
        sense[n_actuators + 1 : n_actuators + 1 + task_dim] = 5
        answer, _, flag, _ = daqp.solve(np.zeros((n_actuators + 1,) * 2), np.r_[np.zeros(n_actuators), 1.0], rows, high, low, sense)
        assert flag >= 1
        torques = np.empty(n_actuators)
        floats, integers = peak_lp_layout(n_actuators, task_dim)
        space, pivots = np.full(floats, np.nan), np.zeros(integers, dtype=np.int64)  # NaN: nothing is read unwritten
        peak, bound = certify_peak_lp(gamma, wrench, lower, upper, 1.0, 1.0, answer, torques, space, pivots)
        assert bound <= optimum * (1 + 1e-9)
        assert peak == pytest.approx(np.abs(torques).max())
        np.testing.assert_allclose(gamma.T @ torques, wrench, atol=1e-9 * (1 + np.abs(wrench).max()))
        assert np.all(torques <= upper + 1e-9) and np.all(torques >= lower - 1e-9)
        if peak - bound <= 1e-9 * peak:
            certified += 1
            assert peak == pytest.approx(optimum, rel=1e-8)
    assert feasible >= 10 and certified >= 0.9 * feasible  # the polished vertex is certified nearly always


def test_min_max_prepared_calls_answer_on_daqp_and_fall_back_to_highs_when_uncertified(rng, monkeypatch):
    """On a path of (9, 6) instances with active limits, the prepared call's peak is distribute's (HiGHS) and the
    independent LP's; with the certificate made impossible (PEAK_RTOL < 0) the warm HiGHS model answers the same."""
    import distributors.methods.baselines.min_max as min_max

    start, end = rng.normal(size=(9, 6)), rng.normal(size=(9, 6))
    wrench = rng.normal(size=6)
    path = [start + 0.02 * s * (end - start) for s in np.linspace(0.0, 1.0, 20)]
    free = max(least_peak(gamma, wrench, np.full(9, -np.inf), np.full(9, np.inf)) for gamma in path)
    limit = 1.5 * free
    method = distributors.get("min-max")
    for rtol in (min_max.PEAK_RTOL, -1.0):
        monkeypatch.setattr(min_max, "PEAK_RTOL", rtol)
        call = method.prepare(9, 6, -limit, limit)
        for gamma in path:
            answer = call(gamma, wrench)
            assert answer.answered_by == FAST and answer.status == distributors.Status.OK
            reference = method.distribute(gamma, wrench, -limit, limit)
            assert answer.info["peak"] == pytest.approx(float(np.ravel(reference.info["peak"])[0]), rel=1e-8)
            assert answer.info["peak"] == pytest.approx(least_peak(gamma, wrench, np.full(9, -limit), np.full(9, limit)), rel=1e-8)


def test_a_batch_with_shared_limits_runs_on_the_warm_daqp_lp_and_leaves_the_rest_to_highs(rng):
    """``distribute`` of a (9, 6) batch with one limit for all: the feasible instances are settled by the warm daqp
    stage (its solver status), their peaks the independent LP's; those the limits cannot balance are INFEASIBLE, as
    with a fresh HiGHS LP per instance (``method="highs-ds"``); and the batch is bitwise the same when repeated."""
    import distributors.methods.baselines.min_max as min_max

    gamma, wrench = rng.normal(size=(40, 9, 6)), rng.normal(size=(40, 6))
    free = [least_peak(g, w, np.full(9, -np.inf), np.full(9, np.inf)) for g, w in zip(gamma, wrench)]
    limit = float(np.median(free))  # about half the instances cannot be balanced within it
    result = distributors.get("min-max").distribute(gamma, wrench, -limit, limit)
    fresh = distributors.get("min-max", method="highs-ds").distribute(gamma, wrench, -limit, limit)
    np.testing.assert_array_equal(result.status, fresh.status)
    ok = result.ok
    assert 5 <= ok.sum() <= 35
    statuses = np.asarray(result.solver.solver_status)
    assert (statuses[ok] == min_max.WARM_LP_STATUS).mean() >= 0.9
    for k in np.flatnonzero(ok):
        expected = least_peak(gamma[k], wrench[k], np.full(9, -limit), np.full(9, limit))
        assert np.abs(result.torques[k]).max() == pytest.approx(expected, rel=1e-8)
    again = distributors.get("min-max").distribute(gamma, wrench, -limit, limit)
    assert again.torques.tobytes() == result.torques.tobytes()


def test_the_warm_lp_blocks_change_nothing(rng, monkeypatch):
    """The warm LP stage runs in compiled blocks around one model kept across them: in blocks of 7 (and of 1) the
    batch's statuses, solver statuses and τ are bitwise those of one block, and its infeasible instances too."""
    import distributors.methods.baselines.min_max as min_max

    gamma, wrench = rng.normal(size=(40, 9, 6)), rng.normal(size=(40, 6))
    limit = float(np.median([least_peak(g, w, np.full(9, -np.inf), np.full(9, np.inf)) for g, w in zip(gamma, wrench)]))
    gamma[5, :, 2] = np.nan  # not finite: never solved, in whichever block
    one = distributors.get("min-max").distribute(gamma, wrench, -limit, limit)
    assert one.status[5] == distributors.Status.INVALID and (one.status == distributors.Status.INFEASIBLE).any()
    for size in (7, 1):
        monkeypatch.setattr(min_max, "LP_BLOCK", size)
        blocks = distributors.get("min-max").distribute(gamma, wrench, -limit, limit)
        np.testing.assert_array_equal(blocks.status, one.status)
        np.testing.assert_array_equal(np.asarray(blocks.solver.solver_status), np.asarray(one.solver.solver_status))
        assert blocks.torques.tobytes() == one.torques.tobytes()


def test_an_answer_between_two_vertices_is_polished_to_the_feasible_one():
    """KNTU's planar cable robot near its grid's edge (tensions ≥ 1 mN): daqp's LP answer has one cable below its
    least tension by 1e-7 of the peak and a second at it, where the optimum has the first at its bound and the second
    above (two balance rows nearly opposite). Both bounds look active, one row too many; the polished answer drops one
    and keeps the limits. Every instance of the grid (its fifth load) is answered as a fresh HiGHS LP per instance
    answers it, the peaks to 1e-8; before, the warm HiGHS model met those instances from far away and answered five
    of them 5e-8 outside the limits (FAILED)."""
    from benchmarks.suite.cases import get_case

    case = get_case("kntu-planar-grid")
    kinematics = case.kinematics()
    wrench = case.wrench(4, kinematics=kinematics)
    gamma = kinematics.gamma
    result = distributors.get("min-max").distribute(gamma, wrench, case.lower, case.upper)
    fresh = distributors.get("min-max", method="highs-ds").distribute(gamma, wrench, case.lower, case.upper)
    np.testing.assert_array_equal(result.status, fresh.status)
    assert result.ok.sum() >= 1500
    for k in np.flatnonzero(result.ok):
        assert np.abs(result.torques[k]).max() == pytest.approx(np.abs(fresh.torques[k]).max(), rel=1e-8)


def test_a_warm_answer_outside_the_checks_gets_a_fresh_lp(rng, monkeypatch):
    """With the daqp stage made unable to certify and the warm HiGHS model made to answer 1e-6 outside the limits,
    ``distribute`` still answers every feasible instance, by the fresh LP of the last stage (its solver status), at
    the independent optimum; without that stage those instances would be FAILED ("inaccurate")."""
    import distributors.methods.baselines.min_max as min_max

    monkeypatch.setattr(min_max, "PEAK_RTOL", -1.0)
    original = min_max.MinimumPeak._highspy_solver

    def spoiled(self, problem):
        solve = original(self, problem)

        def answer(gamma, wrench, lower, upper):
            torques, text, info = solve(gamma, wrench, lower, upper)
            return (None if torques is None else torques * (1 + 1e-6)), text, info  # just beyond the limit that binds

        return answer

    monkeypatch.setattr(min_max.MinimumPeak, "_highspy_solver", spoiled)
    gamma, wrench = rng.normal(size=(12, 9, 6)), rng.normal(size=(12, 6))
    limit = 1.3 * max(least_peak(g, w, np.full(9, -np.inf), np.full(9, np.inf)) for g, w in zip(gamma, wrench))
    result = distributors.get("min-max").distribute(gamma, wrench, -limit, limit)
    assert result.ok.all()
    statuses = set(np.asarray(result.solver.solver_status).tolist())
    assert statuses and "Optimal" not in statuses  # linprog's texts, not the warm highspy model's "Optimal"
    for k in range(12):
        expected = least_peak(gamma[k], wrench[k], np.full(9, -limit), np.full(9, limit))
        assert np.abs(result.torques[k]).max() == pytest.approx(expected, rel=1e-8)
