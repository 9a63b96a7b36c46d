"""Infeasible instances settled on the prepared call's fast path: the limits QP through its warm daqp model.

An instance is INFEASIBLE there only with a Farkas certificate y checked from the data (wᵀy above the largest
(Γy)ᵀτ over the box of limits); the verdicts are held to an independent feasibility LP (scipy's HiGHS)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

import distributors
from distributors import Status
from distributors.kernels import instance as kernels
from distributors.prepared.call import FAST


def feasible_by_lp(gamma, wrench, limit) -> bool:
    n_actuators = gamma.shape[0]
    found = linprog(np.zeros(n_actuators), A_eq=gamma.T, b_eq=wrench, bounds=[(-limit, limit)] * n_actuators, method="highs")
    return found.status == 0


@pytest.mark.parametrize("name", ["qp", "qp-daqp"])
def test_infeasible_verdicts_of_the_fast_path_agree_with_an_lp(name, rng):
    method = distributors.get(name)
    call = method.prepare(9, 6, -0.3, 0.3)
    proven = 0
    for k in range(60):
        gamma, wrench = rng.normal(size=(9, 6)), rng.normal(size=6) * (k % 5) * 0.5
        answer = call(gamma, wrench)
        reference = method.distribute(gamma, wrench, -0.3, 0.3)
        assert answer.status == Status(int(reference.status))
        assert (answer.status == Status.INFEASIBLE) == (not feasible_by_lp(gamma, wrench, 0.3))
        if answer.status == Status.INFEASIBLE:
            assert np.isnan(answer.torques).all() and answer.answered_by == FAST
            proven += 1
    assert proven >= 10


def test_a_load_just_within_reach_is_not_called_infeasible(rng):
    """Limits 1e-6 above the least peak (an independent LP): feasible, so OK, never INFEASIBLE."""
    gamma, wrench = rng.normal(size=(9, 6)), rng.normal(size=6)
    cost = np.r_[np.zeros(9), 1.0]
    rows = np.block([[np.eye(9), -np.ones((9, 1))], [-np.eye(9), -np.ones((9, 1))]])
    least = linprog(cost, A_ub=rows, b_ub=np.zeros(18), A_eq=np.hstack([gamma.T, np.zeros((6, 1))]), b_eq=wrench,
                    bounds=[(None, None)] * 9 + [(0, None)]).x[-1]  # fmt: skip
    for limit, expected in ((least * (1 + 1e-6), Status.OK), (least * (1 - 1e-3), Status.INFEASIBLE)):
        answer = distributors.get("qp-daqp").prepare(9, 6, -limit, limit)(gamma, wrench)
        assert answer.status == expected


def test_the_box_certificate_of_a_one_row_problem():
    """τ₁ + τ₂ = w within |τᵢ| ≤ 1: y = 1 proves w = 3 out of reach (3 > 2), not w = 1.9, nor any w with an open side."""
    row, box = np.array([[1.0, 1.0]]), np.ones(2)
    assert kernels.box_certificate_holds(row, np.array([1.0]), np.array([3.0]), box, -box, 1e30, 1e-9)
    assert not kernels.box_certificate_holds(row, np.array([1.0]), np.array([1.9]), box, -box, 1e30, 1e-9)
    assert kernels.box_certificate_holds(row, np.array([-1.0]), np.array([-3.0]), box, -box, 1e30, 1e-9)
    open_side = np.array([1.0, 1e30])
    assert not kernels.box_certificate_holds(row, np.array([1.0]), np.array([3.0]), open_side, -box, 1e30, 1e-9)


def test_with_a_finite_box_the_zonotope_facets_prove_it_without_another_solve(rng, monkeypatch):
    """Every facet of Z = {Γᵀτ : |τ| ≤ 0.3} is among the candidates, so each w outside it is proven by a facet: with
    the least-squares certificate switched off, every instance the LP finds infeasible is still INFEASIBLE on the fast
    path."""
    from distributors.methods.baselines.qp_prepared import BoxCertificate

    monkeypatch.setattr(BoxCertificate, "least_squares", lambda self: None)
    call = distributors.get("qp-daqp").prepare(9, 6, -0.3, 0.3)
    proven = 0
    for k in range(40):
        gamma, wrench = rng.normal(size=(9, 6)), rng.normal(size=6) * (1 + k % 4) * 0.5
        answer = call(gamma, wrench)
        if not feasible_by_lp(gamma, wrench, 0.3):
            assert answer.status == Status.INFEASIBLE and answer.answered_by == FAST
            proven += 1
        else:
            assert answer.status == Status.OK
    assert proven >= 10
