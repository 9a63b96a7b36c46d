"""Answers at the edges: locked actuators, instances feasible only on the boundary of the limits."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors import Status

QP_METHODS = [name for name in distributors.names() if distributors.solves(name) == "QP"]


@pytest.mark.parametrize("name", QP_METHODS)
@pytest.mark.parametrize("gap", [0.0, 1e-7])
def test_a_locked_actuator_gives_the_unique_answer(name, gap):
    # τ₂ is held at 0.5 (or within 1e-7 of it): τ₁ + τ₃ = 1 and τ₂ + τ₃ = 2 then leave τ = (−0.5, 0.5, 1.5), by hand
    gamma = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    lower, upper = np.array([-5.0, 0.5, -5.0]), np.array([5.0, 0.5 + gap, 5.0])
    result = distributors.get(name).distribute(gamma, np.array([1.0, 2.0]), lower, upper)
    assert result.status == Status.OK, result.messages
    np.testing.assert_allclose(result.torques, [-0.5, 0.5, 1.5], atol=1e-6)


@pytest.mark.parametrize("name", ["qp", "qp-batched", "qp-daqp", "qp-clarabel"])
def test_an_instance_feasible_only_on_the_boundary_is_solved(name):
    # the rows 3 and 4 would pull w away from (0, 1) unless idle, so τ = (1, 1, 0, 0) is the only point of the box
    # that balances it: Γᵀτ = (−2 + 2, −1 + 2) = (0, 1)
    gamma = np.array([[-2.0, -1.0], [2.0, 2.0], [-1.0, -2.0], [2.0, 1.0]])
    result = distributors.get(name).distribute(gamma, np.array([0.0, 1.0]), 0.0, 1.0)
    assert result.status == Status.OK, result.messages
    np.testing.assert_allclose(result.torques, [1.0, 1.0, 0.0, 0.0], atol=1e-7)


def test_quadprog_alone_refuses_it_and_the_default_qp_falls_back():
    gamma = np.array([[-2.0, -1.0], [2.0, 2.0], [-1.0, -2.0], [2.0, 1.0]])
    alone = distributors.get("qp-quadprog").distribute(gamma, np.array([0.0, 1.0]), 0.0, 1.0)
    default = distributors.get("qp").distribute(gamma, np.array([0.0, 1.0]), 0.0, 1.0)
    assert alone.status != Status.OK and "inconsistent" in str(alone.solver.solver_status)
    assert default.status == Status.OK and default.solver.claimed_solved


SCALES = [1e-300, 1e-200, 1e-100, 1e-80, 1e-20, 1.0, 1e20, 1e80, 1e100, 1e154, 1e200, 1e300]


@pytest.mark.parametrize("name", distributors.names())
def test_every_instance_gets_a_status_across_the_float_range(name):
    """Γ from 1e-300 to 1e300 (d = 2 and 3, with and without limits): nothing raises, and OK always means an answer."""
    rng = np.random.default_rng(7)
    distributor = distributors.get(name)
    capabilities = distributor.capabilities
    for task_dim in (2, 3):
        gamma = rng.normal(size=(len(SCALES), 4, task_dim)) * np.array(SCALES)[:, None, None]
        wrench = rng.normal(size=(len(SCALES), task_dim))
        for limits in ((), (-10.0, 10.0)):
            result = distributor.distribute(gamma, wrench, *limits)
            assert result.status.shape == (len(SCALES),) and set(result.status) <= set(Status)
            ok = result.ok
            assert np.isfinite(result.torques[ok]).all()
            if capabilities.balances_wrench:
                assert (result.relative_residual[ok] <= capabilities.equilibrium_rtol).all()
            if limits and capabilities.honours_limits:
                assert (np.abs(result.torques[ok]) <= 10.0 * (1 + 1e-8)).all()


@pytest.mark.parametrize("name", [name for name in distributors.names() if distributors.capabilities(name).closed_form])
def test_the_d2_closed_forms_are_scale_free_over_the_float_range(name):
    """τ(aΓ, w) = τ(Γ, w)/a with status OK, for a from 1e-300 to 1e300 (the rank test and the solve at unit scale)."""
    rng = np.random.default_rng(11)
    gamma, wrench = rng.normal(size=(4, 2)), rng.normal(size=2)
    distributor = distributors.get(name)
    reference = distributor.distribute(gamma, wrench)
    assert reference.answered  # OK; UNBALANCED for eq. 15 as printed, whose τ is kept
    for scale in SCALES:
        scaled = distributor.distribute(gamma * scale, wrench)
        assert scaled.status == reference.status, (scale, scaled.messages)
        np.testing.assert_allclose(scaled.torques * scale, reference.torques, rtol=1e-12, atol=0)


@pytest.mark.parametrize("name", distributors.names())
def test_one_distributor_is_safe_to_call_from_several_threads(name):
    """Four threads share one object: every call gives what a call alone gives."""
    from concurrent.futures import ThreadPoolExecutor

    rng = np.random.default_rng(5)
    batches = [(rng.normal(size=(30, 4, 2)), 0.3 * rng.normal(size=(30, 2))) for _ in range(8)]
    distributor = distributors.get(name)
    alone = [distributor.distribute(gamma, wrench, -0.6, 0.6) for gamma, wrench in batches]
    with ThreadPoolExecutor(max_workers=4) as pool:
        together = list(pool.map(lambda batch: distributor.distribute(batch[0], batch[1], -0.6, 0.6), batches))
    for one, other in zip(alone, together):
        np.testing.assert_array_equal(one.status, other.status)
        if distributor.capabilities.unique_solution:
            np.testing.assert_allclose(one.torques, other.torques, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("rcond", [-1.0, float("nan"), 1.0, "small", True])
def test_a_bad_rcond_is_refused_by_name(rcond):
    with pytest.raises(ValueError, match="rcond must be None or a number"):
        distributors.get("mu", rcond=rcond)


def test_master_slave_needs_integer_indices():
    with pytest.raises(ValueError, match=r"primary must list actuator indices \(integers\); got \(1.5, 2\)"):
        distributors.get("master-slave", primary=(1.5, 2))


@pytest.mark.parametrize("name", ["mu\n", "a/b", "..", ".", "x" * 300])
def test_names_that_cannot_be_files_are_refused(name):
    from benchmarks.run.folders import check_name

    with pytest.raises(ValueError, match="cannot be used as a file name"):
        check_name(name, "run")


def test_a_distributor_named_twice_is_a_usage_error(capsys, tmp_path):
    from benchmarks.cli import main

    assert main(["run", "paper-horizontal", "--distributors", "mu", "mu", "--output", str(tmp_path)]) == 2
    assert "'mu' more than once" in capsys.readouterr().err


@pytest.mark.parametrize("run_id", ["../escape", "a/b", ".", "x" * 300])
def test_a_run_id_that_cannot_be_a_folder_is_a_usage_error(run_id, capsys, tmp_path):
    from benchmarks.cli import main

    code = main(["run", "paper-horizontal", "--distributors", "mu", "--run-id", run_id, "--output", str(tmp_path / "out")])
    assert code == 2 and "cannot be used as a file name" in capsys.readouterr().err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())  # nothing left behind
