"""The compiled d = 2 kernels against the generic numpy paths they sit beside."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import distributors
from distributors import Status
from tests.conftest import well_conditioned

CLOSED_FORMS = [name for name in distributors.names() if distributors.capabilities(name).closed_form]
"""Every registered closed form: each has a compiled d = 2 kernel beside its numpy path (``kernel=``)."""


def test_the_closed_forms_are_the_papers_schemes_and_min_norm():
    paper = {"mu", "mu2", "r", "mu-adjugate", "eq15-as-printed", "switch-mu", "switch-r", "master-slave"}
    assert set(CLOSED_FORMS) == paper | {"min-norm"}


def both(name, **options):
    return distributors.get(name, kernel="compiled", **options), distributors.get(name, kernel="generic", **options)


def hostile_batch(rng, count=400, n_actuators=4):
    gamma, wrench = well_conditioned(rng, count, n_actuators, 2, max_cond=1e4)
    gamma[::17] = np.outer(rng.normal(size=n_actuators), rng.normal(size=2))  # rank 1
    gamma[3::19, 1] = 0.0  # a zero row
    gamma[5::23, 0, 0] = np.nan
    gamma[7::29, 2, 1] = np.inf
    wrench[11::31, 0] = np.nan
    gamma[13::37] *= 1e-7
    wrench[2::41] *= 1e6
    return gamma, wrench


@pytest.mark.parametrize("name", CLOSED_FORMS)
@pytest.mark.parametrize("n_actuators", [3, 4, 6])
def test_compiled_equals_generic(name, n_actuators, rng):
    gamma, wrench = hostile_batch(rng, n_actuators=n_actuators)
    compiled, generic = both(name)
    fast, slow = compiled.distribute(gamma, wrench), generic.distribute(gamma, wrench)
    np.testing.assert_array_equal(fast.status, slow.status)
    np.testing.assert_array_equal(fast.messages, slow.messages)
    ok = slow.answered  # OK, and the kept τ of UNBALANCED (eq. 15 as printed)
    scale = np.abs(slow.torques[ok]).max(axis=1, keepdims=True)
    np.testing.assert_allclose(fast.torques[ok] / scale, slow.torques[ok] / scale, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.relative_residual[ok], slow.relative_residual[ok], rtol=0, atol=1e-12)
    assert np.isnan(fast.torques[~ok]).all()


def test_master_slave_with_a_chosen_set_and_its_singularity(rng):
    gamma, wrench = well_conditioned(rng, 50, 4, 2)
    gamma[4, 3] = 2 * gamma[4, 2]  # set 3,4 singular, Γ full rank
    compiled, generic = both("master-slave", primary=(3, 2))
    fast, slow = compiled.distribute(gamma, wrench), generic.distribute(gamma, wrench)
    np.testing.assert_array_equal(fast.status, slow.status)
    assert fast.status[4] == Status.SINGULAR and fast.messages[4] == slow.messages[4] == "primary set 4,3 is singular"
    np.testing.assert_allclose(fast.torques[fast.ok], slow.torques[slow.ok], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("power", [1.5, 3.0])
def test_other_powers(power, rng):
    gamma, wrench = hostile_batch(rng)
    compiled, generic = both("mu", power=power)
    fast, slow = compiled.distribute(gamma, wrench), generic.distribute(gamma, wrench)
    np.testing.assert_array_equal(fast.status, slow.status)
    np.testing.assert_allclose(fast.torques[slow.ok], slow.torques[slow.ok], rtol=1e-9, atol=1e-12)


def test_auto_uses_generic_where_no_kernel_exists(rng):
    gamma, wrench = well_conditioned(rng, 5, 6, 3)
    result = distributors.get("mu").distribute(gamma, wrench)
    assert "weights" in result.info  # the generic path fills info; the d = 2 kernel does not
    assert "weights" not in distributors.get("mu").distribute(gamma[:, :, :2], wrench[:, :2]).info
    with pytest.raises(ValueError, match="kernel must be one of"):
        distributors.get("mu", kernel="fast")


@pytest.mark.parametrize("name", CLOSED_FORMS)
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), exponent=st.floats(-8, 8), n_actuators=st.integers(2, 7))
def test_compiled_equals_generic_property(name, seed, exponent, n_actuators):
    rng = np.random.default_rng(seed)
    gamma = rng.normal(size=(20, n_actuators, 2)) * 10.0**exponent
    wrench = rng.normal(size=(20, 2))
    compiled, generic = both(name)
    fast, slow = compiled.distribute(gamma, wrench), generic.distribute(gamma, wrench)
    np.testing.assert_array_equal(fast.status, slow.status)
    ok = slow.ok
    if ok.any():
        scale = np.abs(slow.torques[ok]).max(axis=1, keepdims=True)
        np.testing.assert_allclose(fast.torques[ok] / scale, slow.torques[ok] / scale, rtol=0, atol=1e-8)


@pytest.mark.parametrize("name", ["mu", "r", "min-norm", "qp", "min-max"])
def test_chunked_equals_whole(name, rng):
    from distributors.core.chunking import distribute_in_chunks

    gamma, wrench = hostile_batch(rng, count=230)
    whole = distributors.get(name).distribute(gamma, wrench, -2.0, 2.0)
    chunked = distribute_in_chunks(distributors.get(name), gamma, wrench, -2.0, 2.0, chunk_size=50)
    np.testing.assert_array_equal(chunked.status, whole.status)
    np.testing.assert_array_equal(chunked.messages, whole.messages)
    if distributors.get(name).capabilities.unique_solution:
        np.testing.assert_array_equal(chunked.torques, whole.torques)
    else:
        np.testing.assert_allclose(np.abs(chunked.torques).max(axis=1), np.abs(whole.torques).max(axis=1), rtol=1e-9)
    with pytest.raises(ValueError, match="flat batch"):
        distribute_in_chunks(distributors.get(name), gamma[None], wrench)


@pytest.mark.parametrize("shape", [(3, 2), (4, 2), (6, 3), (7, 4)])
@pytest.mark.parametrize("weights", [None, "varied"])
def test_batched_qp_compiled_equals_the_numpy_reference(shape, weights, rng):
    n_actuators, task_dim = shape
    count = 600
    gamma, wrench = rng.normal(size=(count, n_actuators, task_dim)), 0.5 * rng.normal(size=(count, task_dim))
    upper = np.where(rng.random((count, n_actuators)) < 0.8, rng.uniform(0.2, 1.0, (count, n_actuators)), np.inf)
    lower = np.where(rng.random((count, n_actuators)) < 0.8, -rng.uniform(0.2, 1.0, (count, n_actuators)), -np.inf)
    options = {} if weights is None else {"weights": tuple(rng.uniform(0.5, 2.0, n_actuators))}
    compiled = distributors.get("qp-batched", **options).distribute(gamma, wrench, lower, upper)
    generic = distributors.get("qp-batched", kernel="generic", **options).distribute(gamma, wrench, lower, upper)
    np.testing.assert_array_equal(compiled.status, generic.status)
    assert {Status.OK, Status.INFEASIBLE} <= set(compiled.status.tolist())
    np.testing.assert_allclose(compiled.torques, generic.torques, rtol=0, atol=1e-10)
    # the same steps up to round-off: (almost everywhere) the instances each settles and its number of Newton steps
    assert (compiled.info["batched"] == generic.info["batched"]).mean() > 0.99
    assert compiled.info["batched"].mean() > 0.7
    assert (compiled.solver.iterations == generic.solver.iterations).mean() > 0.95


def _numpy_verdicts(gamma, wrench, lower, upper, torques, weights):
    from distributors.checks.verification import check_answers, qp_optimality_batch

    problems = check_answers(
        gamma, wrench, lower, upper, torques, np.ones(len(gamma), dtype=bool), equilibrium_rtol=1e-9, limit_atol=1e-8
    )
    passed = problems == ""
    index = np.flatnonzero(passed)
    verdicts = qp_optimality_batch(gamma[index], torques[index], weights, lower[index], upper[index])
    passed[index[verdicts != ""]] = False
    return passed


@pytest.mark.parametrize("shape", [(4, 2), (3, 2), (6, 3)])
def test_compiled_screen_gives_the_numpy_checks_verdicts(shape, rng):
    from distributors.kernels import screen_box_qp

    n_actuators, task_dim = shape
    count = 400
    gamma, wrench = rng.normal(size=(count, n_actuators, task_dim)), 0.4 * rng.normal(size=(count, task_dim))
    upper = np.where(rng.random((count, n_actuators)) < 0.8, rng.uniform(0.2, 1.0, (count, n_actuators)), np.inf)
    lower = np.where(rng.random((count, n_actuators)) < 0.8, -rng.uniform(0.2, 1.0, (count, n_actuators)), -np.inf)
    weights = rng.uniform(0.5, 2.0, n_actuators)
    exact = distributors.get("qp-quadprog", weights=tuple(weights)).distribute(gamma, wrench, lower, upper).torques
    null = np.stack([np.linalg.svd(g.T)[2][-1] for g in gamma])  # a null-space direction of Γᵀ
    answers = np.where(np.isfinite(exact), exact, 0.0)
    kinds = np.arange(count) % 5
    answers[kinds == 1] += 1e-6 * rng.normal(size=(np.sum(kinds == 1), n_actuators))  # unbalanced
    answers[kinds == 2] += 1e-3 * null[kinds == 2]  # balanced, not optimal (or outside the limits)
    answers[kinds == 3] = np.where(np.isfinite(upper[kinds == 3]), upper[kinds == 3] + 0.1, answers[kinds == 3])  # violates
    answers[(kinds == 4) & (np.arange(count) % 10 == 4)] = np.nan
    compiled = screen_box_qp(gamma, wrench, lower, upper, answers, weights, equilibrium_rtol=1e-9, limit_atol=1e-8)
    reference = _numpy_verdicts(gamma, wrench, lower, upper, answers, weights)
    np.testing.assert_array_equal(compiled, reference)
    assert 0.1 < compiled.mean() < 0.9  # both verdicts occur


@pytest.mark.parametrize("shape", [(5, 3), (7, 4), (9, 6)])
@pytest.mark.parametrize("spec", [("mu", {}), ("mu", {"power": 2.0}), ("mu-adjugate", {}), ("eq15-as-printed", {})])
def test_compiled_sums_with_exactly_and_nearly_singular_sets_equal_the_numpy_path(shape, spec, rng):
    """The compiled sums with the poor sets' terms added from their adjugates (``mu_average_sets``) against the numpy
    paths, where some instances hold exactly singular sets (row 3 = 2 × row 1: dropped, or as printed kept) and some
    nearly singular ones (limit form), and some both. Statuses, τ and the info must agree."""
    name, options = spec
    n_actuators, task_dim = shape
    gamma, wrench = well_conditioned(rng, 40, n_actuators, task_dim)
    gamma[::2, 2] = 2.0 * gamma[::2, 0]
    gamma[::3, 1] = gamma[::3, 0] + 1e-11 * rng.normal(size=(len(gamma[::3]), task_dim))
    compiled = distributors.get(name, **options).distribute(gamma, wrench)
    generic = distributors.get(name, kernel="generic", **options).distribute(gamma, wrench)
    np.testing.assert_array_equal(compiled.status, generic.status)
    scale = np.abs(generic.torques).max(axis=1, keepdims=True)
    np.testing.assert_allclose(compiled.torques / scale, generic.torques / scale, rtol=0, atol=1e-9)
    key = "weights" if name == "mu" else "det_signs"
    np.testing.assert_allclose(compiled.info[key], generic.info[key], rtol=0, atol=1e-12)
    if name != "eq15-as-printed":
        residual = np.abs(np.einsum("nrd,nr->nd", gamma, compiled.torques) - wrench).max()
        assert residual < 1e-8


@pytest.mark.parametrize("shape", [(4, 3), (6, 3), (7, 4), (8, 5)])
@pytest.mark.parametrize("power", [1.0, 2.0, 3.0])
def test_generic_mu_compiled_equals_the_numpy_path(shape, power, rng):
    from distributors import kernels
    from distributors.geometry.primary_sets import primary_sets

    n_actuators, task_dim = shape
    gamma, wrench = well_conditioned(rng, 60, n_actuators, task_dim)
    gamma[::7, 1] = gamma[::7, 0] * (1 + 1e-11)  # a set with nearly dependent rows: the limit form, in numpy
    compiled = distributors.get("mu", power=power).distribute(gamma, wrench)
    generic = distributors.get("mu", power=power, kernel="generic").distribute(gamma, wrench)
    np.testing.assert_array_equal(compiled.status, generic.status)
    scale = np.abs(generic.torques).max(axis=1, keepdims=True)
    np.testing.assert_allclose(compiled.torques / scale, generic.torques / scale, rtol=0, atol=1e-10)
    np.testing.assert_allclose(compiled.info["weights"], generic.info["weights"], rtol=0, atol=1e-12)
    _, _, flagged = kernels.mu_average_any(gamma, wrench, primary_sets(n_actuators, task_dim), power, 1e-8)
    np.testing.assert_array_equal(flagged, np.arange(60) % 7 == 0)  # exactly the nearly singular ones go to numpy
