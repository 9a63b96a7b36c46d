"""Property-based tests of every registered distributor on hostile numbers.

Γ may be rank-deficient, nearly singular (cond up to 1e12), scaled anywhere
from 1e-8 to 1e8, have zero rows, or hold NaN and inf. Whatever comes in:

- every instance gets a status and nothing raises;
- an ``OK`` instance balances the wrench within the declared tolerance;
- an ``OK`` instance of a limit-honouring distributor is within its limits;
- scaling Γ by a, w by b and the limits by b/a scales τ by b/a.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import distributors
from distributors import Status
from tests.conftest import fits

NAMES = distributors.names()
SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@st.composite
def hostile_problems(draw, batch: int = 4):
    """A batch of (Γ, w, lower, upper) with shapes (r, d) ∈ {(4, 2), (3, 2), (6, 3)} and hostile entries."""
    n_actuators, task_dim = draw(st.sampled_from([(4, 2), (3, 2), (6, 3)]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    gamma = rng.normal(size=(batch, n_actuators, task_dim))
    for k in range(batch):
        kind = draw(st.sampled_from(["plain", "rank-deficient", "near-singular", "zero-row", "nan", "inf"]))
        if kind == "rank-deficient":
            gamma[k] = np.outer(rng.normal(size=n_actuators), rng.normal(size=task_dim))
        elif kind == "near-singular":
            u, _, vt = np.linalg.svd(gamma[k], full_matrices=False)
            condition = 10.0 ** draw(st.floats(2, 12))
            gamma[k] = u @ np.diag(np.geomspace(1.0, 1.0 / condition, task_dim)) @ vt
        elif kind == "zero-row":
            gamma[k, draw(st.integers(0, n_actuators - 1))] = 0.0
        elif kind == "nan":
            gamma[k, 0, 0] = np.nan
        elif kind == "inf":
            gamma[k, -1, -1] = np.inf
    gamma *= 10.0 ** draw(st.floats(-8, 8))
    wrench = rng.normal(size=(batch, task_dim)) * 10.0 ** draw(st.floats(-8, 8))
    limits = draw(st.sampled_from(["none", "box", "one-sided"]))
    lower = upper = None
    if limits != "none":
        with np.errstate(over="ignore"):
            scale = np.abs(wrench).max() / max(np.nanmin(np.abs(np.where(np.isfinite(gamma), gamma, np.nan))), 1e-300)
        size = 10.0 ** draw(st.floats(-1, 2)) * min(scale, 1e12)
        upper = np.full((batch, n_actuators), size)
        lower = -upper if limits == "box" else np.full((batch, n_actuators), -np.inf)
    return gamma, wrench, lower, upper


@pytest.mark.parametrize("name", NAMES)
@SETTINGS
@given(problem=hostile_problems())
def test_every_instance_gets_a_status_and_ok_means_correct(name, problem):
    gamma, wrench, lower, upper = problem
    if not fits(name, gamma.shape):  # beyond the method's redundancy: a usage error, raised with r and d
        with pytest.raises(distributors.InvalidProblemError, match="r − d"):
            distributors.get(name).distribute(gamma, wrench, lower, upper)
        return
    distributor = distributors.get(name)
    capabilities = distributor.capabilities
    result = distributor.distribute(gamma, wrench, lower, upper)
    assert result.status.shape == (gamma.shape[0],)
    assert set(np.unique(result.status)) <= {int(s) for s in Status}
    ok = result.ok
    assert np.isfinite(result.torques[result.answered]).all()
    assert np.isnan(result.torques[~result.answered]).all()  # τ is kept where OK, and where UNBALANCED
    finite = np.isfinite(gamma).all(axis=(1, 2))
    assert (result.status[~finite] == Status.INVALID).all()
    # OK means balanced, for every method (one that does not balance w answers UNBALANCED instead)
    assert (result.relative_residual[ok] <= capabilities.equilibrium_rtol).all(), result.relative_residual[ok]
    if not capabilities.balances_wrench:
        unbalanced = result.status == Status.UNBALANCED
        assert (result.relative_residual[unbalanced] > capabilities.equilibrium_rtol).all()
    if capabilities.honours_limits and upper is not None:
        # each bound's tolerance scale is max(|bound|, ‖τ‖∞) (the library's rule); the largest of them bounds any excess
        scale = np.maximum(np.abs(upper).max(axis=1), np.abs(np.nan_to_num(result.torques)).max(axis=1))
        assert (result.limit_violation[ok] <= capabilities.limit_atol * scale[ok]).all()


@pytest.mark.parametrize("name", NAMES)
@SETTINGS
@given(
    seed=st.integers(0, 2**32 - 1),
    gamma_scale=st.floats(-6, 6),
    wrench_scale=st.floats(-6, 6),
    limited=st.booleans(),
)
def test_scale_invariance(name, seed, gamma_scale, wrench_scale, limited):
    """τ(aΓ, bw, (b/a)·limits) = (b/a)·τ(Γ, w, limits): eq. (7) is homogeneous, and so is every method."""
    rng = np.random.default_rng(seed)
    gamma = rng.normal(size=(5, 4, 2))
    assume(all(np.linalg.cond(g) < 1e3 for g in gamma))
    wrench = rng.normal(size=(5, 2))
    a, b = 10.0**gamma_scale, 10.0**wrench_scale
    lower = upper = None
    if limited:
        upper = np.full(4, 2.0)
        lower = -upper
    distributor = distributors.get(name)
    base = distributor.distribute(gamma, wrench, lower, upper)
    scaled = distributor.distribute(
        a * gamma, b * wrench, None if lower is None else lower * b / a, None if upper is None else upper * b / a
    )
    np.testing.assert_array_equal(scaled.status, base.status)
    ok = base.ok
    # a closed form is exact up to round-off; an iterative solver (OSQP, Clarabel) to its own tolerance
    tolerance = 1e-9 if distributor.capabilities.closed_form else 1e-5
    size = np.abs(base.torques[ok]).max(initial=1.0)
    if distributor.capabilities.unique_solution:
        np.testing.assert_allclose(scaled.torques[ok] * a / b, base.torques[ok], rtol=tolerance, atol=tolerance * size)
    else:
        np.testing.assert_allclose(scaled.info["objective"][ok] * a / b, base.info["objective"][ok], rtol=tolerance)
