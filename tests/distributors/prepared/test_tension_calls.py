"""``cable-closed-form``'s prepared call: τ = τ_m + pinv(Γᵀ)(w − Γᵀτ_m) within the bounds, else ``distribute`` decides."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors import Status
from distributors.prepared.call import FAST, GENERAL


def test_the_closed_form_on_the_fast_path_is_pott_s_and_its_failures_are_settled_as_distribute_settles_them(rng):
    """Loads from well inside the bounds to beyond them: Pott's τ where it is within the bounds; where it is not, the
    verdict and message of distribute, FAILED (the problem feasible: an independent LP finds a τ) or INFEASIBLE (the
    LP finds none), each from the fast path."""
    from distributors.methods.tension.closed_forms import FEASIBLE_MESSAGE

    method = distributors.get("cable-closed-form")
    lower, upper = np.full(8, 1.0), np.full(8, 10.0)
    call = method.prepare(8, 6, lower, upper)
    assert call.has_fast_path
    middle = 0.5 * (lower + upper)
    outcomes = {Status.OK: 0, Status.FAILED: 0, Status.INFEASIBLE: 0}
    for k in range(40):
        gamma = rng.normal(size=(8, 6))
        wrench = gamma.T @ middle + rng.normal(size=6) * (0.5 + k / 4)  # from well inside the bounds to beyond them
        answer = call(gamma, wrench)
        reference = method.distribute(gamma, wrench, lower, upper)
        assert answer.status == Status(int(reference.status)) and answer.messages == str(reference.messages[()])
        assert answer.answered_by == FAST
        outcomes[answer.status] += 1
        if answer.ok:
            expected = middle + np.linalg.pinv(gamma.T) @ (wrench - gamma.T @ middle)  # Pott et al. (2009), by hand
            np.testing.assert_allclose(answer.torques, expected, atol=1e-9 * np.abs(expected).max())
            assert (answer.torques >= lower - 1e-9).all() and (answer.torques <= upper + 1e-9).all()
        elif answer.status == Status.FAILED:
            assert answer.messages.endswith(FEASIBLE_MESSAGE) and feasible_by_lp(gamma, wrench, lower, upper)
        else:
            assert not feasible_by_lp(gamma, wrench, lower, upper)
    assert min(outcomes.values()) >= 3  # each outcome met


def test_a_missing_bound_leaves_every_call_to_distribute():
    call = distributors.get("cable-closed-form").prepare(4, 2, np.full(4, 1.0), None)
    assert not call.has_fast_path
    answer = call(np.vstack([np.eye(2), np.ones((2, 2))]), np.array([1.0, 2.0]))
    assert answer.status == Status.INVALID and answer.answered_by == GENERAL


TENSION_METHODS = [name for name in distributors.names() if distributors.capabilities(name).family == "tension distribution"]


def prepared_tension_call(name):
    """The method, its prepared call at d = 6 with bounds [1, 10] N, and the bounds (r = 8, or 7 for a method that
    takes at most one degree of redundancy)."""
    method = distributors.get(name)
    n_actuators = 8 if (method.capabilities.max_redundancy or 2) >= 2 else 7
    lower, upper = np.full(n_actuators, 1.0), np.full(n_actuators, 10.0)
    return method, method.prepare(n_actuators, 6, lower, upper), lower, upper


@pytest.mark.parametrize("name", TENSION_METHODS)
def test_every_tension_method_answers_feasible_instances_on_the_fast_path(name, rng):
    """Loads from well inside the bounds: each method's own τ, on the fast path, equal to distribute's; within the
    bounds and balanced (checked here)."""
    method, call, lower, upper = prepared_tension_call(name)
    n_actuators = lower.size
    fast = 0
    for _ in range(6):
        gamma = rng.normal(size=(n_actuators, 6))
        wrench = gamma.T @ rng.uniform(3.0, 8.0, n_actuators)  # balanced by tensions strictly inside
        answer = call(gamma, wrench)
        reference = method.distribute(gamma, wrench, lower, upper)
        assert answer.status == Status(int(reference.status))
        if answer.ok:
            np.testing.assert_allclose(answer.torques, reference.torques, atol=1e-9 * np.abs(reference.torques).max())
            assert (answer.torques >= lower - 1e-8).all() and (answer.torques <= upper + 1e-8).all()
            assert np.abs(gamma.T @ answer.torques - wrench).max() <= 1e-8 * np.abs(wrench).max()
            fast += answer.answered_by == FAST
    assert fast >= 4


def feasible_by_lp(gamma, wrench, lower, upper) -> bool:
    """An independent feasibility LP (scipy's HiGHS): some lower ≤ τ ≤ upper with Γᵀτ = w."""
    from scipy.optimize import linprog

    found = linprog(np.zeros(gamma.shape[0]), A_eq=gamma.T, b_eq=wrench, bounds=list(zip(lower, upper)), method="highs")
    return found.status == 0


@pytest.mark.parametrize("name", TENSION_METHODS)
def test_infeasible_instances_are_proven_on_the_fast_path_as_distribute_proves_them(name, rng):
    """Loads from inside the bounds' reach to far beyond it: an instance the fast path calls INFEASIBLE is one an
    independent LP finds infeasible, with distribute's status and message, and it never leaves the fast path for it."""
    method, call, lower, upper = prepared_tension_call(name)
    n_actuators = lower.size
    proven = 0
    for k in range(30):
        gamma = rng.normal(size=(n_actuators, 6))
        wrench = gamma.T @ rng.uniform(3.0, 8.0, n_actuators) + rng.normal(size=6) * k
        answer = call(gamma, wrench)
        reference = method.distribute(gamma, wrench, lower, upper)
        assert answer.status == Status(int(reference.status)) and answer.messages == str(reference.messages[()])
        if answer.status == Status.INFEASIBLE:
            assert not feasible_by_lp(gamma, wrench, lower, upper)
            assert answer.answered_by == FAST and np.isnan(answer.torques).all()
            proven += 1
    assert proven >= 10
