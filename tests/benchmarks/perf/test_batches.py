"""The batch rows of ``bench perf``: each method's batch beside plain loops of the raw solvers on the same instances."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from benchmarks.perf import batches
from benchmarks.perf.trajectories import load_trajectory

pytestmark = pytest.mark.integration  # URDF robots and timed rounds


def test_the_raw_loops_solve_the_batchs_problems():
    """The warm daqp loop's answers are the batch's (qp-daqp), instance by instance: like is compared with like."""
    path = load_trajectory("trifinger-cube-path")
    order = np.resize(np.arange(len(path.gammas)), 150)
    import daqp

    n_actuators, task_dim = path.gammas[0].shape
    batch = distributors.get("qp-daqp").distribute(
        np.stack([path.gammas[p] for p in order]), np.stack([path.wrenches[p] for p in order]), path.lower, path.upper
    )
    sense = np.zeros(n_actuators + task_dim, dtype=np.intc)
    sense[n_actuators:] = 5
    for k in (0, 77, 149):
        point = order[k]
        high = np.r_[np.broadcast_to(path.upper, (n_actuators,)), path.wrenches[point]]
        low = np.r_[np.broadcast_to(path.lower, (n_actuators,)), path.wrenches[point]]
        found = daqp.solve(np.eye(n_actuators), np.zeros(n_actuators), np.ascontiguousarray(path.gammas[point].T), high, low, sense)
        np.testing.assert_allclose(np.asarray(found[0]), batch.torques[k], atol=1e-9)


def test_rows_of_a_short_run(monkeypatch):
    monkeypatch.setattr(batches, "BATCHES", {"dual-ur5-box-path": ("qp-daqp", "min-max")})
    rows = {row["method"]: row for row in batches.batch_rows(60, rounds=1)}
    assert set(rows) == {
        "daqp.solve in a loop on dual-ur5-box-path", "a warm daqp model in a loop on dual-ur5-box-path",
        "a warm HiGHS model in a loop on dual-ur5-box-path", "a warm daqp LP model in a loop on dual-ur5-box-path",
        "qp-daqp on dual-ur5-box-path", "min-max on dual-ur5-box-path",
    }  # fmt: skip
    qp = rows["qp-daqp on dual-ur5-box-path"]
    loops = ("daqp.solve in a loop on dual-ur5-box-path", "a warm daqp model in a loop on dual-ur5-box-path")
    fastest = min(rows[label]["ns_median"] for label in loops)
    assert qp["baseline_ns"] == pytest.approx(fastest) and qp["ratio"] == pytest.approx(qp["ns_median"] / fastest)
    assert qp["target"] == "<= 1.5"
    lp_loops = ("a warm HiGHS model in a loop", "a warm daqp LP model in a loop")
    fastest_lp = min(lp_loops, key=lambda label: rows[f"{label} on dual-ur5-box-path"]["ns_median"])
    assert rows["min-max on dual-ur5-box-path"]["baseline"] == fastest_lp
    assert all(row["instances"] == 60 for row in rows.values())


def test_the_daqp_lp_loop_solves_the_batchs_lp():
    """The warm daqp LP model of the raw loop reaches min-max's peak at each point of the dual UR5's path (1e-8):
    the LP row compares like with like."""
    from benchmarks.perf.trajectories import daqp_peak_model

    path = load_trajectory("dual-ur5-box-path")
    solve = daqp_peak_model(path)
    batch = distributors.get("min-max").distribute(np.stack(path.gammas), np.stack(path.wrenches), path.lower, path.upper)
    n_actuators = path.gammas[0].shape[0]
    for point in range(len(path.gammas)):
        answer, _, flag, _ = solve(point)
        assert flag >= 1
        assert np.abs(answer[:n_actuators]).max() == pytest.approx(np.abs(batch.torques[point]).max(), rel=1e-8)
