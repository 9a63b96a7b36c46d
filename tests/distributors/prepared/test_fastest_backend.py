"""``qp``'s prepared call solves with the fastest exact active-set model (daqp), ``qp-quadprog``'s with its own."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors.prepared.call import FAST
from tests.conftest import well_conditioned


def test_the_default_qp_prepares_daqp_and_a_named_backend_its_own():
    assert distributors.get("qp").prepared_backend == "daqp"
    assert distributors.get("qp-quadprog").prepared_backend == "quadprog"
    assert distributors.get("qp-daqp").prepared_backend == "daqp"
    assert distributors.get("qp(solver=osqp)").prepared_backend is None
    with pytest.raises(ValueError, match="prepared must be"):
        distributors.get("qp(prepared=quick)")


def test_both_give_the_unique_minimiser_with_an_active_limit(rng):
    """τ of the two prepared calls and of an independent KKT solve on the active set agree to 1e-9."""
    gammas, wrenches = well_conditioned(rng, 20, 6, 3)
    compared = active = 0
    for gamma, wrench in zip(gammas, wrenches):
        limit = 0.9 * np.abs(np.linalg.pinv(gamma.T) @ wrench).max()  # below the minimum-norm peak: a limit binds
        fastest, own = (distributors.get(name).prepare(6, 3, -limit, limit) for name in ("qp", "qp-quadprog"))
        first, second = fastest(gamma, wrench), own(gamma, wrench)
        assert first.status == second.status
        if not first.ok:
            continue
        assert first.answered_by == FAST == second.answered_by
        np.testing.assert_allclose(first.torques, second.torques, atol=1e-9)
        at_limit = np.isclose(np.abs(first.torques), limit, atol=1e-9)
        free = ~at_limit
        # the free torques minimise ½‖τ_F‖² with Γ_Fᵀτ_F = w − Γ_Lᵀτ_L: the minimum-norm solution of that system
        rest = wrench - gamma[at_limit].T @ first.torques[at_limit]
        np.testing.assert_allclose(first.torques[free], np.linalg.pinv(gamma[free].T) @ rest, atol=1e-8)
        compared += 1
        active += bool(at_limit.any())
    assert compared >= 5 and active >= 3
