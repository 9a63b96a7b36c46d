"""The compiled Newton centring (analytic centre, p-norm) held to the numpy reference that iterates on the whole batch."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors.core.distribution import Status
from distributors.methods.tension.centres import centre, interior_centres, null_space

SHAPES = [(4, 2), (6, 3), (8, 6), (12, 6)]


def feasible_batch(rng, count, n_actuators, task_dim):
    """Random Γ, bounds [0, 1] (a few tight ones) and a wrench balanced by a τ strictly inside them."""
    gamma = rng.normal(size=(count, n_actuators, task_dim))
    lower = np.zeros((count, n_actuators))
    upper = np.ones((count, n_actuators))
    upper[::5, 0] = 0.02  # a thin interval: the barrier's Hessian spans decades
    inside = rng.uniform(0.05, 0.95, (count, n_actuators)) * upper
    inside[::3] = rng.uniform(0.0, 0.03, (count, n_actuators))[::3]  # near the lower bounds: centring has far to go
    inside = np.clip(inside, 1e-3 * upper, None)
    wrench = np.einsum("nrd,nr->nd", gamma, inside)
    return gamma, wrench, lower, upper


@pytest.mark.parametrize(("n_actuators", "task_dim"), SHAPES)
@pytest.mark.parametrize(("weight", "power"), [(0.0, None), (1.0, 10.0), (1e4, 10.0), (30.0, 1.5)])
def test_compiled_centring_is_the_reference_to_round_off(n_actuators, task_dim, weight, power, rng):
    gamma, wrench, lower, upper = feasible_batch(rng, 120, n_actuators, task_dim)
    basis = null_space(gamma)
    start, found = interior_centres(gamma, wrench, lower, upper, basis, compiled=False)
    assert found.mean() > 0.9
    start = start[found]
    args = (gamma[found], wrench[found], lower[found], upper[found], start, weight, power, basis[found])
    compiled, compiled_done = centre(*args, compiled=True)
    reference, reference_done = centre(*args, compiled=False)
    assert compiled_done.mean() > 0.9
    np.testing.assert_array_equal(compiled_done, reference_done)
    # the same iterates up to the order of summation: the answers agree far below the stopping tolerance
    np.testing.assert_allclose(compiled, reference, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.einsum("nrd,nr->nd", gamma[found], compiled), wrench[found], atol=1e-12)
    assert ((compiled > lower[found]) & (compiled < upper[found])).all()  # strictly inside, as the barrier keeps it


def test_a_start_that_cannot_be_centred_is_reported_not_done(rng):
    """An interval of zero width leaves no interior: both versions give up, neither claims convergence."""
    gamma, wrench, lower, upper = feasible_batch(rng, 6, 4, 2)
    basis = null_space(gamma)
    start, _ = interior_centres(gamma, wrench, lower, upper, basis, compiled=False)
    squeezed_lower, squeezed_upper = lower.copy(), upper.copy()
    squeezed_lower[:, 1] = squeezed_upper[:, 1] = start[:, 1]  # the start lies on both bounds of actuator 2
    for compiled in (True, False):
        with np.errstate(divide="ignore", invalid="ignore"):  # the reference's infinite gradient
            _, done = centre(gamma, wrench, squeezed_lower, squeezed_upper, start, 1.0, 10.0, basis, compiled=compiled)
        assert not done.any()


@pytest.mark.parametrize("name", ["analytic-centre", "p-norm"])
@pytest.mark.parametrize(("n_actuators", "task_dim"), [(4, 2), (8, 6)])
def test_the_distributors_answer_alike_with_either_kernel(name, n_actuators, task_dim, rng):
    gamma, wrench, lower, upper = feasible_batch(rng, 150, n_actuators, task_dim)
    wrench[::9] *= 40.0  # some infeasible instances too
    compiled = distributors.get(name).distribute(gamma, wrench, lower, upper)
    generic = distributors.get(name, kernel="generic").distribute(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(compiled.status, generic.status)
    ok = compiled.status == Status.OK
    assert 0.5 < ok.mean() < 1.0
    if name == "p-norm":  # accepted at a relative duality gap of 1e-6: the objective agrees, a flat optimum may not
        norms = [np.linalg.norm(result.torques[ok], 10.0, axis=1) for result in (compiled, generic)]
        np.testing.assert_allclose(norms[0], norms[1], rtol=1e-9)
        np.testing.assert_allclose(compiled.torques[ok], generic.torques[ok], rtol=0, atol=1e-4)
    else:  # a strictly concave barrier: one maximiser
        np.testing.assert_allclose(compiled.torques[ok], generic.torques[ok], rtol=0, atol=1e-9)


def test_an_unknown_kernel_is_named():
    with pytest.raises(ValueError, match="'fast'"):
        distributors.get("p-norm", kernel="fast")


@pytest.mark.parametrize(("n_actuators", "task_dim"), [(4, 2), (5, 3), (8, 6)])
def test_the_compiled_polygon_centroids_are_the_reference_to_round_off(n_actuators, task_dim, rng):
    """r − d = 2: the same vertices, the same verdict (empty, flat, a polygon) and the same centroid as numpy's, on
    feasible and infeasible instances, intervals of zero width (a flat polygon: the mean of its vertices) and
    nearly parallel bounding lines."""
    from distributors.methods.tension.centres import barycentres

    count = 2000
    gamma = rng.normal(size=(count, n_actuators, task_dim))
    gamma[::11, 1] = gamma[::11, 0] * (1 + 1e-13)  # two cables nearly alike: nearly parallel lines
    lower = rng.uniform(0.0, 0.5, (count, n_actuators))
    upper = lower + rng.uniform(0.01, 2.0, (count, n_actuators))
    upper[::7, 0] = lower[::7, 0]  # no width: the polygon is flat
    upper[3::7, 1] = lower[3::7, 1] + 1e-6  # thin, not flat: its centroid, not the mean of its vertices
    upper[5::7, 1] = lower[5::7, 1] + 4e-9 * np.maximum(np.abs(lower[5::7, 1]), 1.0)  # within a few tolerances
    inside = np.einsum("nrd,nr->nd", gamma, rng.uniform(lower, upper))
    upper[6::7, 2] = lower[6::7, 2] - 3e-9 * np.maximum(np.abs(lower[6::7, 2]), 1.0)  # empty by three tolerances
    wrench = np.where(rng.random(count)[:, None] < 0.7, inside, 3.0 * rng.normal(size=(count, task_dim)))
    compiled = barycentres(gamma, wrench, lower, upper, compiled=True)
    reference = barycentres(gamma, wrench, lower, upper, compiled=False)
    np.testing.assert_array_equal(np.isnan(compiled), np.isnan(reference))
    found = np.isfinite(reference).all(axis=1)
    assert 0.5 < found.mean() < 0.95 and found[::7].any()
    scale = np.abs(reference[found]).max(axis=1, keepdims=True)
    np.testing.assert_allclose(compiled[found] / scale, reference[found] / scale, rtol=0, atol=1e-12)
