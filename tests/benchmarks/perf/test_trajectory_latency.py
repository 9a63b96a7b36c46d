"""The trajectory latency rows compare like with like: each raw solver solves the prepared call's problem."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from benchmarks.perf.trajectories import load_trajectory, raw_solvers, there_and_back, trajectory_rows


def test_a_path_is_travelled_there_and_back():
    np.testing.assert_array_equal(there_and_back(4, 10), [0, 1, 2, 3, 2, 1, 0, 1, 2, 3])
    np.testing.assert_array_equal(there_and_back(1, 3), [0, 0, 0])


@pytest.mark.integration
def test_raw_solvers_answer_the_same_problems_as_the_prepared_calls():
    path = load_trajectory("trifinger-cube-path")
    n_actuators, task_dim = path.gammas[0].shape
    for name, solution_of, tolerance in (
        ("qp-cones", lambda found: np.asarray(found[0]), 1e-8),
        ("socp", lambda found: np.asarray(found.x), 1e-5),
        ("qp-daqp", lambda found: np.asarray(found[0]), 1e-8),
    ):
        call = distributors.get(name).prepare(n_actuators, task_dim, path.lower, path.upper)
        with_cones = distributors.capabilities(name).honours_cones
        for label, raw in raw_solvers(name, path):
            for point in (0, 37, 80):
                answer = call(path.gammas[point], path.wrenches[point], path.cones[point] if with_cones else None)
                assert answer.ok, (name, point)
                np.testing.assert_allclose(solution_of(raw(point)), answer.torques, atol=tolerance, err_msg=f"{name}: {label}")


@pytest.mark.integration
def test_rows_and_samples_of_a_short_run():
    rows, along = trajectory_rows(40, cases={"paper-horizontal-limits": ("qp-daqp",)})
    methods = [row["method"] for row in rows]
    main = next(row for row in rows if row["method"] == "qp-daqp on paper-horizontal-limits")
    assert main["baseline"] == "daqp, a warm model" and main["ratio"] == pytest.approx(main["ns_median"] / main["baseline_ns"])
    assert main["ns_median"] <= main["ns_p99"] <= main["ns_max"]
    assert "qp-daqp on paper-horizontal-limits: set-up (prepare, first call)" in methods
    assert any("garbage collector off" in method for method in methods)
    assert len(along) == 2 * 40 and {sample["method"] for sample in along} == {
        "qp-daqp on paper-horizontal-limits",
        "daqp, a warm model, beside qp-daqp",
    }
