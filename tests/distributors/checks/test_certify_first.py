"""Instances proven infeasible before an iterative backend runs: the proof agrees with an independent LP, OSQP never
meets them, and every answer, status and warm start is the one the backend would have given."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

import distributors
import distributors.checks.pipeline as pipeline
import distributors.methods.baselines.smooth_qp as smooth_qp
from distributors import Status
from distributors.checks.verification import infeasible_by_lp, proven_infeasible


def _limited(rng, count, n_actuators, task_dim, spread=0.6):
    """Random Γ, w and box limits of which a good share cannot balance w (and some instances without limits)."""
    gamma = rng.normal(size=(count, n_actuators, task_dim))
    wrench = rng.normal(size=(count, task_dim))
    upper = rng.uniform(0.05, spread, (count, n_actuators))
    lower = -rng.uniform(0.05, spread, (count, n_actuators))
    lower[::7], upper[::7] = -np.inf, np.inf
    return gamma, wrench, lower, upper


def _feasible_by_linprog(gamma, wrench, lower, upper):
    """Independent verdict: scipy's HiGHS-free interior point on the feasibility LP."""
    bounds = [(None if not np.isfinite(low) else low, None if not np.isfinite(high) else high) for low, high in zip(lower, upper)]
    result = linprog(np.zeros(gamma.shape[0]), A_eq=gamma.T, b_eq=wrench, bounds=bounds, method="highs-ipm")
    return result.status == 0


@pytest.mark.parametrize(("n_actuators", "task_dim"), [(4, 2), (6, 3), (9, 6)])
def test_the_proof_agrees_with_an_independent_lp(rng, n_actuators, task_dim):
    gamma, wrench, lower, upper = _limited(rng, 120, n_actuators, task_dim)
    proven, means = proven_infeasible(gamma, wrench, lower, upper)
    assert set(means[proven]) <= {"a Farkas certificate", "a feasibility LP"} and not means[~proven].any()
    verdicts = np.array([_feasible_by_linprog(*instance) for instance in zip(gamma, wrench, lower, upper)])
    assert not (proven & verdicts).any()  # nothing feasible is ever called infeasible
    assert proven.sum() >= 0.9 * (~verdicts).sum() > 10  # and the infeasible ones are (nearly all) proven
    assert not proven[::7].any()  # no limits, no proof
    by_lp = infeasible_by_lp(gamma, wrench, lower, upper)  # the LP alone, also at d = 2 (the pipeline's last word)
    assert not (by_lp & verdicts).any() and by_lp.sum() >= 0.9 * (~verdicts).sum() and not by_lp[::7].any()
    if task_dim > 2:  # the facets (cheap) and the LP (the last word) reach the same verdicts
        np.testing.assert_array_equal(proven, by_lp)


@pytest.mark.parametrize(("n_actuators", "task_dim", "facets"), [(6, 3, True), (9, 6, True), (12, 6, False)])
def test_d3_proofs_by_facets_where_they_are_cheap_and_by_lp_elsewhere(rng, n_actuators, task_dim, facets):
    """A finite box with at most FACET_PROOF_MAX_NORMALS candidate facets is proven by a facet (no LP is built);
    (12, 6), with 792 candidates, and a box with one infinite bound go to the LP; the verdicts are scipy's."""
    gamma, wrench, lower, upper = _limited(rng, 60, n_actuators, task_dim)
    lower[1::7, 0] = -np.inf  # one open bound: no finite box, so no zonotope
    verdicts = np.array([_feasible_by_linprog(*instance) for instance in zip(gamma, wrench, lower, upper)])
    proven, means = proven_infeasible(gamma, wrench, lower, upper)
    assert not (proven & verdicts).any() and proven.sum() >= 0.9 * (~verdicts).sum() > 5
    open_box = np.zeros(len(gamma), dtype=bool)
    open_box[1::7] = True
    by_facet = means == "a Farkas certificate"
    if facets:
        np.testing.assert_array_equal(by_facet, proven & ~open_box)
    else:
        assert not by_facet.any()
    np.testing.assert_array_equal(means == "a feasibility LP", proven & ~by_facet)


@pytest.mark.parametrize("task_dim", [2, 3])
def test_osqp_meets_only_the_instances_not_proven_infeasible(rng, monkeypatch, task_dim):
    """qp-osqp gives the statuses of an exact active-set solver (quadprog) and the torques it gives with the proof
    switched off, bit for bit; OSQP is set up only for the instances not proven infeasible."""
    import osqp

    gamma, wrench, lower, upper = _limited(rng, 60, 5, task_dim)
    built = []

    class Counted(osqp.OSQP):
        def __init__(self, *args, **kwargs):
            built.append(1)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(osqp, "OSQP", Counted)
    result = distributors.get("qp-osqp").distribute(gamma, wrench, lower, upper)
    exact = distributors.get("qp-quadprog").distribute(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(result.status, exact.status)
    infeasible = result.status == Status.INFEASIBLE
    assert infeasible.sum() > 10 and len(built) == (~infeasible).sum()
    assert all("solver status: not run" in message for message in result.messages[infeasible])
    original = pipeline.proven_infeasible
    monkeypatch.setattr(pipeline, "proven_infeasible", lambda *a: (np.zeros(a[0].shape[0], dtype=bool), original(*a)[1]))
    without = distributors.get("qp-osqp").distribute(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(without.status, result.status)
    np.testing.assert_array_equal(without.torques, result.torques)


@pytest.mark.parametrize("task_dim", [2, 6])
def test_smooth_qp_skips_proven_instances_and_keeps_its_warm_start(rng, monkeypatch, task_dim):
    """Along a trajectory that leaves the limits' reach and comes back, smooth-qp gives the very torques it gives
    with the proof switched off (an instance not given to OSQP leaves the warm start as OSQP's failure would), and
    OSQP solves only the instances not proven infeasible."""
    import osqp

    steps, n_actuators = 80, task_dim + 3
    start, end = rng.normal(size=(2, n_actuators, task_dim))
    s = np.linspace(0.0, 1.0, steps)
    gamma = start[None] + 0.3 * s[:, None, None] * (end - start)[None]
    direction = rng.normal(size=task_dim)
    reach = np.array([_reach(g, direction) for g in gamma])  # the largest multiple of the direction within |τ| ≤ 1
    wrench = direction[None] * (reach * (0.5 + np.sin(np.pi * s)))[:, None]  # out of reach for s in (1/6, 5/6)
    bound = np.full((steps, n_actuators), 1.0)
    proven = proven_infeasible(gamma, wrench, -bound, bound)[0]
    assert 10 < proven.sum() < steps - 10
    solves = []
    original_solve = osqp.OSQP.solve

    def counted(self, *args, **kwargs):
        solves.append(1)
        return original_solve(self, *args, **kwargs)

    monkeypatch.setattr(osqp.OSQP, "solve", counted)
    result = distributors.get("smooth-qp").distribute(gamma[None], wrench[None], -bound[None], bound[None])
    assert (result.status[0][proven] == Status.INFEASIBLE).all() and (result.status[0] == Status.OK).sum() > 10
    assert len(solves) == (~proven).sum()
    how = proven_infeasible(gamma, wrench, -bound, bound)[1]
    for message, proof in zip(result.messages[0][proven], how[proven]):
        assert message == f"limits cannot balance the wrench ({proof}; solver status: not run: proven infeasible)"
    original = smooth_qp.proven_infeasible
    monkeypatch.setattr(smooth_qp, "proven_infeasible", lambda *a: (np.zeros(a[0].shape[0], dtype=bool), original(*a)[1]))
    solves.clear()
    without = distributors.get("smooth-qp").distribute(gamma[None], wrench[None], -bound[None], bound[None])
    assert len(solves) == steps
    np.testing.assert_array_equal(without.status, result.status)
    np.testing.assert_array_equal(without.torques, result.torques)


def _reach(gamma, direction):
    """max t such that Γᵀτ = t·direction with |τ| ≤ 1 (scipy's LP)."""
    n_actuators = gamma.shape[0]
    cost = np.zeros(n_actuators + 1)
    cost[-1] = -1.0
    equality = np.hstack((gamma.T, -direction[:, None]))
    bounds = [(-1.0, 1.0)] * n_actuators + [(0.0, None)]
    return -linprog(cost, A_eq=equality, b_eq=np.zeros(gamma.shape[1]), bounds=bounds, method="highs-ipm").fun


@pytest.mark.parametrize(("n_actuators", "task_dim"), [(6, 3), (9, 6)])
def test_the_fallback_meets_only_instances_no_facet_proves_infeasible(rng, monkeypatch, n_actuators, task_dim):
    """qp's daqp fallback (after quadprog) is not called for an instance a facet of the zonotope proves infeasible
    at d ≥ 3: those are INFEASIBLE by the certificate, the statuses are scipy's verdicts, and every message says how."""
    import daqp

    gamma, wrench, lower, upper = _limited(rng, 60, n_actuators, task_dim)
    calls = []
    original = daqp.solve

    def counted(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(daqp, "solve", counted)
    result = distributors.get("qp").distribute(gamma, wrench, lower, upper)
    verdicts = np.array([_feasible_by_linprog(*instance) for instance in zip(gamma, wrench, lower, upper)])
    infeasible = result.status == Status.INFEASIBLE
    np.testing.assert_array_equal(infeasible, ~verdicts)
    assert infeasible.sum() > 5 and all("a Farkas certificate" in message for message in result.messages[infeasible])
    assert len(calls) == 0  # quadprog solved every feasible instance: nothing was left for the fallback


@pytest.mark.parametrize("task_dim", [2, 6])
def test_smooth_qp_proves_each_infeasible_instance_once(rng, monkeypatch, task_dim):
    """smooth-qp's own proof settles its instances: the pipeline's proofs of the unsolved meet none of them."""
    gamma, wrench, lower, upper = _limited(rng, 60, task_dim + 3, task_dim)
    proven = proven_infeasible(gamma, wrench, lower, upper)[0]
    assert proven.sum() > 5
    seen = []
    certified, by_lp = pipeline.certified_infeasible, pipeline.infeasible_by_lp
    monkeypatch.setattr(pipeline, "certified_infeasible", lambda g, *a: seen.append(g.copy()) or certified(g, *a))
    monkeypatch.setattr(pipeline, "infeasible_by_lp", lambda g, *a: seen.append(g.copy()) or by_lp(g, *a))
    result = distributors.get("smooth-qp").distribute(gamma, wrench, lower, upper)
    assert (result.status[proven] == Status.INFEASIBLE).all()
    proven_rows = {instance.tobytes() for instance in gamma[proven]}
    assert not any(instance.tobytes() in proven_rows for batch in seen for instance in batch)
