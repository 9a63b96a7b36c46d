"""The direct daqp call and the closed form for instances without limits, against the qpsolvers path."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors import Status


def limited_batch(rng, count=400, n_actuators=4):
    """Random Γ, w and limits: symmetric, one-sided, none, and infeasible ones among them."""
    gamma, wrench = rng.normal(size=(count, n_actuators, 2)), 0.4 * rng.normal(size=(count, 2))
    upper = np.where(rng.random((count, n_actuators)) < 0.7, rng.uniform(0.2, 1.0, (count, n_actuators)), np.inf)
    lower = np.where(rng.random((count, n_actuators)) < 0.7, -rng.uniform(0.2, 1.0, (count, n_actuators)), -np.inf)
    lower[::5], upper[::5] = -np.inf, np.inf  # every fifth has none
    return gamma, wrench, lower, upper


def test_daqp_direct_equals_daqp_through_qpsolvers(rng):
    gamma, wrench, lower, upper = limited_batch(rng)
    direct = distributors.get("qp-daqp").distribute(gamma, wrench, lower, upper)
    wrapped = distributors.get("qp-daqp", direct=False).distribute(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(direct.status, wrapped.status)
    assert {Status.OK, Status.INFEASIBLE} <= set(direct.status.tolist())
    np.testing.assert_allclose(direct.torques, wrapped.torques, rtol=0, atol=1e-12)
    failed = direct.solver.solver_status[direct.status == Status.INFEASIBLE]
    assert all(text.startswith("not solved (daqp exit flag") for text in failed)


@pytest.mark.parametrize("name", ["qp-osqp", "qp-clarabel"])
def test_direct_paths_give_the_qpsolvers_answers_bit_for_bit(name, rng):
    """The direct OSQP and Clarabel calls hand the solver the matrices (and cones) qpsolvers builds: the answers,
    statuses and backend texts are identical, on limits of every pattern (none, one-sided, infeasible); and every
    instance gets its own solver, so an instance's answer does not depend on the others (the batch reversed gives
    the same rows)."""
    gamma, wrench, lower, upper = limited_batch(rng, count=120)
    direct = distributors.get(name).distribute(gamma, wrench, lower, upper)
    wrapped = distributors.get(name, direct=False).distribute(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(direct.status, wrapped.status)
    assert {Status.OK, Status.INFEASIBLE} <= set(direct.status.tolist())
    np.testing.assert_array_equal(direct.torques, wrapped.torques)
    np.testing.assert_array_equal(direct.solver.solver_status, wrapped.solver.solver_status)
    limited = (direct.solver.solver_status == "solved") & (np.isfinite(lower) | np.isfinite(upper)).any(axis=1)
    assert limited.any() and (direct.solver.iterations[limited] > 0).all()  # the backend's own count: the direct path ran
    reversed_order = distributors.get(name).distribute(gamma[::-1], wrench[::-1], lower[::-1], upper[::-1])
    np.testing.assert_array_equal(reversed_order.torques[::-1], direct.torques)


@pytest.mark.parametrize("name", ["qp-osqp", "smooth-qp"])
def test_osqp_solvers_get_the_default_algebra_looked_up_once(name, rng, monkeypatch):
    """Every OSQP solver our paths build uses the linear-algebra backend that ``osqp.OSQP()`` would pick
    (``osqp.default_algebra()``, which honours OSQP_ALGEBRA_BACKEND), and the look-up is made once per batch,
    not once per instance."""
    import osqp

    picked, built = [], []
    original_default, original_solver = osqp.default_algebra, osqp.OSQP

    def counted_default():
        picked.append(original_default())
        return picked[-1]

    class Recorded(original_solver):
        def __init__(self, *args, **kwargs):
            built.append(kwargs.get("algebra"))
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(osqp, "default_algebra", counted_default)
    monkeypatch.setattr(osqp, "OSQP", Recorded)
    gamma, wrench, lower, upper = limited_batch(rng, count=40)
    if name == "smooth-qp":  # one trajectory of 40 steps within loose limits, so that several solvers are built
        gamma, wrench, lower, upper = gamma[None], wrench[None], np.full((1, 40, 4), -9.0), np.full((1, 40, 4), 9.0)
    result = distributors.get(name).distribute(gamma, wrench, lower, upper)
    assert result.ok.any()
    assert built and set(built) == {original_default()}
    assert 1 <= len(picked) < len(built) or len(built) == 1


def test_daqp_direct_agrees_with_quadprog(rng):
    gamma, wrench, lower, upper = limited_batch(rng, n_actuators=5)
    daqp = distributors.get("qp-daqp").distribute(gamma, wrench, lower, upper)
    quadprog = distributors.get("qp-quadprog").distribute(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(daqp.status, quadprog.status)
    np.testing.assert_allclose(daqp.torques, quadprog.torques, rtol=0, atol=1e-9)


@pytest.mark.parametrize("weights", [None, (1.0, 2.0, 3.0, 0.5)])
def test_closed_form_without_limits_equals_the_solver(weights, rng):
    gamma, wrench, lower, upper = limited_batch(rng)
    closed = distributors.get("qp", weights=weights).distribute(gamma, wrench, lower, upper)
    solver = distributors.get("qp-quadprog", weights=weights).distribute(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(closed.status, solver.status)
    np.testing.assert_allclose(closed.torques, solver.torques, rtol=0, atol=1e-12)
    none = np.isneginf(lower).all(axis=1) & np.isposinf(upper).all(axis=1)
    assert none.sum() >= 80
    assert (closed.solver.solver_status[none] == "closed form (no limits)").all()
    assert not (closed.solver.solver_status[~none] == "closed form (no limits)").any()
    # the closed form is the KKT point: W τ = Γ λ for some λ, i.e. W τ lies in the range of Γ
    diagonal = np.ones(4) if weights is None else np.array(weights)
    scaled = closed.torques[none] * diagonal
    multipliers = np.linalg.lstsq(gamma[none][0], scaled[0], rcond=None)[0]
    np.testing.assert_allclose(gamma[none][0] @ multipliers, scaled[0], atol=1e-12)


def test_unlimited_option_is_checked():
    with pytest.raises(ValueError, match="unlimited must be 'solver' or 'closed-form'; got 'fast'"):
        distributors.get("qp", unlimited="fast")


def test_one_limit_pattern_for_the_batch_gives_the_qpsolvers_answers(rng):
    gamma, wrench = rng.normal(size=(300, 4, 2)), 0.4 * rng.normal(size=(300, 2))
    direct = distributors.get("qp-quadprog").distribute(gamma, wrench, -0.6, 0.6)
    wrapped = distributors.get("qp-quadprog", direct=False).distribute(gamma, wrench, -0.6, 0.6)
    np.testing.assert_array_equal(direct.status, wrapped.status)
    assert {Status.OK, Status.INFEASIBLE} <= set(direct.status.tolist())
    np.testing.assert_allclose(direct.torques, wrapped.torques, rtol=0, atol=1e-12)


def test_infeasible_verdicts_agree_with_an_independent_lp(rng):
    from scipy.optimize import linprog

    gamma, wrench, lower, upper = limited_batch(rng, count=200)
    wrench *= 3.0  # more of them infeasible
    result = distributors.get("qp-quadprog").distribute(gamma, wrench, lower, upper)
    infeasible = result.status == Status.INFEASIBLE
    assert infeasible.sum() >= 10
    assert all("Farkas certificate" in message for message in result.messages[infeasible])
    for k in range(200):
        bounds = [(None if np.isinf(a) else a, None if np.isinf(b) else b) for a, b in zip(lower[k], upper[k])]
        lp = linprog(np.zeros(4), A_eq=gamma[k].T, b_eq=wrench[k], bounds=bounds, method="highs")
        assert (lp.status == 2) == bool(infeasible[k]), k


def test_a_gram_matrix_singular_in_floating_point_goes_to_the_solver():
    gamma = np.array([[[1.0, 2.0], [2.0, 4.0], [3.0, 6.0], [1.0, 2.0 + 1e-12]], [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [2.0, 1.0]]])
    wrench = np.array([[1.0, 2.0], [1.0, 2.0]])
    closed = distributors.get("qp", rcond=1e-30).distribute(gamma, wrench)
    solver = distributors.get("qp-quadprog", fallback="auto", rcond=1e-30).distribute(gamma, wrench)  # the same backends as qp
    np.testing.assert_array_equal(closed.status, solver.status)
    assert closed.solver.solver_status[1] == "closed form (no limits)"
    assert closed.solver.solver_status[0] != "closed form (no limits)"


def test_a_batch_with_one_limit_runs_on_one_warm_daqp_model(rng):
    """qp and qp-daqp on a batch whose instances share their limits: the answers of an independent backend
    (quadprog, qp-quadprog, which has no warm stage), in any order of the batch, each settled by the warm model
    where it is feasible; infeasible instances keep the backend's verdict."""
    from distributors.methods.baselines.qp_prepared import WARM_STATUS

    gamma, wrench = rng.normal(size=(300, 9, 6)), rng.normal(size=(300, 6))
    wrench[::7] *= 40.0  # out of the limits' reach
    reference = distributors.get("qp-quadprog").distribute(gamma, wrench, -0.8, 0.8)
    assert {Status.OK, Status.INFEASIBLE} <= set(reference.status.tolist())
    ok = reference.status == Status.OK
    for name in ("qp", "qp-daqp"):
        answer = distributors.get(name).distribute(gamma, wrench, -0.8, 0.8)
        np.testing.assert_array_equal(answer.status, reference.status)
        np.testing.assert_allclose(answer.torques[ok], reference.torques[ok], rtol=0, atol=1e-9)
        assert (answer.solver.solver_status[ok] == WARM_STATUS).all()
        assert not (answer.solver.solver_status[~ok] == WARM_STATUS).any()
        backwards = distributors.get(name).distribute(gamma[::-1], wrench[::-1], -0.8, 0.8)
        np.testing.assert_allclose(backwards.torques[::-1][ok], answer.torques[ok], rtol=0, atol=1e-9)
    own = distributors.get("qp-daqp").distribute(gamma, wrench, -0.8 * rng.uniform(0.9, 1.1, (300, 9)), 0.8)
    assert not (own.solver.solver_status == WARM_STATUS).any()  # limits of its own per instance: the backend's stage


def test_the_warm_model_blocks_change_nothing(rng, monkeypatch):
    """The warm-model stage runs in compiled blocks around one daqp model kept across them: in blocks of 7 (and of 1)
    the statuses, solver statuses and τ are bitwise those of one block, with infeasible and non-finite instances
    among them."""
    import distributors.methods.baselines.qp_prepared as qp_prepared

    gamma, wrench = rng.normal(size=(60, 9, 6)), rng.normal(size=(60, 6))
    wrench[::7] *= 40.0  # out of the limits' reach
    wrench[3, 1] = np.inf
    one = distributors.get("qp-daqp").distribute(gamma, wrench, -0.8, 0.8)
    assert one.status[3] == Status.INVALID and (one.status == Status.INFEASIBLE).any() and one.ok.sum() > 30
    for size in (7, 1):
        monkeypatch.setattr(qp_prepared, "BLOCK", size)
        blocks = distributors.get("qp-daqp").distribute(gamma, wrench, -0.8, 0.8)
        np.testing.assert_array_equal(blocks.status, one.status)
        np.testing.assert_array_equal(np.asarray(blocks.solver.solver_status), np.asarray(one.solver.solver_status))
        assert blocks.torques.tobytes() == one.torques.tobytes()
