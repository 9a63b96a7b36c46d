"""A message claims feasibility only with a witness: a cable method's FAILED says "the problem is feasible" only where
an independent LP (scipy's linprog) finds a τ within the bounds, and a pyramid's only where the exact cones do."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

import distributors
from distributors import Status
from distributors.geometry.cones import FrictionCones


def _lp_feasible(gamma, wrench, lower, upper) -> bool:
    result = linprog(np.zeros(gamma.shape[0]), A_eq=gamma.T, b_eq=wrench, bounds=list(zip(lower, upper)), method="highs")
    return result.status == 0


@pytest.mark.parametrize("name", ["cable-closed-form", "cable-puncture"])
@pytest.mark.parametrize("upper", [50.0, 1e12])
def test_a_cable_methods_feasibility_claims_have_an_independent_witness(name, upper):
    rng = np.random.default_rng(4)
    gamma = rng.normal(size=(120, 8, 6))
    wrench = rng.normal(size=(120, 6)) * 40.0
    lower, high = np.full(8, 1.0), np.full(8, upper)
    result = distributors.get(name).distribute(gamma, wrench, lower, high)
    claims = [k for k in range(120) if result.status[k] == Status.FAILED and "the problem is feasible" in result.messages[k]]
    undecided = [k for k in range(120) if "not decided" in result.messages[k]]
    assert claims or undecided or (result.status == Status.INFEASIBLE).any()
    for k in claims:
        assert _lp_feasible(gamma[k], wrench[k], lower, high), (k, result.messages[k])
    for k in np.flatnonzero(result.status == Status.INFEASIBLE):
        assert not _lp_feasible(gamma[k], wrench[k], lower, high), k


def test_a_pyramid_says_the_exact_cones_can_only_where_they_do():
    """A least normal force far beyond the load (1e6 N on a 1 N contact): nothing balances it, so no message may say
    the exact cones can."""
    cones = FrictionCones(np.eye(3)[None], np.array([[0.0, 0.0, 1.0]]), [0.5], [1e6])
    wrench = np.array([0.1, 0.0, 1.0])
    exact = distributors.get("socp").distribute(np.eye(3), wrench, cones=cones)
    assert exact.status != Status.OK
    for name in ("qp-cones", "min-max-cones"):
        result = distributors.get(name).distribute(np.eye(3), wrench, cones=cones)
        assert result.status != Status.OK and "though the exact cones can" not in str(result.messages), name
