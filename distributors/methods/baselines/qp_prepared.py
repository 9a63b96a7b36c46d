"""The limits QP one instance at a time on buffers kept between calls: the prepared call's fast path, and the batch's
first stage, which runs the same fast path along a batch on one warm daqp model.

Each does what the solve pipeline (:mod:`distributors.checks.pipeline`) does for an instance its first stage settles, in
the same order and on the same numbers: unit scaling by powers of two (with the rank certificate), the backend call, τ
scaled back, then the equilibrium, limit and KKT checks, compiled (:mod:`distributors.kernels.instance`). daqp runs as
one ``daqp.Model`` kept between calls and updated in place, so that each solve starts from the last call's active set
(a warm start along a path); quadprog has no warm start. Whatever it cannot certify returns None, and ``distribute``
(or the batch's next stage) decides.
"""

from __future__ import annotations

import time

import numpy as np

from distributors.backends.daqp import EQUALITY
from distributors.backends.quadprog import limit_block
from distributors.checks.pipeline import (
    Attempt,
    Stage,
    as_certified,
    batch_stage,
    proven_infeasible_message,
    shared_limits,
)
from distributors.checks.verification import CERTIFICATE, FACET_PROOF_MAX_NORMALS
from distributors.core.distribution import SolverReport, Status
from distributors.core.problem import Array, ForceProblem, rank_threshold
from distributors.geometry.zonotope import instance_outside_test
from distributors.kernels import instance as kernels
from distributors.kernels.baselines import warm_blocks
from distributors.kernels.warmup import direct_entry, read_only
from distributors.prepared.call import FastPath, InstanceLimits, InstanceResult, first_limits

KKT_RTOL = 1e-6
"""The KKT tolerance of :func:`~distributors.checks.verification.qp_optimality_batch`, the pipeline's optimality check."""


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
    gamma_example, wrench_example, vector = np.zeros((n_actuators, task_dim)), np.zeros(task_dim), np.zeros(n_actuators)
    # Γ and w reach the kernels only as C-contiguous float64 arrays of these shapes, so their entry points take them
    passes = direct_entry(kernels.qp_answer_passes, gamma_example, wrench_example, vector, vector, space.data, space.index)
    clock, data, index, torques, numbers = (
        time.perf_counter,
        space.data,
        space.index,
        space.torques,
        space.numbers,
    )
    no_limit = time_limit is None

    certify = BoxCertificate(space, task_dim) if backend == "daqp" else None

    def settle(gamma: np.ndarray, wrench: np.ndarray) -> bool | None:
        """The solve and its checks without the answer's record: True where τ (in ``fast.torques``) passed every check,
        None where daqp said infeasible, False otherwise."""
        started = clock()
        answer, multipliers = scale_and_solve(gamma, wrench)
        if answer is None:
            return None if multipliers is INFEASIBLE_FLAG else False
        if not (no_limit or clock() - started <= time_limit):
            return False
        return bool(passes(gamma, wrench, answer, multipliers, data, index))

    def fast(gamma: np.ndarray, wrench: np.ndarray) -> InstanceResult | None:
        passed = settle(gamma, wrench)
        if passed is None:  # daqp said infeasible: proven here from the data, or None (distribute decides)
            return None if certify is None else certify.infeasible()
        if not passed:
            return None
        _, residual, relative, violation, _, _ = numbers.tolist()
        return InstanceResult(torques.copy(), Status.OK, residual, relative, violation)

    fast.settle = settle  # type: ignore[attr-defined]  # a solve without the record (the cable methods' witness)
    return fast


def _daqp_solver(weights: np.ndarray, task_dim: int, space: QPWorkspace):
    """``solve(gamma, wrench)``: daqp's answer at unit scale and its multipliers, or (None, ·), on one warm
    :class:`QPModel` fed from the workspace's buffers."""
    model = QPModel(weights, task_dim)
    data, transposed, high, low, solve_qp = space.data, space.transposed, space.high, space.low, model.solve
    inputs = direct_entry(kernels.daqp_inputs, np.zeros((weights.size, task_dim)), np.zeros(task_dim), data)

    def solve(gamma: np.ndarray, wrench: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        if inputs(gamma, wrench, data) == 0.0:
            return None, NO_MULTIPLIERS
        return solve_qp(transposed, high, low)

    return solve


class QPModel:
    """One ``daqp.Model`` of the limits QP (H = W, r simple bounds, d equalities), set up on the first solve and updated
    in place after (A, the bounds), so that each solve starts from the last one's active set: a warm start. The
    prepared call feeds it from its workspace, the batch's warm stage from its blocks."""

    def __init__(self, weights: np.ndarray, task_dim: int) -> None:
        import daqp

        n_actuators = weights.size
        self.cost, self.linear = np.diag(weights), np.zeros(n_actuators)
        self.sense = np.zeros(n_actuators + task_dim, dtype=np.intc)
        self.sense[n_actuators:] = EQUALITY
        self.model, self.set_up = daqp.Model(), False

    def solve(self, transposed: Array, high: Array, low: Array) -> tuple[np.ndarray | None, np.ndarray]:
        """(x, λ) at unit scale; (None, :data:`INFEASIBLE_FLAG`) where daqp says infeasible (the model stays warm: a
        later answer from it is checked like every answer); (None, :data:`NO_MULTIPLIERS`) where it fails, after
        which the next solve sets the model up afresh (the caller's next stage keeps the backend's error)."""
        try:
            if self.set_up:
                self.model.update(A=transposed, bupper=high, blower=low)
            else:
                self.model.setup(self.cost, self.linear, transposed, high, low, self.sense)
                self.set_up = True
            solution, _, exit_flag, info = self.model.solve()
            if exit_flag > 0:
                return solution, info["lam"]
        except Exception:  # noqa: BLE001 - distribute decides, and keeps the backend's error as the message
            self.set_up = False
            return None, NO_MULTIPLIERS
        if exit_flag == DAQP_INFEASIBLE:
            return None, INFEASIBLE_FLAG
        self.set_up = False
        return None, NO_MULTIPLIERS


DAQP_INFEASIBLE = -1
"""daqp's exit flag of an infeasible problem."""

INFEASIBLE_FLAG = np.zeros(0)
"""What the daqp solve of the fast path returns as its multipliers when daqp said infeasible (compared by identity)."""

NO_MULTIPLIERS = np.zeros(0)
"""What it returns as its multipliers where there is no answer for another reason."""

DAQP_INFEASIBLE_MESSAGE = proven_infeasible_message(CERTIFICATE, "not solved (daqp exit flag -1: infeasible)")
"""The message of an instance the fast path proves infeasible: that of ``distribute`` with the daqp backend."""


class BoxCertificate:
    """A Farkas certificate that the limits cannot balance w, from one more warm daqp solve: y = w − Γᵀτ* at the
    torques τ* within the limits that come closest to balancing w (a bounded least squares, min ½‖Γᵀτ − w‖² +
    ½ε‖τ‖² s.t. l ≤ τ ≤ u), checked from the data: wᵀy > max over the box of (Γy)ᵀτ = Σᵢ max(lᵢ(Γy)ᵢ, uᵢ(Γy)ᵢ)
    proves that no τ in the box has Γᵀτ = w (it would give wᵀy = (Γy)ᵀτ). At the exact least-squares optimum
    (ε = 0) the gap is ‖y‖², which is positive exactly when the instance is infeasible; ε keeps daqp's Hessian
    positive definite and only weakens the certificate, which is checked either way.

    It works at the prepared call's unit scale (Γ/a, w/b, limits·a/b; each row a positive multiple of the original,
    so a certificate there is one of the instance).
    """

    REGULARISATION = 1e-6
    """ε relative to trace(ΓΓᵀ)/r at unit scale: large enough that daqp meets a well-conditioned Hessian (fewer
    iterations than at 1e-9), small enough that the gap ‖y‖² − O(ε) stays positive (it is checked either way)."""

    MARGIN = 1e-9
    """The gap must exceed this times the sizes of its two sides (rounding in the sums is far below it)."""

    def __init__(self, space: QPWorkspace, task_dim: int) -> None:
        import daqp

        self.space, self.task_dim = space, task_dim
        self.model = daqp.Model()
        n_actuators = space.transposed.shape[1]
        self.empty = np.zeros((0, n_actuators))
        self.sense = np.zeros(n_actuators, dtype=np.intc)
        self.set_up = False
        self.holds = None
        boxed = bool(space.lower_finite.all() and space.upper_finite.all())  # the zonotope's facets need a finite box
        self.outside = instance_outside_test(n_actuators, task_dim, FACET_PROOF_MAX_NORMALS) if boxed else None
        # views of the workspace, made once: (Γ/a)ᵀ (d, r), Γ/a, w/b and the limits at unit scale
        self.transposed, self.scaled = space.transposed, space.transposed.T
        self.wrench, self.high, self.low = space.high[n_actuators:], space.high[:n_actuators], space.low[:n_actuators]
        self.nans = np.full(n_actuators, np.nan)

    def infeasible(self) -> InstanceResult | None:
        """The INFEASIBLE answer, or None where no certificate checks: first y = w (the load too large along
        itself, no solve), then a facet normal of the zonotope of the box (the pipeline's own certificate,
        :func:`~distributors.checks.verification.certified_infeasible`, compiled; where the box is finite and has at
        most :data:`~distributors.checks.verification.FACET_PROOF_MAX_NORMALS` of them), then y of the bounded least
        squares."""
        transposed, wrench, high, low = self.transposed, self.wrench, self.high, self.low
        if not (
            self.proves(wrench, transposed, wrench, high, low)
            or self.facet_proves(transposed, wrench, high, low)
            or self.proves(self.least_squares(), transposed, wrench, high, low)
        ):
            return None
        nan = float("nan")
        return InstanceResult(self.nans.copy(), Status.INFEASIBLE, nan, nan, nan, DAQP_INFEASIBLE_MESSAGE)

    def least_squares(self) -> Array | None:
        """y = w − Γᵀτ* of the bounded least squares at unit scale (None where daqp does not solve it)."""
        transposed = self.space.transposed
        n_actuators = transposed.shape[1]
        high, low, wrench = self.space.high[:n_actuators], self.space.low[:n_actuators], self.space.high[n_actuators:]
        hessian = transposed.T @ transposed
        hessian[np.diag_indices(n_actuators)] += self.REGULARISATION * max(np.trace(hessian) / n_actuators, 1e-300)
        try:
            if self.set_up:  # a warm model: its set-up costs three solves
                self.model.update(H=hessian, f=-(transposed.T @ wrench), bupper=high.copy(), blower=low.copy())
            else:
                self.model.setup(hessian, -(transposed.T @ wrench), self.empty, high.copy(), low.copy(), self.sense)
                self.set_up = True
            solution, _, exit_flag, _ = self.model.solve()
        except Exception:  # noqa: BLE001 - no certificate: distribute decides
            self.set_up = False
            return None
        if exit_flag <= 0:
            self.set_up = False
        return wrench - transposed @ np.asarray(solution) if exit_flag > 0 else None

    def facet_proves(self, transposed: Array, wrench: Array, high: Array, low: Array) -> bool:
        """Whether a facet normal of the zonotope {Γᵀτ : l ≤ τ ≤ u} separates w (a Farkas certificate of its own)."""
        scaled = self.scaled if transposed is self.transposed else transposed.T  # the workspace's view, made once
        return self.outside is not None and self.outside(scaled, wrench, low, high)

    def proves(self, direction: Array | None, transposed: Array, wrench: Array, high: Array, low: Array) -> bool:
        """Whether y = ``direction`` proves the box cannot balance w
        (:func:`~distributors.kernels.instance.box_certificate_holds`)."""
        if direction is None:
            return False
        if self.holds is None:  # its entry point: the buffers' types, and daqp's float64 answers, never change
            self.holds = direct_entry(kernels.box_certificate_holds, transposed, direction, wrench, high, low, 1.0, 1.0)
        return self.holds(transposed, direction, wrench, high, low, kernels.DAQP_INFINITY, self.MARGIN)


def _quadprog_solver(weights: np.ndarray, task_dim: int, space: QPWorkspace):
    """``solve(gamma, wrench)``: quadprog's answer at unit scale and its multipliers, or (None, ·) (no warm start)."""
    import quadprog

    n_actuators = weights.size
    block = limit_block(n_actuators, space.lower_finite, space.upper_finite)
    constraints = np.empty((n_actuators, task_dim + block.shape[1]))
    constraints[:, task_dim:] = block
    rhs = np.empty(task_dim + block.shape[1])
    cost, linear = np.diag(weights), np.zeros(n_actuators)
    backend, data, index = quadprog.solve_qp, space.data, space.index
    inputs = direct_entry(
        kernels.quadprog_inputs, np.zeros((n_actuators, task_dim)), np.zeros(task_dim), data, index, constraints, rhs
    )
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


WARM_STATUS = "solved (a warm daqp model, KKT checked)"
"""The backend's text of an instance the warm-model stage settled."""

BLOCK = 512
"""Instances per compiled block of the warm-model stage (its data made before the block's solves, its answers checked
after them): large enough that the two compiled calls cost nothing per instance, small enough that the block's
data stay in cache."""


def warm_model_stage(
    weights: Array, *, rcond: float | None, equilibrium_rtol: float, limit_atol: float, time_limit: float | None
) -> Stage:
    """The batch's first stage for the exact active-set QP backends: one warm ``daqp.Model`` run along the batch in
    order (each solve starts from the last instance's active set), on the prepared call's numbers
    (:func:`warm_model_attempt`). It applies where every instance has the first's limits; an instance it does not
    settle (an infeasible one, a failed check, a time-out) goes on to the backend's stage, as it would have without
    it. τ is the QP's unique minimiser either way."""

    def attempt(problem: ForceProblem) -> Attempt:
        return warm_model_attempt(
            problem, weights, rcond=rcond, equilibrium_rtol=equilibrium_rtol, limit_atol=limit_atol, time_limit=time_limit
        )

    return batch_stage(attempt, status_text=WARM_STATUS, applies=shared_limits, judge=as_certified)


def warm_model_attempt(
    problem: ForceProblem,
    weights: Array,
    *,
    rcond: float | None,
    equilibrium_rtol: float,
    limit_atol: float,
    time_limit: float | None,
) -> Attempt:
    """The limits QP of every instance on one warm daqp model, in blocks of :data:`BLOCK`: the block's unit scales
    with the rank certificate and daqp's data in one compiled call, then a plain loop of daqp's solves, then every
    check of the pipeline on the block's answers in one compiled call (the equilibrium, the limits, the KKT conditions
    from daqp's multipliers: :mod:`distributors.kernels.baselines.warm_blocks`). The same numbers as the prepared
    call's fast path (:func:`qp_fast`), with two compiled calls a block rather than two an instance. The instances
    share the first one's limits (the stage's ``applies``). The time limit is kept by the block: where its solves
    together ran past it, none of them can have run past it alone, and the whole block goes on to the next stage."""
    size, n_actuators, task_dim = problem.size, problem.n_actuators, problem.task_dim
    limits = first_limits(problem)
    gamma, wrench = read_only(np.ascontiguousarray(problem.gamma, dtype=np.float64), np.ascontiguousarray(problem.wrench))
    threshold = rank_threshold(n_actuators, task_dim, rcond)
    lower_index, upper_index = np.flatnonzero(np.isfinite(limits.lower)), np.flatnonzero(np.isfinite(limits.upper))
    tolerances = np.array([equilibrium_rtol, limit_atol, KKT_RTOL])
    torques, accepted = np.full((size, n_actuators), np.nan), np.zeros(size, dtype=bool)
    model, clock, rows = QPModel(weights, task_dim), time.perf_counter, n_actuators + task_dim
    for start in range(0, size, BLOCK):
        block = slice(start, min(start + BLOCK, size))
        count = block.stop - start
        transposed, high, low = np.empty((count, task_dim, n_actuators)), np.empty((count, rows)), np.empty((count, rows))
        scales = np.empty((count, 2))
        inputs = (gamma[block], wrench[block], limits.lower, limits.upper)
        warm_blocks.block_inputs(*inputs, threshold, transposed, high, low, scales, False)
        answers, multipliers, solved = np.zeros((count, n_actuators)), np.zeros((count, rows)), np.zeros(count, dtype=bool)
        started = clock()
        for k in np.flatnonzero(scales[:, 0]).tolist():
            solution, lam = model.solve(transposed[k], high[k], low[k])
            if solution is not None:
                # copied at once: daqp's arrays kept alive would cost more than the copies (fresh memory, collections)
                answers[k], multipliers[k], solved[k] = solution, lam, True
        if time_limit is not None and clock() - started > time_limit:  # timed by the block: none of its solves did more
            solved[:] = False  # the block goes on to the next stage, whose solves are timed one by one
        accepted[block] = warm_blocks.qp_block_checks(
            *inputs, weights, lower_index, upper_index, tolerances,
            answers, multipliers, solved, scales, torques[block],
        )  # fmt: skip
    report = SolverReport.blank(size)
    report.claimed_solved[:] = accepted
    return Attempt(torques=torques, report=report, certified=accepted)
