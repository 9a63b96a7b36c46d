"""Conformance suite: every registered distributor, checks chosen by its declared capabilities."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import fits, no_limits, well_conditioned

import distributors
from distributors import InvalidProblemError, Status

NAMES = distributors.names()
SHAPES = [(4, 2), (3, 2), (6, 3)]


def caps(name: str) -> distributors.Capabilities:
    return distributors.capabilities(name)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("shape", SHAPES)
def test_equilibrium_on_well_conditioned_instances(name, shape, rng):
    if not fits(name, shape):
        pytest.skip(f"{name} handles r - d <= {caps(name).max_redundancy}")
    gamma, wrench = well_conditioned(rng, 12, *shape)
    result = distributors.get(name).distribute(gamma, wrench, **no_limits(name))
    assert result.torques.shape == (12, shape[0])
    assert result.all_ok(), result.messages
    if caps(name).balances_wrench:
        assert np.all(result.relative_residual <= caps(name).equilibrium_rtol)
        independent = np.abs(np.einsum("nrd,nr->nd", gamma, result.torques) - wrench).max(axis=1)
        np.testing.assert_allclose(result.residual, independent, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", [n for n in NAMES if not caps(n).needs_ordered_batch])
def test_batched_call_equals_per_instance_calls(name, rng):
    gamma, wrench = well_conditioned(rng, 6, 4, 2)
    lower, upper = -np.full(4, 5.0), np.full(4, 5.0)
    batched = distributors.get(name).distribute(gamma, wrench, lower, upper)
    for k in range(6):
        single = distributors.get(name).distribute(gamma[k], wrench[k], lower, upper)
        assert single.torques.shape == (4,)
        assert single.status == batched.status[k]
        if caps(name).unique_solution:
            np.testing.assert_allclose(single.torques, batched.torques[k], rtol=1e-12, atol=1e-12)
        else:  # another point of the optimal face is fine; the optimum is not
            np.testing.assert_allclose(single.info["objective"], batched.info["objective"][k], rtol=1e-9, atol=1e-12)
            assert single.status != Status.OK or single.relative_residual <= caps(name).equilibrium_rtol


@pytest.mark.parametrize("name", NAMES)
def test_broadcasting_of_leading_dimensions(name, rng):
    gamma, wrench = well_conditioned(rng, 3, 4, 2)
    loads = rng.normal(size=(2, 2))
    result = distributors.get(name).distribute(gamma[:, None], loads[None, :], **no_limits(name))
    assert result.torques.shape == (3, 2, 4)
    assert result.status.shape == (3, 2)
    explicit = distributors.get(name).distribute(
        np.broadcast_to(gamma[:, None], (3, 2, 4, 2)), np.broadcast_to(loads[None, :], (3, 2, 2)), **no_limits(name)
    )
    np.testing.assert_array_equal(result.torques, explicit.torques)


@pytest.mark.parametrize("name", NAMES)
def test_inputs_are_not_mutated_and_results_are_deterministic(name, rng):
    gamma, wrench = well_conditioned(rng, 5, 4, 2)
    lower, upper = np.full((5, 4), -3.0), np.full((5, 4), 3.0)
    copies = [a.copy() for a in (gamma, wrench, lower, upper)]
    first = distributors.get(name).distribute(gamma, wrench, lower, upper)
    for original, copy in zip((gamma, wrench, lower, upper), copies):
        np.testing.assert_array_equal(original, copy)
    if caps(name).deterministic:
        second = distributors.get(name).distribute(gamma, wrench, lower, upper)
        np.testing.assert_array_equal(first.torques, second.torques)
        np.testing.assert_array_equal(first.status, second.status)


@pytest.mark.parametrize("name", NAMES)
def test_rank_deficient_instance_is_singular_and_the_rest_is_computed(name, rng):
    gamma, wrench = well_conditioned(rng, 3, 4, 2)
    gamma[1] = np.outer(rng.normal(size=4), [1.0, 2.0])  # every row parallel: rank 1
    result = distributors.get(name).distribute(gamma, wrench, **no_limits(name))
    assert result.status[1] == Status.SINGULAR
    assert np.isnan(result.torques[1]).all()
    assert result.status[0] == Status.OK and result.status[2] == Status.OK


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_instance_is_invalid_and_the_rest_is_computed(name, bad, rng):
    gamma, wrench = well_conditioned(rng, 4, 4, 2)
    gamma[1, 2, 0] = bad
    wrench[3, 1] = bad
    result = distributors.get(name).distribute(gamma, wrench, **no_limits(name))
    np.testing.assert_array_equal(result.status, [Status.OK, Status.INVALID, Status.OK, Status.INVALID])
    assert np.isnan(result.torques[[1, 3]]).all()
    assert np.isfinite(result.torques[[0, 2]]).all()


@pytest.mark.parametrize("name", NAMES)
def test_nan_limit_is_invalid(name, rng):
    gamma, wrench = well_conditioned(rng, 2, 4, 2)
    lower = np.full((2, 4), -10.0)
    lower[0, 1] = np.nan
    result = distributors.get(name).distribute(gamma, wrench, lower, 10.0)
    assert result.status[0] == Status.INVALID and result.status[1] == Status.OK


@pytest.mark.parametrize("name", NAMES)
def test_limits_honoured_or_violations_reported(name, rng):
    gamma, wrench = well_conditioned(rng, 20, 4, 2)
    wrench *= 3.0
    loose = distributors.get("min-max").distribute(gamma, wrench).info["peak"]
    # between the minimum peak and the min-norm peak: feasible, and binding for most methods
    limit = 1.05 * loose
    lower, upper = -limit[:, None] * np.ones(4), limit[:, None] * np.ones(4)
    result = distributors.get(name).distribute(gamma, wrench, lower, upper)
    answered = np.ones(20, dtype=bool)
    if not caps(name).complete:  # a heuristic may miss these feasible instances, and must say so
        answered = result.status == Status.OK
        assert (result.status[~answered] == Status.FAILED).all()
        assert all("the problem is feasible" in message for message in result.messages[~answered])
    assert (result.status[answered] == Status.OK).all(), result.messages
    torques, violation, limit = result.torques[answered], result.limit_violation[answered], limit[answered]
    if caps(name).honours_limits:
        assert np.all(violation <= caps(name).limit_atol * np.maximum(1, limit))
        assert np.all(np.abs(torques) <= limit[:, None] * (1 + 1e-7))
    else:
        expected = np.maximum(0, np.max(np.abs(torques) - limit[:, None], axis=1))
        np.testing.assert_allclose(violation, expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("name", NAMES)
def test_infeasible_limits(name, rng):
    gamma, wrench = well_conditioned(rng, 3, 4, 2)
    peaks = distributors.get("min-max").distribute(gamma, wrench).info["peak"]
    limit = np.array([0.5, 2.0, 0.5])[:, None] * peaks[:, None] * np.ones(4)  # instances 0, 2 impossible
    result = distributors.get(name).distribute(gamma, wrench, -limit, limit)
    if caps(name).honours_limits:
        np.testing.assert_array_equal(result.status, [Status.INFEASIBLE, Status.OK, Status.INFEASIBLE])
        assert np.isnan(result.torques[[0, 2]]).all()
    else:
        assert result.all_ok()
        assert result.limit_violation[0] > 0 and result.limit_violation[2] > 0


@pytest.mark.parametrize("name", NAMES)
def test_bad_shapes_raise_with_the_shapes_in_the_message(name):
    distributor = distributors.get(name)
    with pytest.raises(InvalidProblemError, match=r"\(4, 3\)"):
        distributor.distribute(np.ones((4, 3)), np.ones(2))
    with pytest.raises(InvalidProblemError, match="r = 2 actuators for d = 3"):
        distributor.distribute(np.ones((2, 3)), np.ones(3))
    with pytest.raises(InvalidProblemError, match="do not broadcast"):
        distributor.distribute(np.ones((3, 4, 2)), np.ones((5, 2)))
    with pytest.raises(InvalidProblemError, match="lower = 2.0 > upper = 1.0"):
        distributor.distribute(np.eye(2), np.ones(2), lower=[0.0, 2.0], upper=[1.0, 1.0])
    with pytest.raises(InvalidProblemError, match="numeric"):
        distributor.distribute(np.array([["a", "b"], ["c", "d"]]), np.ones(2))
    with pytest.raises(InvalidProblemError, match="shape"):
        distributor.distribute(np.ones(4), np.ones(2))


BOUNDED = [n for n in NAMES if caps(n).needs_bounds]


@pytest.mark.parametrize("name", BOUNDED)
def test_a_method_that_needs_bounds_names_the_actuator_without_them(name, rng):
    gamma, wrench = well_conditioned(rng, 3, 4, 2)
    upper = np.full((3, 4), 5.0)
    upper[1, 2] = np.inf
    result = distributors.get(name).distribute(gamma, wrench, -5.0, upper)
    np.testing.assert_array_equal(result.status, [Status.OK, Status.INVALID, Status.OK])
    assert "actuator 3 has [-5, inf]" in result.messages[1]
    nothing = distributors.get(name).distribute(gamma, wrench)
    assert (nothing.status == Status.INVALID).all() and "limits" in nothing.messages[0]


@pytest.mark.parametrize("name", [n for n in NAMES if caps(n).max_redundancy is not None])
def test_a_problem_beyond_the_methods_redundancy_raises_with_r_and_d(name):
    most = caps(name).max_redundancy
    with pytest.raises(InvalidProblemError, match=rf"r = {most + 3}, d = 2"):
        distributors.get(name).distribute(np.ones((most + 3, 2)), np.ones(2), -1.0, 1.0)
