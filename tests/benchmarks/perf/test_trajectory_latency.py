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


@pytest.fixture(scope="module")
def crawl():
    return load_trajectory("solo12-crawl-path")


@pytest.mark.integration
def test_on_the_crawl_clarabel_solves_the_scheduled_problem_of_the_prepared_call(crawl):
    """At a point with a foot lifted and at one inside a window (normal-force bounds changing point to point), the raw
    Clarabel solve of the latency rows gives the prepared socp call's answer."""
    lifted = next(point for point, cones in enumerate(crawl.cones) if np.any(cones.max_normal == 0))
    window = next(point for point, inside in enumerate(crawl.in_transition) if inside and point != lifted)
    n_actuators, task_dim = crawl.gammas[0].shape
    call = distributors.get("socp").prepare(n_actuators, task_dim, crawl.lower, crawl.upper)
    for label, raw in raw_solvers("socp", crawl):
        for point in (lifted, window):
            answer = call(crawl.gammas[point], crawl.wrenches[point], crawl.cones[point])
            assert answer.ok, point
            np.testing.assert_allclose(np.asarray(raw(point).x), answer.torques, atol=1e-5, err_msg=f"{label} at {point}")


@pytest.mark.integration
def test_calls_on_the_crawl_are_split_in_and_away_from_the_transitions(crawl, monkeypatch):
    from benchmarks.perf import trajectories

    monkeypatch.setattr(trajectories, "load_trajectory", lambda name: crawl)
    rows, _ = trajectory_rows(60, cases={"solo12-crawl-path": ("socp", "socp-normal-ramp")})
    by_method = {row["method"]: row for row in rows}
    inside = int(crawl.in_transition[there_and_back(len(crawl.gammas), 60)].sum())
    assert 0 < inside < 60
    for name in ("socp", "socp-normal-ramp"):
        label = f"{name} on solo12-crawl-path"
        window, away = by_method[f"{label}, calls in transition windows"], by_method[f"{label}, calls away from transitions"]
        assert (window["instances"], away["instances"]) == (inside, 60 - inside)
        assert window["ns_median"] <= window["ns_p99"] <= window["ns_max"]
    assert by_method["socp on solo12-crawl-path, calls in transition windows"]["baseline"] == "Clarabel directly, a fresh solver"
    assert by_method["socp-normal-ramp on solo12-crawl-path, calls in transition windows"]["baseline"] == ""  # no raw solver
