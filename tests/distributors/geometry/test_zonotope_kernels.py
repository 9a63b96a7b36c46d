"""The compiled zonotope facet normals and Farkas test, held to the numpy references and to an independent LP."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from distributors.geometry.zonotope import (
    capacity_margin,
    facet_normals,
    facet_normals_numpy,
    outside_zonotope,
    outside_zonotope_numpy,
    row_sets,
)

SHAPES = [(3, 2), (4, 2), (6, 3), (6, 4), (8, 6), (12, 6)]


def hostile_batch(rng, count, n_actuators, task_dim):
    """Random Γ with dependent row pairs, a zero row, a NaN and a tiny scale mixed in."""
    gamma = rng.normal(size=(count, n_actuators, task_dim))
    gamma[::7, 1] = 2.0 * gamma[::7, 0]
    gamma[::11, 2] = 0.0
    gamma[5, 0, 0] = np.nan
    gamma[6] *= 1e-150
    return gamma


@pytest.mark.parametrize(("n_actuators", "task_dim"), SHAPES)
def test_compiled_normals_are_the_cross_products_up_to_sign(n_actuators, task_dim, rng):
    gamma = hostile_batch(rng, 300, n_actuators, task_dim)
    compiled, reference = facet_normals(gamma), facet_normals_numpy(gamma)
    unscaled = facet_normals(gamma[6:7] * 1e150)[0]  # scale-free: the reference's products underflow at 1e-150
    np.testing.assert_allclose(np.abs(np.einsum("kd,kd->k", compiled[6], unscaled)), 1.0, atol=1e-12)
    compiled[6], reference[6] = unscaled, facet_normals_numpy(gamma[6:7] * 1e150)[0]
    np.testing.assert_array_equal(np.isnan(compiled[..., 0]), np.isnan(reference[..., 0]))
    kept = ~np.isnan(compiled[..., 0])
    assert kept.mean() > 0.5
    np.testing.assert_allclose(np.abs(np.einsum("nkd,nkd->nk", compiled, reference))[kept], 1.0, atol=1e-12)
    rows = gamma[:, row_sets(gamma), :]  # (N, K, d - 1, d): each normal is orthogonal to its rows
    scale = np.abs(rows).max(axis=(-2, -1))
    products = np.einsum("nkjd,nkd->nkj", rows, compiled)
    assert (np.abs(products[kept]).max(axis=-1) <= 1e-12 * scale[kept]).all()


@pytest.mark.parametrize(("n_actuators", "task_dim"), SHAPES)
def test_compiled_farkas_test_matches_the_reference_and_an_lp(n_actuators, task_dim, rng):
    count = 200
    gamma = hostile_batch(rng, count, n_actuators, task_dim)
    lower = rng.uniform(0.0, 0.5, (count, n_actuators))
    upper = lower + rng.uniform(0.1, 2.0, (count, n_actuators))
    inside = np.einsum("nrd,nr->nd", gamma, rng.uniform(lower, upper))  # balanced by a τ in the box, by construction
    wrench = np.where(rng.random(count)[:, None] < 0.5, inside, 3.0 * rng.normal(size=(count, task_dim)))
    proven = outside_zonotope(gamma, wrench, lower, upper)
    # away from the boundary (a margin within round-off is for the LP below to judge) and from instance 6 (Γ·1e-150,
    # where the reference's products underflow), the verdicts are the reference's
    with np.errstate(invalid="ignore"):
        margin = capacity_margin(gamma, wrench, lower, upper)
    clear = ~(np.abs(margin) <= 1e-9) & (np.arange(count) != 6)
    np.testing.assert_array_equal(proven[clear], outside_zonotope_numpy(gamma, wrench, lower, upper)[clear])
    unscaled = outside_zonotope(gamma[6:7] * 1e150, wrench[6:7] * 1e150, lower[6:7], upper[6:7])
    assert proven[6] == unscaled[0]
    assert not outside_zonotope(gamma, inside, lower, upper).any()
    assert 0.2 < proven.mean() < 0.8
    for n in range(0, count, 9):  # independent verdicts: is there a τ in the box with Γᵀτ = w?
        if not np.isfinite(gamma[n]).all() or np.abs(gamma[n]).max() < 1e-100:
            continue
        answer = linprog(
            np.zeros(n_actuators), A_eq=gamma[n].T, b_eq=wrench[n], bounds=list(zip(lower[n], upper[n])), method="highs"
        )
        if answer.status == 2:  # infeasible: the facets must prove it (full rank here, the margin is not tiny)
            assert proven[n], n
        elif answer.status == 0:
            assert not proven[n], n


def test_margin_and_farkas_test_agree_on_the_sign(rng):
    gamma = rng.normal(size=(400, 8, 6))
    lower, upper = np.zeros((400, 8)), np.ones((400, 8))
    wrench = 0.6 * rng.normal(size=(400, 6))
    margin = capacity_margin(gamma, wrench, lower, upper)
    proven = outside_zonotope(gamma, wrench, lower, upper)
    clear = np.abs(margin) > 1e-9
    np.testing.assert_array_equal(proven[clear], margin[clear] < 0)


@pytest.mark.parametrize(("n_actuators", "task_dim"), [(4, 2), (8, 6), (9, 6), (12, 6)])
def test_a_feasibility_witness_settles_what_the_facets_would_and_spares_their_search(n_actuators, task_dim, rng, monkeypatch):
    """proven_infeasible's verdicts are the facet test's alone; a witnessed instance is feasible by construction
    (a τ within the bounds that balances w, checked here), and from 32 candidate facets on it is not searched."""
    from distributors.core.problem import prepare_problem
    from distributors.geometry.zonotope import normal_count
    from distributors.methods.tension import closed_forms as tension

    count = 300
    gamma = hostile_batch(rng, count, n_actuators, task_dim)
    gamma[5, 0, 0] = 1.0  # no NaN here: the distributors hand over finite instances only
    lower = rng.uniform(-0.5, 0.5, (count, n_actuators))
    upper = lower + rng.uniform(0.05, 2.0, (count, n_actuators))
    inside = np.einsum("nrd,nr->nd", gamma, rng.uniform(lower, upper))
    wrench = np.where(rng.random(count)[:, None] < 0.6, inside, 3.0 * rng.normal(size=(count, task_dim)))
    problem = prepare_problem(gamma, wrench, lower, upper)
    witnessed = tension.feasible_by_witness(problem)
    assert 0.05 < witnessed.mean() < 0.95
    # a witness is what it claims: τ = τ_m + Γ(ΓᵀΓ)⁻¹(w − Γᵀτ_m), recomputed by least squares, within the bounds and balanced
    for k in np.flatnonzero(witnessed)[:20]:
        middle = 0.5 * (lower[k] + upper[k])
        tau = middle + np.linalg.lstsq(gamma[k].T, wrench[k] - gamma[k].T @ middle, rcond=None)[0]
        assert (tau >= lower[k] - 1e-9).all() and (tau <= upper[k] + 1e-9).all()
        np.testing.assert_allclose(gamma[k].T @ tau, wrench[k], atol=1e-9)
    searched = []
    original = tension.outside_zonotope
    monkeypatch.setattr(tension, "outside_zonotope", lambda g, *rest: searched.append(len(g)) or original(g, *rest))
    proven = tension.proven_infeasible(problem)
    np.testing.assert_array_equal(proven, outside_zonotope(gamma, wrench, lower, upper))
    assert not (proven & witnessed).any()
    spared = normal_count(n_actuators, task_dim) >= tension.WITNESS_FROM_NORMALS
    assert searched == [count - witnessed.sum() if spared else count]


def test_the_one_instance_test_is_the_batched_one_and_an_lp_agrees(rng):
    """The prepared calls' facet test of one instance gives outside_zonotope's verdict, which an independent
    feasibility LP confirms, for Γ as it is and as a transposed view (each test keeps the kind of arrays it first
    met); too many facets give no test at all."""
    from distributors.geometry.zonotope import instance_outside_test

    outside, outside_of_views = instance_outside_test(8, 6), instance_outside_test(8, 6)
    gamma = rng.normal(size=(40, 8, 6))  # w from a τ in the box, stretched by up to 3: some inside, some beyond
    wrench = np.einsum("nrd,nr->nd", gamma, rng.uniform(-1.0, 1.0, (40, 8))) * rng.uniform(0.5, 3.0, (40, 1))
    lower, upper = -np.ones((40, 8)), np.ones((40, 8))
    batched = outside_zonotope(gamma, wrench, lower, upper)
    assert 5 <= batched.sum() <= 35
    for k in range(40):
        assert outside(gamma[k], wrench[k], lower[k], upper[k]) == bool(batched[k])
        view = np.ascontiguousarray(gamma[k].T).T  # Γ as the transposed view the limits QP's certificate passes
        assert outside_of_views(view, wrench[k], lower[k], upper[k]) == bool(batched[k])
        lp = linprog(np.zeros(8), A_eq=gamma[k].T, b_eq=wrench[k], bounds=[(-1.0, 1.0)] * 8, method="highs")
        assert (lp.status == 2) == bool(batched[k])
    assert instance_outside_test(8, 6, most=10) is None and instance_outside_test(3, 1) is None
