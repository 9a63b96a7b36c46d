"""The solve pipeline: stages fall back in order, every answer is judged, unsolved instances are decided."""

from __future__ import annotations

import numpy as np

from distributors import SolverReport, Status
from distributors.checks.pipeline import Attempt, Stage, Tolerances, batch_stage, per_instance_stage, solve_in_stages
from distributors.core.problem import prepare_problem

TOLERANCES = Tolerances(equilibrium_rtol=1e-9, limit_atol=1e-9)
GAMMA = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
WRENCH = np.array([1.0, 2.0])
MIN_NORM = np.linalg.pinv(GAMMA.T) @ WRENCH  # an independent answer that balances w


def claimed(problem, torques):
    report = SolverReport.blank(problem.size)
    report.claimed_solved[:] = True
    return Attempt(torques=np.broadcast_to(torques, (problem.size, problem.n_actuators)).copy(), report=report)


def test_a_wrong_answer_falls_back_to_the_next_stage():
    problem = prepare_problem(np.stack([GAMMA, GAMMA]), WRENCH)
    wrong = batch_stage(lambda p: claimed(p, np.zeros(3)), status_text="wrong")
    right = batch_stage(lambda p: claimed(p, MIN_NORM), status_text="right")
    output, answered_by = solve_in_stages(problem, [wrong, right], TOLERANCES)
    assert (output.status == Status.OK).all() and (answered_by == 1).all()
    np.testing.assert_allclose(output.torques, np.stack([MIN_NORM, MIN_NORM]))
    assert list(output.solver.solver_status) == ["right", "right"]


def test_a_refuted_answer_at_the_last_stage_fails_with_the_verdict():
    problem = prepare_problem(GAMMA[None], WRENCH)
    balanced_not_optimal = MIN_NORM + np.array([1.0, 1.0, -1.0])  # + a null-space vector of Γᵀ
    assert np.allclose(GAMMA.T @ balanced_not_optimal, WRENCH)
    verdict = np.array(["not optimal: x"], dtype=object)
    stage = Stage(attempt=lambda p: claimed(p, balanced_not_optimal), optimality=lambda *args: verdict)
    output, _ = solve_in_stages(problem, [stage], TOLERANCES)
    assert output.status[0] == Status.FAILED and output.messages[0].startswith("not optimal: x (solver status:")


def test_a_verdict_of_the_stage_is_final_and_if_rejected_applies_only_to_rejections():
    problem = prepare_problem(np.stack([GAMMA, GAMMA]), WRENCH)

    def attempt(p):
        result = claimed(p, np.stack([MIN_NORM, np.zeros(3)]))
        result.verdict = np.array([Status.FAILED, Status.OK], dtype=np.int8)
        result.if_rejected = np.array([Status.OK, Status.INFEASIBLE], dtype=np.int8)
        result.messages = np.array(["timeout", "certificate"], dtype=object)
        return result

    output, _ = solve_in_stages(problem, [Stage(attempt=attempt)], TOLERANCES)
    assert list(output.status) == [Status.FAILED, Status.INFEASIBLE]  # the right τ of instance 0 is not judged
    assert list(output.messages) == ["timeout", "certificate"] and not output.solver.claimed_solved[1]


def test_an_unsolved_instance_is_infeasible_only_when_proven():
    # |τᵢ| ≤ 0.1 cannot give w = (1, 2) (at most 0.2 + 0.1 per coordinate); |τᵢ| ≤ 10 can
    gamma = np.stack([GAMMA, GAMMA])
    problem = prepare_problem(gamma, WRENCH, np.array([[-0.1] * 3, [-10.0] * 3]), np.array([[0.1] * 3, [10.0] * 3]))
    nothing = per_instance_stage(lambda *args: (None, "gave up", {}), time_limit=None)
    output, _ = solve_in_stages(problem, [nothing], TOLERANCES)
    assert output.status[0] == Status.INFEASIBLE and "Farkas" in output.messages[0]
    assert output.status[1] == Status.FAILED and output.messages[1] == "no solution vector returned (solver status: gave up)"


def test_an_instance_stage_sees_unit_scale_data_and_its_answer_is_scaled_back():
    seen = []

    def solve(gamma, wrench, lower, upper):
        seen.append((np.abs(gamma).max(), np.abs(wrench).max()))
        return np.linalg.pinv(gamma.T) @ wrench, "solved", {"iterations": 3}

    problem = prepare_problem(GAMMA[None] * 1e6, WRENCH * 1e-5)
    output, _ = solve_in_stages(problem, [per_instance_stage(solve, time_limit=None)], TOLERANCES)
    assert all(0.5 <= value <= 2.0 for pair in seen for value in pair)
    np.testing.assert_allclose(output.torques[0], MIN_NORM * 1e-11, rtol=1e-12, atol=1e-12 * 1e-11)
    assert output.solver.iterations[0] == 3 and output.solver.claimed_solved[0]


def test_an_exception_in_one_instance_fails_only_that_instance():
    calls = []

    def solve(gamma, wrench, lower, upper):
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("backend crashed")
        return np.linalg.pinv(gamma.T) @ wrench, "solved", {}

    output, _ = solve_in_stages(prepare_problem(np.stack([GAMMA, GAMMA]), WRENCH), [per_instance_stage(solve)], TOLERANCES)
    assert list(output.status) == [Status.FAILED, Status.OK] and output.messages[0] == "RuntimeError: backend crashed"
