"""The fast paths of the solver-backed methods for one instance per call (see :mod:`distributors.single`).

Each does what the solve pipeline (:mod:`distributors.pipeline`) does for an
instance that its first stage settles, in the same order and on the same
numbers, with the data written into buffers kept between calls:

- the limits QP through daqp or ``quadprog.solve_qp``: unit scaling by
  powers of two, the backend call, τ scaled back, then the equilibrium, limit
  and KKT checks (:func:`qp_fast`). daqp runs as one ``daqp.Model`` kept
  between calls, updated in place, so each solve starts from the last call's
  active set (a warm start along a path); quadprog has no warm start;
- the minimum-peak LP: for d = 2 the dual kernels with their certificate
  (peak ≤ dual bound); otherwise one HiGHS model kept warm between calls, its
  coefficients updated in place, so each solve starts from the last optimal
  basis (:func:`min_peak_fast`).

Before any of it, the finite test and a rank certificate
(:func:`~distributors.kernels.instance.unit_scale_certified`) stand in for
the rank SVD of ``distribute``. Whatever a fast path cannot certify (an
exception, an infeasible or failed solve, a time-out, a check that fails)
returns None, and ``distribute`` decides the instance.
"""

from __future__ import annotations

import time

import numpy as np

from distributors.distribution import Status
from distributors.kernels import instance as kernels
from distributors.problem import rank_threshold
from distributors.single import FastPath, InstanceLimits, InstanceResult, timed_out

OK = Status.OK

KKT_RTOL = 1e-6
"""The KKT tolerance of :func:`~distributors.verification.qp_optimality_batch`, the pipeline's optimality check."""


class QPWorkspace:
    """The buffers of one prepared QP: one float array (:func:`~distributors.kernels.instance.qp_layout`) for the
    tolerances, scales, limits, weights, τ and daqp's data, and one integer array for the multiplier convention and
    the finite limits' indices, so that each compiled call takes a few arguments."""

    def __init__(self, weights: np.ndarray, task_dim: int, limits: InstanceLimits, convention: int, tolerances: tuple) -> None:
        n_actuators = weights.size
        lower, upper, weight_start, torques, transposed, high, low, _, size = kernels.qp_layout(n_actuators, task_dim)
        self.data = np.zeros(size)
        self.data[: kernels.GAMMA_SCALE] = tolerances  # rcond, equilibrium rtol, limit atol, KKT rtol
        self.data[lower:upper], self.data[upper:weight_start] = limits.lower, limits.upper
        self.data[weight_start:torques] = weights
        self.torques = self.data[torques : torques + n_actuators]
        self.numbers = self.data[kernels.NUMBERS : kernels.NUMBERS + 6]
        self.transposed = self.data[transposed:high].reshape(task_dim, n_actuators)
        self.high, self.low = self.data[high:low], self.data[low : low + n_actuators + task_dim]
        self.lower_finite, self.upper_finite = np.isfinite(limits.lower), np.isfinite(limits.upper)
        lower_index, upper_index = np.flatnonzero(self.lower_finite), np.flatnonzero(self.upper_finite)
        self.index = np.concatenate(([convention, lower_index.size, upper_index.size], lower_index, upper_index)).astype(np.int64)


def qp_fast(
    backend: str,
    weights: np.ndarray,
    task_dim: int,
    limits: InstanceLimits,
    *,
    rcond: float | None,
    equilibrium_rtol: float,
    limit_atol: float,
    time_limit: float | None,
) -> FastPath:
    """min ½τᵀWτ s.t. Γᵀτ = w (eq. 7), lower ≤ τ ≤ upper for one instance, by ``backend`` ('daqp' or 'quadprog').

    Per call: the unit-scale data into the backend's buffers (with the rank
    certificate), the backend, then τ = x·b/a with every check of the pipeline
    (:func:`~distributors.kernels.instance.qp_answer_passes`), in two compiled calls around the backend's.
    """
    n_actuators = weights.size
    convention = kernels.DAQP_MULTIPLIERS if backend == "daqp" else kernels.QUADPROG_MULTIPLIERS
    tolerances = (rank_threshold(n_actuators, task_dim, rcond), equilibrium_rtol, limit_atol, KKT_RTOL)
    space = QPWorkspace(weights, task_dim, limits, convention, tolerances)
    scale_and_solve = (_daqp_solver if backend == "daqp" else _quadprog_solver)(weights, task_dim, space)
    passes, clock, data, index, torques, numbers = (
        kernels.qp_answer_passes,
        time.perf_counter,
        space.data,
        space.index,
        space.torques,
        space.numbers,
    )
    no_limit = time_limit is None

    def fast(gamma: np.ndarray, wrench: np.ndarray) -> InstanceResult | None:
        started = clock()
        answer, multipliers = scale_and_solve(gamma, wrench)
        if answer is None or not (no_limit or clock() - started <= time_limit):
            return None
        if not passes(gamma, wrench, answer, multipliers, data, index):
            return None
        _, residual, relative, violation, _, _ = numbers.tolist()
        return InstanceResult(torques.copy(), OK, residual, relative, violation)

    return fast


def _daqp_solver(weights: np.ndarray, task_dim: int, space: QPWorkspace):
    """``solve(gamma, wrench)``: daqp's answer at unit scale and its multipliers, or (None, ·).

    One ``daqp.Model``, set up on the first call and updated in place after
    (A, the bounds), keeps the last call's active set: a warm start. After a
    failed solve the next call sets it up afresh.
    """
    import daqp

    from distributors.backends.daqp import EQUALITY

    n_actuators = weights.size
    cost, linear = np.diag(weights), np.zeros(n_actuators)
    sense = np.zeros(n_actuators + task_dim, dtype=np.intc)
    sense[n_actuators:] = EQUALITY
    inputs, data, transposed, high, low = kernels.daqp_inputs, space.data, space.transposed, space.high, space.low
    none = np.zeros(0)
    model = daqp.Model()
    state = {"set up": False}

    def solve(gamma: np.ndarray, wrench: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        if inputs(gamma, wrench, data) == 0.0:
            return None, none
        try:
            if state["set up"]:  # the active set of the last call is kept: a warm start
                model.update(A=transposed, bupper=high, blower=low)
            else:
                model.setup(cost, linear, transposed, high, low, sense)
                state["set up"] = True
            solution, _, exit_flag, info = model.solve()
        except Exception:  # distribute keeps the backend's error as the instance's message
            state["set up"] = False
            return None, none
        if exit_flag <= 0:
            state["set up"] = False  # the next call starts afresh
            return None, none
        return solution, (info.get("lam", none) if isinstance(info, dict) else none)

    return solve


def _quadprog_solver(weights: np.ndarray, task_dim: int, space: QPWorkspace):
    """``solve(gamma, wrench)``: quadprog's answer at unit scale and its multipliers, or (None, ·) (no warm start)."""
    import quadprog

    from distributors.backends.quadprog import _limit_block

    n_actuators = weights.size
    block = _limit_block(n_actuators, space.lower_finite, space.upper_finite)
    constraints = np.empty((n_actuators, task_dim + block.shape[1]))
    constraints[:, task_dim:] = block
    rhs = np.empty(task_dim + block.shape[1])
    cost, linear = np.diag(weights), np.zeros(n_actuators)
    inputs, backend, data, index = kernels.quadprog_inputs, quadprog.solve_qp, space.data, space.index
    none = np.zeros(0)

    def solve(gamma: np.ndarray, wrench: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        if inputs(gamma, wrench, data, index, constraints, rhs) == 0.0:
            return None, none
        try:
            solution, _, _, _, multipliers, _ = backend(cost, linear, constraints, rhs, task_dim)
        except Exception:  # "constraints are inconsistent, no solution" and the like: distribute decides
            return None, none
        return solution, multipliers

    return solve


def min_peak_fast(
    n_actuators: int, task_dim: int, limits: InstanceLimits, *, dual_d2: bool, rcond: float | None, time_limit: float | None
) -> FastPath:
    """min t s.t. Γᵀτ = w, |τᵢ| ≤ t, lower ≤ τ ≤ upper for one instance (``min-max``'s pipeline, its first stage):
    the d = 2 dual kernels with their certificate where enabled, else the warm HiGHS model."""
    from distributors.min_max import DUALITY_RTOL

    threshold = rank_threshold(n_actuators, task_dim, rcond)
    lower, upper = limits.lower, limits.upper
    if task_dim == 2 and dual_d2:
        unlimited = not limits.any_finite
        lower_at, upper_at, torques_at, _, size = kernels.peak_layout(n_actuators)
        data = np.zeros(size)
        data[kernels.RCOND], data[kernels.EQUILIBRIUM_RTOL] = threshold, DUALITY_RTOL
        data[lower_at:upper_at], data[upper_at:torques_at] = lower, upper
        torques, numbers, passes = (
            data[torques_at : torques_at + n_actuators],
            data[kernels.NUMBERS : kernels.NUMBERS + 6],
            kernels.min_peak_d2_passes,
        )

        def dual(gamma: np.ndarray, wrench: np.ndarray) -> InstanceResult | None:
            if not passes(gamma, wrench, data, unlimited):
                return None
            _, residual, relative, violation, _, peak = numbers.tolist()
            return InstanceResult(torques.copy(), OK, residual, relative, violation, "", {"peak": peak, "objective": peak})

        return dual
    solve = _highs_solver(n_actuators, task_dim, limits)
    work, rows, numbers = np.empty((task_dim, task_dim)), np.empty((1, n_actuators)), np.empty(6)

    def fast(gamma: np.ndarray, wrench: np.ndarray) -> InstanceResult | None:
        gamma_scale, wrench_scale = kernels.unit_scale_certified(gamma, wrench, threshold, work)
        if gamma_scale == 0.0:
            return None
        started = time.perf_counter()
        answer = solve(gamma, wrench, gamma_scale, wrench_scale)
        if answer is None or timed_out(started, time_limit):
            return None
        kernels.answer_checks(gamma, wrench, lower, upper, answer, wrench_scale / gamma_scale, rows[0], numbers)
        if not (numbers[0] == 1.0 and numbers[2] <= 1e-9 and numbers[4] <= 1e-9):
            return None
        peak = float(np.abs(rows[0]).max())
        return InstanceResult(rows[0].copy(), Status.OK, numbers[1], numbers[2], numbers[3], info={"peak": peak, "objective": peak})

    return fast


def _highs_solver(n_actuators: int, task_dim: int, limits: InstanceLimits):
    """``solve(gamma, wrench, a, b)``: the LP at unit scale on one HiGHS model kept warm between calls."""
    import highspy

    from distributors.min_max import peak_model
    from distributors.verification import set_balance_coefficients

    highs = peak_model(n_actuators, task_dim)
    infinity = highspy.kHighsInf
    optimal = highspy.HighsModelStatus.kOptimal
    columns = np.arange(n_actuators, dtype=np.int32)
    rows = np.arange(task_dim, dtype=np.int32)
    lower, upper = limits.lower, limits.upper

    def solve(gamma: np.ndarray, wrench: np.ndarray, gamma_scale: float, wrench_scale: float) -> np.ndarray | None:
        torque_scale = wrench_scale / gamma_scale
        set_balance_coefficients(highs, gamma / gamma_scale)
        load = wrench / wrench_scale
        highs.changeRowsBounds(task_dim, rows, load, load)
        highs.changeColsBounds(
            n_actuators, columns, np.maximum(lower / torque_scale, -infinity), np.minimum(upper / torque_scale, infinity)
        )
        highs.run()
        if highs.getModelStatus() != optimal:
            highs.clearSolver()
            return None
        return np.array(highs.getSolution().col_value[:n_actuators])

    return solve
