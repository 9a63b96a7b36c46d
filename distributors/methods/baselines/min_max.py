"""Minimum peak torque: min maxᵢ |τᵢ| s.t. Γᵀτ = w (and limits), an LP.

The answer is the lower bound on peak torque at each instance: no τ that
balances w (eq. 7) within the same limits has a smaller ∞-norm. The benchmark
reports every other method's gap to it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from distributors.backends.daqp import EQUALITY
from distributors.checks.pipeline import (
    DEFAULT_TIME_LIMIT,
    Attempt,
    Stage,
    Tolerances,
    as_certified,
    batch_stage,
    indexed,
    per_instance_stage,
    shared_limits,
    solve_in_stages,
    validated_time_limit,
)
from distributors.checks.verification import new_highs, set_balance_coefficients
from distributors.core.capabilities import Guarantees
from distributors.core.distribution import SolverReport, Status
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.problem import Array, ForceProblem, rank_threshold
from distributors.core.rows import row_max
from distributors.kernels import instance as kernels
from distributors.kernels import min_peak_d2, min_peak_limits_d2
from distributors.kernels.baselines import warm_blocks
from distributors.kernels.baselines.min_peak_lp import DAQP_INFINITY, certify_peak_lp, fill_peak_lp, peak_lp_layout
from distributors.kernels.warmup import direct_entry, read_only
from distributors.methods.baselines.qp import unlimited_instances
from distributors.prepared.call import FastPath, InstanceLimits, InstanceResult, first_limits, timed_out

METHODS = ("highspy", "highs", "highs-ds", "highs-ipm")

FALLBACK_METHOD = "highs-ds"
"""The 'highspy' method's last stage: a fresh LP by HiGHS's dual simplex (``scipy.optimize.linprog``), for the
instances whose warm-started answer fails the checks (a warm basis from a far instance can leave an answer 5e-8
outside the limits, within HiGHS's own tolerance of 1e-7 but not the checks' 1e-9)."""

DUALITY_RTOL = 1e-9
"""A d = 2 dual solution is accepted when its peak is within this of its own lower bound (weak duality)."""

DUAL_STATUS = "dual d = 2 (certified)"
"""The solver status of an instance that the d = 2 dual kernels settled."""


class MinimumPeak(Distributor):
    """min t s.t. Γᵀτ = w, −t ≤ τᵢ ≤ t, lower ≤ τ ≤ upper, solved with HiGHS.

    Variables (τ, t). Registered as ``min-max``.

    Parameters
    ----------
    method : str
        'highspy' (default): where the instances share their limits, first one
        warm daqp model of the LP along the batch, each answer polished to its
        vertex and kept only where its dual bound certifies it
        (:func:`warm_lp_stage`); then one HiGHS model per call, built once and
        updated in place for each instance (the coefficients of Γ, the
        right-hand side w, the limits), so each solve starts from the previous
        optimal basis — about 30× faster than building the LP afresh. 'highs',
        'highs-ds' (dual simplex) or 'highs-ipm': a fresh LP per instance
        through ``scipy.optimize.linprog``.
    dual_d2 : bool
        True (default): instances with d = 2 are solved in compiled kernels.
        Without limits, through the LP's dual, max wᵀλ s.t. ‖Γλ‖₁ ≤ 1, by a
        weighted median (:func:`distributors.kernels.min_peak_d2`); with
        limits, as the least t whose zonotope Σᵢ Γᵢ[max(lᵢ, −t), min(uᵢ, t)]
        holds w (:func:`distributors.kernels.min_peak_limits_d2`). Each
        answer carries its own certificate: a dual point whose Lagrangian
        bound its peak must meet within ``DUALITY_RTOL`` (no τ that balances
        w within the limits has a smaller peak), and it must pass the checks
        every solver's answer passes (equilibrium, limits). Whatever fails
        the certificate, or where the construction does not apply (ties,
        the box bound binding, infeasible limits), goes to HiGHS. False:
        HiGHS for all.
    time_limit : float, optional
        Seconds per instance before it is stopped as ``FAILED`` ("timeout").
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).

    Notes
    -----
    Only the peak is unique; the minimiser need not be (any τ on the optimal
    face is a minimiser). With warm starts, which optimal τ is returned can
    depend on the instances solved before it, so ``capabilities`` declares
    ``unique_solution=False`` and ``info['objective']`` (= ``info['peak']``,
    the optimal t) is what agrees between batched and per-instance calls.
    Repeated calls on the same batch are bitwise identical.
    """

    def __init__(
        self,
        method: str = "highspy",
        *,
        dual_d2: bool = True,
        time_limit: float | None = DEFAULT_TIME_LIMIT,
        rcond: float | None = None,
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {method!r}")
        if not isinstance(dual_d2, bool):
            raise ValueError(f"dual_d2 must be True or False; got {dual_d2!r}")
        super().__init__(rcond=rcond)
        self.method = method
        self.dual_d2 = dual_d2
        self.time_limit = validated_time_limit(time_limit)

    @property
    def capabilities(self) -> Capabilities:  # type: ignore[override]
        """Limits honoured; the minimiser is unique only without warm starts (see Notes); the lower bound on peak torque."""
        return Capabilities(
            guarantees=Guarantees(
                honours_limits=True,
                unique_solution=self.method != "highspy",
                lower_bound_of="peak",
                solves_rank_deficient=True,
                balances_wrench=True,
                deterministic=True,
                complete=True,
            ),
            family="baseline",
        )

    def stages(self, problem: ForceProblem) -> list[Stage]:
        """The d = 2 dual kernels (where enabled), then (the 'highspy' method) the certified warm daqp LP along the
        batch (:func:`warm_lp_stage`), then HiGHS per instance, warm, and for what it answers outside the checks a
        fresh LP per instance (:data:`FALLBACK_METHOD`).

        Before HiGHS, an instance whose limits a d = 2 Farkas certificate proves infeasible is settled as INFEASIBLE
        (a few µs, where HiGHS would take tens), as the QP does.
        """
        stages = [batch_stage(_dual_d2_attempt, status_text=DUAL_STATUS)] if self.dual_d2 and problem.task_dim == 2 else []
        if self.method == "highspy":
            stages.append(warm_lp_stage(rcond=self.rcond, time_limit=self.time_limit))
        prepare = self._highspy_solver if self.method == "highspy" else self._linprog_solver
        solver = per_instance_stage(prepare=lambda sub: indexed(prepare(sub), sub), time_limit=self.time_limit)
        stages.append(replace(solver, after_certificates=True))
        if self.method == "highspy":  # what the warm model answers outside the checks: a fresh LP, from no basis
            fresh = lambda sub: indexed(self._linprog_solver(sub, FALLBACK_METHOD), sub)  # noqa: E731
            stages.append(per_instance_stage(prepare=fresh, time_limit=self.time_limit))
        return stages

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        tolerances = Tolerances(self.capabilities.equilibrium_rtol, self.capabilities.limit_atol)
        output, _ = solve_in_stages(problem, self.stages(problem), tolerances)
        peak = row_max(np.abs(output.torques))
        output.per_instance["peak"] = peak
        output.per_instance["objective"] = peak
        return output

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: Any):
        """One instance per call (:meth:`prepare`, with the 'highspy' method): the d = 2 dual kernels, else one warm
        daqp model of the LP whose answer is polished and certified by its dual bound, and the warm HiGHS model for
        what that cannot certify (:func:`min_peak_fast`)."""
        if self.method != "highspy":
            return None
        return min_peak_fast(n_actuators, task_dim, limits, dual_d2=self.dual_d2, rcond=self.rcond, time_limit=self.time_limit)

    def _highspy_solver(self, problem: ForceProblem) -> Callable[..., tuple[Array | None, str, dict[str, Any]]]:
        import highspy

        n_actuators, task_dim = problem.n_actuators, problem.task_dim
        infinity = highspy.kHighsInf
        highs = peak_model(n_actuators, task_dim)
        optimal = highspy.HighsModelStatus.kOptimal
        rows, columns = np.arange(task_dim, dtype=np.int32), np.arange(n_actuators, dtype=np.int32)
        free = np.full(n_actuators, infinity)

        def solve_instance(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None):
            set_balance_coefficients(highs, gamma)  # and the rows' and columns' bounds in one call each
            balance = np.array(wrench, dtype=np.float64)
            highs.changeRowsBounds(task_dim, rows, balance, balance)
            low = -free if lower is None else np.array(lower, dtype=np.float64)  # ±inf is HiGHS's infinity
            high = free if upper is None else np.array(upper, dtype=np.float64)
            highs.changeColsBounds(n_actuators, columns, low, high)
            highs.run()
            model_status = highs.getModelStatus()
            iterations = highs.getInfoValue("simplex_iteration_count")[1]
            if model_status != optimal:
                text = highs.modelStatusToString(model_status)
                highs.clearSolver()
                return None, text, {"iterations": iterations}
            return np.array(highs.getSolution().col_value[:n_actuators]), "Optimal", {"iterations": iterations}

        return solve_instance

    def _linprog_solver(
        self, problem: ForceProblem, method: str | None = None
    ) -> Callable[..., tuple[Array | None, str, dict[str, Any]]]:
        from scipy.optimize import linprog  # imported here: scipy.optimize alone takes half a second to import

        n_actuators, task_dim = problem.n_actuators, problem.task_dim
        cost = np.zeros(n_actuators + 1)
        cost[-1] = 1.0
        eye = np.eye(n_actuators)
        peak_rows = np.block([[eye, -np.ones((n_actuators, 1))], [-eye, -np.ones((n_actuators, 1))]])
        peak_bounds = np.zeros(2 * n_actuators)

        def solve_instance(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None):
            equality = np.hstack([gamma.T, np.zeros((task_dim, 1))])
            low = np.full(n_actuators, -np.inf) if lower is None else lower
            high = np.full(n_actuators, np.inf) if upper is None else upper
            bounds = [(None if np.isinf(a) else a, None if np.isinf(b) else b) for a, b in zip(low, high)]
            bounds.append((0.0, None))
            result = linprog(
                cost, A_ub=peak_rows, b_ub=peak_bounds, A_eq=equality, b_eq=wrench, bounds=bounds, method=method or self.method
            )
            answer = result.x[:n_actuators] if result.status == 0 else None
            return answer, result.message, {"iterations": getattr(result, "nit", -1)}

        return solve_instance


def peak_model(n_actuators: int, task_dim: int) -> Any:
    """min t s.t. Γᵀτ = w, ±τᵢ − t ≤ 0 as a silent HiGHS model (dual simplex); Γ's coefficients, w and the limits are
    the caller's to set per instance (the columns are τ, then t)."""
    import highspy

    infinity = highspy.kHighsInf
    highs = new_highs()
    highs.setOptionValue("simplex_strategy", 1)
    highs.addVars(n_actuators + 1, np.r_[np.full(n_actuators, -infinity), 0.0], np.full(n_actuators + 1, infinity))
    highs.changeColCost(n_actuators, 1.0)
    actuators = np.arange(n_actuators, dtype=np.int32)
    for _ in range(task_dim):  # the equilibrium rows; their coefficients are set per instance
        highs.addRow(0.0, 0.0, n_actuators, actuators, np.ones(n_actuators))
    for actuator in range(n_actuators):
        for sign in (1.0, -1.0):
            highs.addRow(-infinity, 0.0, 2, np.array([actuator, n_actuators], dtype=np.int32), np.array([sign, -1.0]))
    return highs


def _dual_d2_attempt(problem: ForceProblem) -> Attempt:
    """The d = 2 dual kernels (see ``MinimumPeak``'s ``dual_d2``), each answer with its certificate: its peak meets its bound."""
    count, n_actuators = problem.size, problem.n_actuators
    unlimited = unlimited_instances(problem)
    torques = np.full((count, n_actuators), np.nan)
    bound = np.full(count, np.nan)
    settled = np.zeros(count, dtype=bool)
    free = np.flatnonzero(unlimited)
    if free.size:
        torques[free], bound[free], settled[free] = min_peak_d2(problem.gamma[free], problem.wrench[free])
    limited = np.flatnonzero(~unlimited)
    if limited.size:
        lower = np.full((limited.size, n_actuators), -np.inf) if problem.lower is None else problem.lower[limited]
        upper = np.full((limited.size, n_actuators), np.inf) if problem.upper is None else problem.upper[limited]
        torques[limited], bound[limited], settled[limited] = min_peak_limits_d2(
            problem.gamma[limited], problem.wrench[limited], lower, upper
        )
    candidates = settled & np.isfinite(torques).all(axis=1)
    peak = row_max(np.abs(np.where(candidates[:, None], torques, 0.0)))
    with np.errstate(invalid="ignore"):
        certified = peak <= bound * (1.0 + DUALITY_RTOL)
    report = SolverReport.blank(count)
    report.claimed_solved[:] = candidates
    return Attempt(torques=np.where(candidates[:, None], torques, np.nan), report=report, certified=certified)


# --- the prepared call's fast path (one instance per call; see distributors.prepared.call) ---------------------------
# For d = 2 the dual kernels with their certificate (peak ≤ dual bound). Otherwise one daqp model of the LP kept warm
# between calls (a zero Hessian: daqp's proximal LP, 7.5 µs a solve on the dual UR5's path against 76 for HiGHS with a
# warm basis), its answer polished to the vertex of its active set and accepted only where the dual bound of that
# active set's multipliers meets its peak (kernels/baselines/min_peak_lp.py); what that cannot certify goes to one
# HiGHS model kept warm, as distribute's stage solves it. The finite test and a rank certificate stand in for
# distribute's rank SVD; whatever neither certifies returns None, and distribute decides.


def min_peak_fast(
    n_actuators: int, task_dim: int, limits: InstanceLimits, *, dual_d2: bool, rcond: float | None, time_limit: float | None
) -> FastPath:
    """min t s.t. Γᵀτ = w, |τᵢ| ≤ t, lower ≤ τ ≤ upper for one instance (``min-max``'s pipeline, its first stage):
    the d = 2 dual kernels with their certificate where enabled, else the certified warm daqp LP, then the warm HiGHS
    model. The peak is the optimum either way (the minimiser need not be unique: see :class:`MinimumPeak`)."""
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
            return InstanceResult(torques.copy(), Status.OK, residual, relative, violation, "", {"peak": peak, "objective": peak})

        return dual
    settle = peak_settle(n_actuators, task_dim, limits, rcond=rcond, time_limit=time_limit)
    torques, numbers = settle.torques, settle.numbers  # type: ignore[attr-defined]

    def fast(gamma: np.ndarray, wrench: np.ndarray) -> InstanceResult | None:
        if not settle(gamma, wrench):
            return None
        peak = settle.peak[0]  # type: ignore[attr-defined]
        return InstanceResult(torques.copy(), Status.OK, numbers[1], numbers[2], numbers[3], info={"peak": peak, "objective": peak})

    return fast


def peak_settle(
    n_actuators: int, task_dim: int, limits: InstanceLimits, *, rcond: float | None, time_limit: float | None
) -> Callable[[np.ndarray, np.ndarray], bool]:
    """``settle(gamma, wrench)``: the LP of one instance as the prepared call solves it, True where its answer passed
    every check. Unit scale with the rank certificate, the certified warm daqp LP (:func:`_daqp_peak_solver`, on the
    numbers of the batch's warm stage, :func:`warm_lp_attempt`), then the warm HiGHS model for what that cannot
    certify; τ scaled back and checked (:func:`~distributors.kernels.instance.answer_checks`). After a True,
    ``settle.torques`` holds τ, ``settle.numbers`` the checks' numbers and ``settle.peak[0]`` max|τᵢ|."""
    threshold = rank_threshold(n_actuators, task_dim, rcond)
    lower, upper = limits.lower, limits.upper
    solve = _daqp_peak_solver(n_actuators, task_dim, limits)
    highs: list = []  # the warm HiGHS model, made at the first answer daqp's cannot certify
    work, torques, numbers, peaks = np.empty((task_dim, task_dim)), np.empty(n_actuators), np.empty(6), [0.0]
    gamma_example, wrench_example = np.zeros((n_actuators, task_dim)), np.zeros(task_dim)
    scales = direct_entry(kernels.unit_scale_certified, gamma_example, wrench_example, threshold, work)
    checks = direct_entry(kernels.answer_checks, gamma_example, wrench_example, lower, upper, torques, 1.0, torques, numbers)

    def settle(gamma: np.ndarray, wrench: np.ndarray) -> bool:
        gamma_scale, wrench_scale = scales(gamma, wrench, threshold, work)
        if gamma_scale == 0.0:
            return False
        started = time.perf_counter()
        answer, peak = solve(gamma, wrench, gamma_scale, wrench_scale)
        if answer is None:  # not certified (or daqp failed): the warm HiGHS model, as distribute's stage
            if not highs:
                highs.append(_highs_solver(n_actuators, task_dim, limits))
            answer, peak = highs[0](gamma, wrench, gamma_scale, wrench_scale), None
        if answer is None or timed_out(started, time_limit):
            return False
        torque_scale = wrench_scale / gamma_scale
        checks(gamma, wrench, lower, upper, answer, torque_scale, torques, numbers)
        if not (numbers[0] == 1.0 and numbers[2] <= 1e-9 and numbers[4] <= 1e-9):
            return False
        # max|τᵢ| of τ = x·b/a: the scales are powers of two, so the peak at unit scale scales exactly
        peaks[0] = float(np.abs(torques).max()) if peak is None else peak * torque_scale
        return True

    settle.torques, settle.numbers, settle.peak = torques, numbers, peaks  # type: ignore[attr-defined]
    return settle


WARM_LP_STATUS = "solved (a warm daqp LP, its vertex certified by its dual bound)"
"""The solver status of an instance the batch's warm daqp stage settled."""


def warm_lp_stage(*, rcond: float | None, time_limit: float | None) -> Stage:
    """The batch's stage before HiGHS: one warm daqp model of the LP run along the batch in order (each solve starts
    from the last instance's active set), each answer polished and certified by its dual bound and checked as the
    prepared call checks it (:func:`warm_lp_attempt`, in compiled blocks). It applies where every instance has the
    first's limits; an instance it does not certify (an infeasible one, a failed check, a time-out) goes on to HiGHS,
    as it would have without it. The peak is the LP's optimum either way."""

    def attempt(problem: ForceProblem) -> Attempt:
        return warm_lp_attempt(problem, rcond=rcond, time_limit=time_limit)

    return batch_stage(attempt, status_text=WARM_LP_STATUS, applies=shared_limits, judge=as_certified)


LP_BLOCK = 256
"""Instances per compiled block of the warm LP stage (the LP's rows are (d + 2r) × (r + 1) an instance)."""


def warm_lp_attempt(problem: ForceProblem, *, rcond: float | None, time_limit: float | None) -> Attempt:
    """The LP of every instance on one warm daqp model, in blocks of :data:`LP_BLOCK`: the block's unit scales with
    the rank certificate and daqp's data in one compiled call, then a plain loop of daqp's solves, then the polished
    vertices, their dual bounds and the checks of the block in one compiled call
    (:mod:`distributors.kernels.baselines.warm_blocks`). The same numbers as the prepared call's
    (:func:`peak_settle`, without its HiGHS fallback). The instances share the first one's limits; the time limit is
    kept by the block, as in :func:`~distributors.methods.baselines.qp_prepared.warm_model_attempt`."""
    size, n_actuators, task_dim = problem.size, problem.n_actuators, problem.task_dim
    limits = first_limits(problem)
    gamma, wrench = read_only(np.ascontiguousarray(problem.gamma, dtype=np.float64), np.ascontiguousarray(problem.wrench))
    threshold = rank_threshold(n_actuators, task_dim, rcond)
    model = _PeakModel(n_actuators, task_dim)
    torques, peaks, accepted = np.full((size, n_actuators), np.nan), np.full(size, np.nan), np.zeros(size, dtype=bool)
    clock, columns = time.perf_counter, n_actuators + 1
    for start in range(0, size, LP_BLOCK):
        block = slice(start, min(start + LP_BLOCK, size))
        count = block.stop - start
        constraints = np.repeat(model.constraints[None], count, axis=0)
        high, low = np.repeat(model.high[None], count, axis=0), np.repeat(model.low[None], count, axis=0)
        scales = np.empty((count, 2))
        inputs = (gamma[block], wrench[block], limits.lower, limits.upper)
        warm_blocks.block_inputs(*inputs, threshold, constraints, high, low, scales, True)
        answers, solved = np.zeros((count, columns)), np.zeros(count, dtype=bool)
        started = clock()
        for k in np.flatnonzero(scales[:, 0]).tolist():
            answer = model.solve(constraints[k], high[k], low[k])
            if answer is not None:
                answers[k], solved[k] = answer, True
        if time_limit is not None and clock() - started > time_limit:  # the block's solves together (see warm_model_attempt)
            solved[:] = False
        accepted[block] = warm_blocks.peak_block_checks(*inputs, PEAK_RTOL, answers, solved, scales, torques[block], peaks[block])
    report = SolverReport.blank(size)
    report.claimed_solved[:] = accepted
    return Attempt(torques=torques, report=report, certified=accepted)


PEAK_RTOL = 1e-9
"""daqp's answer is accepted where its peak is within this of the dual bound of its polished multipliers (weak
duality: no τ has a smaller peak), as the d = 2 kernels' (:data:`DUALITY_RTOL`)."""


class _PeakModel:
    """One daqp model of the LP (a zero Hessian) kept warm between solves, with the rows ±τᵢ − t and the bounds that
    do not change (``constraints``, ``high``, ``low``: the balance rows and their bounds are each instance's)."""

    def __init__(self, n_actuators: int, task_dim: int) -> None:
        import daqp

        variables = n_actuators + 1
        self.constraints = np.zeros((task_dim + 2 * n_actuators, variables))
        peak_rows = slice(task_dim, task_dim + n_actuators)
        self.constraints[peak_rows, :n_actuators] = np.eye(n_actuators)  # τᵢ − t ≤ 0
        self.constraints[peak_rows, n_actuators] = -1.0
        self.constraints[task_dim + n_actuators :, :n_actuators] = np.eye(n_actuators)  # τᵢ + t ≥ 0
        self.constraints[task_dim + n_actuators :, n_actuators] = 1.0
        count = variables + task_dim + 2 * n_actuators
        self.high, self.low = np.zeros(count), np.zeros(count)
        self.high[n_actuators] = DAQP_INFINITY  # 0 ≤ t
        self.low[variables + task_dim : variables + task_dim + n_actuators] = -DAQP_INFINITY
        self.high[variables + task_dim + n_actuators :] = DAQP_INFINITY
        self.sense = np.zeros(count, dtype=np.intc)
        self.sense[variables : variables + task_dim] = EQUALITY
        self.cost, self.hessian = np.zeros(variables), np.zeros((variables, variables))
        self.cost[n_actuators] = 1.0
        self.model, self.set_up = daqp.Model(), False

    def solve(self, constraints: Array, high: Array, low: Array) -> Array | None:
        """daqp's answer (τ, t) at unit scale, or None where it fails (infeasible limits among the causes); after a
        failure the next solve sets the model up afresh."""
        try:
            if self.set_up:  # the active set of the last solve is kept: a warm start
                self.model.update(A=constraints, bupper=high, blower=low)
            else:
                self.model.setup(self.hessian, self.cost, constraints, high, low, self.sense)
                self.set_up = True
            answer, _, exit_flag, _ = self.model.solve()
        except Exception:  # noqa: BLE001 - the HiGHS model decides
            self.set_up = False
            return None
        if exit_flag <= 0:
            self.set_up = False
            return None
        return answer


def _daqp_peak_solver(n_actuators: int, task_dim: int, limits: InstanceLimits):
    """``solve(gamma, wrench, a, b)``: τ at unit scale and its peak, from one daqp model kept warm between calls (the LP
    with a zero Hessian, :class:`_PeakModel`), polished to its vertex and certified optimal by its dual bound
    (:func:`~distributors.kernels.baselines.min_peak_lp.certify_peak_lp`); (None, 0) where the bound does not meet
    the peak within :data:`PEAK_RTOL`, or daqp fails (infeasible limits among them)."""
    peak_model = _PeakModel(n_actuators, task_dim)
    constraints, high, low, solve_lp = peak_model.constraints, peak_model.high, peak_model.low, peak_model.solve
    torques = np.empty(n_actuators)
    floats, integers = peak_lp_layout(n_actuators, task_dim)
    space, pivots = np.zeros(floats), np.zeros(integers, dtype=np.int64)
    lower, upper = limits.lower, limits.upper
    examples = (np.zeros((n_actuators, task_dim)), np.zeros(task_dim), lower, upper, 1.0, 1.0)
    fill = direct_entry(fill_peak_lp, *examples, constraints, high, low)
    certify = direct_entry(certify_peak_lp, *examples, np.zeros(n_actuators + 1), torques, space, pivots)

    def solve(gamma: np.ndarray, wrench: np.ndarray, gamma_scale: float, wrench_scale: float) -> tuple[np.ndarray | None, float]:
        fill(gamma, wrench, lower, upper, gamma_scale, wrench_scale, constraints, high, low)
        answer = solve_lp(constraints, high, low)
        if answer is None:
            return None, 0.0
        peak, bound = certify(gamma, wrench, lower, upper, gamma_scale, wrench_scale, answer, torques, space, pivots)
        if not peak - bound <= PEAK_RTOL * peak:
            return None, 0.0
        return torques, peak

    return solve


def _highs_solver(n_actuators: int, task_dim: int, limits: InstanceLimits):
    """``solve(gamma, wrench, a, b)``: the LP at unit scale on one HiGHS model kept warm between calls."""
    import highspy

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
