"""Every distributor over generated hostile arrays: a status for every instance, and no exception.

The arrays have valid shapes (a wrong shape is a usage error, raised with
the shape named: see test_bad_input.py) and hostile numbers: zeros,
subnormals, the ends of the float range, infinities, NaN, repeated rows,
limits that meet or that leave no room. For every answer called OK the
invariants must hold: Γᵀτ = w to the method's tolerance, τ finite, and,
for methods that honour limits, τ within them.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import distributors
from distributors import Status
from tests.conftest import fits

SHAPES = [(2, 2), (3, 2), (4, 2), (4, 3), (6, 3), (5, 4)]
HOSTILE = [
    0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 5e-324, -5e-324, 1e-300, -1e-300, 1e-154, 1e154, -1e154, 1e300, -1e300,
    1.7976931348623157e308, -1.7976931348623157e308, np.inf, -np.inf, np.nan,
]  # fmt: skip
NUMBERS = st.one_of(st.sampled_from(HOSTILE), st.floats(allow_nan=True, allow_infinity=True, width=64))
FUZZ_SETTINGS = settings(
    max_examples=int(os.environ.get("FUZZ_EXAMPLES", "60")),
    deadline=None,
    derandomize="FUZZ_EXPLORE" not in os.environ,  # CI: the same examples every run; FUZZ_EXPLORE=1 explores anew
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@st.composite
def hostile_problems(draw):
    """(Γ, w, lower, upper) of valid shapes and hostile values."""
    count = draw(st.integers(1, 4))
    n_actuators, task_dim = draw(st.sampled_from(SHAPES))
    scale = draw(st.sampled_from([1.0, 1e-300, 1e-150, 1e150, 1e300]))
    base = draw(hnp.arrays(np.float64, (count, n_actuators, task_dim), elements=st.floats(-3, 3, width=64)))
    hostile = draw(hnp.arrays(np.float64, (count, n_actuators, task_dim), elements=NUMBERS))
    mask = draw(hnp.arrays(np.bool_, (count, n_actuators, task_dim)))
    gamma = np.where(mask, hostile, base * scale)
    if draw(st.booleans()):
        gamma[:, -1] = gamma[:, 0]  # a repeated row: rank may drop
    wrench = draw(hnp.arrays(np.float64, (count, task_dim), elements=st.one_of(st.floats(-5, 5), NUMBERS)))
    kind = draw(st.sampled_from(["none", "box", "locked", "tight", "one-sided", "hostile"]))
    if kind == "none":
        return gamma, wrench, None, None
    if kind == "one-sided":
        return gamma, wrench, np.zeros(n_actuators), None
    if kind == "locked":
        value = draw(hnp.arrays(np.float64, n_actuators, elements=st.floats(-2, 2)))
        return gamma, wrench, value, value.copy()
    if kind == "tight":
        low = draw(hnp.arrays(np.float64, n_actuators, elements=st.floats(-2, 2)))
        return gamma, wrench, low, low + draw(st.sampled_from([1e-12, 1e-7, 1e-3]))
    if kind == "box":
        width = draw(st.sampled_from([0.1, 1.0, 10.0, 1e300]))
        return gamma, wrench, -width, width
    pair = draw(hnp.arrays(np.float64, (2, n_actuators), elements=NUMBERS))
    with np.errstate(invalid="ignore"):
        low, high = np.fmin(pair[0], pair[1]), np.fmax(pair[0], pair[1])
    low[np.isnan(pair).any(axis=0)] = np.nan  # NaN limits: those instances are INVALID, not an error
    return gamma, wrench, low, high


def fuzzed_names() -> list[str]:
    names = []
    for name in distributors.names():
        try:
            distributors.get(name)
        except distributors.SolverNotAvailableError:
            continue
        names.append(name)
    return names


UNDERFLOWING = (np.array([[[0.0, 1e150], [1e150, 1e150]]]), np.array([[1.80115589e-184, 1.80115589e-184]]), None, None)
"""Found by this suite: τ = w/Γ ≈ 1e-334 underflows to 0, so no float τ balances w (it was called OK)."""

WIDE_INTERVAL = (
    np.array([[[0.0, 1.0], [0.0, 0.0], [1.0, 0.0]]]),
    np.array([[6.3e-211, 0.0]]),
    np.array([0.0, 0.0, 1.0]),
    np.array([0.0, 0.0, 1e154]),
)
"""Found by this suite: τ₃ must be 6.3e-211 but τ₃ ≥ 1; a tolerance scaled by the upper limit 1e154 let it pass."""


@pytest.mark.parametrize("name", fuzzed_names())
@FUZZ_SETTINGS
@given(problem=hostile_problems())
@example(problem=UNDERFLOWING)
@example(problem=WIDE_INTERVAL)
def test_every_instance_gets_a_status_and_ok_means_ok(name, problem):
    gamma, wrench, lower, upper = problem
    if not fits(name, gamma.shape):  # beyond the method's redundancy: a usage error, raised with r and d
        with pytest.raises(distributors.InvalidProblemError, match="r − d"):
            distributors.get(name).distribute(gamma, wrench, lower, upper)
        return
    distributor = distributors.get(name)
    with np.errstate(all="ignore"):
        result = distributor.distribute(gamma, wrench, lower, upper)
    count = gamma.shape[0]
    assert result.status.shape == (count,) and result.torques.shape == gamma.shape[:2]
    assert np.isin(result.status, [int(member) for member in Status]).all()
    ok = result.status == Status.OK
    answered = ok | (result.status == Status.UNBALANCED)  # a formula that does not balance w keeps its τ, never OK
    assert np.isfinite(result.torques[answered]).all()
    assert np.isnan(result.torques[~answered]).all()
    capabilities = distributor.capabilities
    if not ok.any():
        return
    # equilibrium, recomputed here on the instances called OK, at their own scale (eq. 7)
    with np.errstate(all="ignore"):
        balance = np.einsum("nrd,nr->nd", gamma[ok], result.torques[ok]) - np.broadcast_to(wrench, (count, gamma.shape[2]))[ok]
        # the scale of the README's relative residual: ‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼ τᵢ|
        size = np.abs(np.broadcast_to(wrench, (count, gamma.shape[2]))[ok]).max(axis=1)
        size = size + np.abs(gamma[ok] * result.torques[ok][:, :, None]).sum(axis=1).max(axis=1)
    # OK means balanced, for every method
    assert (np.abs(balance).max(axis=1) <= capabilities.equilibrium_rtol * size * 1.0001 + 1e-300).all()
    if capabilities.honours_limits and lower is not None:
        floor = np.broadcast_to(np.asarray(lower, dtype=float), result.torques.shape)[ok]
        size = np.abs(result.torques[ok]).max(axis=1, keepdims=True)  # the rule: max(|bound|, ‖τ‖∞)
        slack = capabilities.limit_atol * np.maximum(size, np.abs(np.where(np.isfinite(floor), floor, 0.0)))
        assert (result.torques[ok] >= floor - slack).all()
    if capabilities.honours_limits and upper is not None:
        ceiling = np.broadcast_to(np.asarray(upper, dtype=float), result.torques.shape)[ok]
        size = np.abs(result.torques[ok]).max(axis=1, keepdims=True)  # the rule: max(|bound|, ‖τ‖∞)
        slack = capabilities.limit_atol * np.maximum(size, np.abs(np.where(np.isfinite(ceiling), ceiling, 0.0)))
        assert (result.torques[ok] <= ceiling + slack).all()
