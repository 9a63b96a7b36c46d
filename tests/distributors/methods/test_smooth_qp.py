"""smooth-qp against closed forms and against a second QP solver."""

from __future__ import annotations

import numpy as np
import qpsolvers

import distributors
from distributors import Status
from tests.conftest import well_conditioned


def trajectory(rng, length=25, n_actuators=4, task_dim=2):
    """A smooth Γ(s) and w(s) along s: a random base Γ plus slow sinusoidal drift."""
    base, load = well_conditioned(rng, 1, n_actuators, task_dim, max_cond=10)
    s = np.linspace(0, 1, length)[:, None, None]
    drift = rng.normal(size=(1, n_actuators, task_dim))
    gamma = base + 0.3 * np.sin(3 * s) * drift
    wrench = load + 0.2 * np.cos(2 * s[:, :, 0])
    return gamma, wrench


def test_unconstrained_steps_match_the_closed_form(rng):
    """Without limits, step k is the projection of c = λ/(1+λ) τ_{k−1} onto Γ_kᵀτ = w_k."""
    gamma, wrench = trajectory(rng)
    smoothing = 2.5
    result = distributors.get("smooth-qp", smoothing=smoothing).distribute(gamma, wrench)
    assert result.all_ok()
    previous = None
    for k in range(len(gamma)):
        centre = np.zeros(4) if previous is None else smoothing / (1 + smoothing) * previous
        expected = centre + np.linalg.pinv(gamma[k].T) @ (wrench[k] - gamma[k].T @ centre)
        np.testing.assert_allclose(result.torques[k], expected, atol=1e-8)
        previous = expected


def test_steps_with_limits_match_quadprog(rng):
    gamma, wrench = trajectory(rng)
    smoothing = 1.0
    peaks = distributors.get("min-max").distribute(gamma, wrench).info["peak"]
    limit = 1.15 * peaks.max()
    result = distributors.get("smooth-qp", smoothing=smoothing).distribute(gamma, wrench, -limit, limit)
    assert result.all_ok(), result.messages
    previous = None
    for k in range(len(gamma)):
        linear = np.zeros(4) if previous is None else -2 * smoothing * previous
        expected = qpsolvers.solve_qp(
            2 * (1 + smoothing) * np.eye(4),
            linear,
            A=gamma[k].T,
            b=wrench[k],
            lb=-limit * np.ones(4),
            ub=limit * np.ones(4),
            solver="quadprog",
        )
        np.testing.assert_allclose(result.torques[k], expected, atol=1e-7)
        previous = expected


def test_smoothing_reduces_total_variation(rng):
    gamma, wrench = trajectory(rng, length=60)
    plain = distributors.get("smooth-qp", smoothing=0.0).distribute(gamma, wrench).torques
    smooth = distributors.get("smooth-qp", smoothing=20.0).distribute(gamma, wrench).torques
    np.testing.assert_allclose(plain, distributors.get("min-norm").distribute(gamma, wrench).torques, atol=1e-8)
    assert np.abs(np.diff(smooth, axis=0)).sum() < np.abs(np.diff(plain, axis=0)).sum()


def test_independent_trajectories_along_the_first_axis(rng):
    first, load_first = trajectory(rng)
    second, load_second = trajectory(rng)
    together = distributors.get("smooth-qp").distribute(np.stack([first, second]), np.stack([load_first, load_second]))
    alone = distributors.get("smooth-qp").distribute(second, load_second)
    np.testing.assert_allclose(together.torques[1], alone.torques, atol=1e-9)


def test_an_invalid_step_does_not_break_the_trajectory(rng):
    gamma, wrench = trajectory(rng, length=10)
    gamma[4, 0, 0] = np.nan
    result = distributors.get("smooth-qp").distribute(gamma, wrench)
    assert result.status[4] == Status.INVALID
    assert (np.delete(result.status, 4) == Status.OK).all()


def test_no_false_infeasibility_next_to_the_feasibility_boundary():
    """Fig. 3's path with |τ| ≤ 1 is infeasible at its start and barely feasible just after: OSQP's own
    infeasibility test must agree with quadprog's statuses there (it did not at default tolerances)."""
    from benchmarks.suite import cases

    case = cases.get_case("paper-horizontal-limits")
    gamma = case.mechanism.gamma(case.points[:60], ordered=True).gamma
    smooth = distributors.get("smooth-qp").distribute(gamma, case.loads[0], case.lower, case.upper)
    exact = distributors.get("qp-quadprog").distribute(gamma, case.loads[0], case.lower, case.upper)
    np.testing.assert_array_equal(smooth.status, exact.status)
    assert (exact.status == Status.INFEASIBLE).sum() > 0 and (exact.status == Status.OK).sum() > 0
