"""The limits QP: min ½τᵀWτ s.t. Γᵀτ = w (eq. 7), lower ≤ τ ≤ upper, through any QP backend.

:class:`QuadraticProgram` (``qp``, ``qp-quadprog``, ``qp-daqp``, ``qp-osqp``,
``qp-clarabel``) reaches every backend that qpsolvers knows; what it needs to
know of each backend is in that backend's record (:mod:`distributors.backends`).
It assembles the solve pipeline (:mod:`distributors.checks.pipeline`): optionally the
closed form for instances without limits, then the backend per instance on
unit-scale data; every answer is re-checked from the problem data, the KKT
conditions included, and an instance without an answer is ``INFEASIBLE``
only when a certificate or a feasibility LP proves it.
:mod:`distributors.methods.baselines.qp_cvxpy` and :mod:`distributors.methods.baselines.batched_qp` solve the same QP.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.backends import Backend, finite_bounds_as_inequalities, require_qpsolvers_backend
from distributors.backends.daqp import EQUALITY
from distributors.backends.quadprog import limit_block
from distributors.checks.pipeline import (
    DEFAULT_TIME_LIMIT,
    Attempt,
    InstanceAnswer,
    Optimality,
    Stage,
    Tolerances,
    batch_stage,
    per_instance_stage,
    proven_infeasible_message,
    solve_in_stages,
    validated_time_limit,
)
from distributors.checks.verification import CERTIFICATE, new_highs, qp_optimality_batch
from distributors.core.capabilities import Guarantees, Performance
from distributors.core.distribution import SolverReport, Status
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.problem import Array, ForceProblem, rank_threshold
from distributors.kernels import instance as kernels
from distributors.methods.baselines.min_norm import MinimumNorm
from distributors.prepared.call import FastPath, InstanceLimits, InstanceResult, instance_limits

EXACT_PARTNERS = {"quadprog": "daqp", "daqp": "quadprog"}
"""The fallback backend of each exact dense active-set backend (``fallback='auto'``)."""

CLOSED_FORM_STATUS = "closed form (no limits)"
"""The solver status of an instance that the closed form settled."""


def diagonal_weights(weights: Sequence[float] | None, n_actuators: int) -> Array:
    """The diagonal of W for r = ``n_actuators`` (ones by default); a ValueError when the count is wrong."""
    if weights is None:
        return np.ones(n_actuators)
    if len(weights) != n_actuators:
        raise ValueError(f"weights has {len(weights)} entries for r = {n_actuators} actuators")
    return np.asarray(weights, dtype=np.float64)


def validated_weights(weights: Sequence[float] | None) -> tuple[float, ...] | None:
    """``weights`` as a tuple of finite positive floats (or None), else a ValueError that names them."""
    if weights is None:
        return None
    values = tuple(float(x) for x in weights)
    if not all(np.isfinite(x) and x > 0 for x in values):
        raise ValueError(f"weights must be finite and positive; got {values!r}")
    return values


def kkt_check(diagonal: Array) -> Optimality:
    """The KKT re-check of the QP with W = diag(``diagonal``) (:func:`~distributors.checks.verification.qp_optimality_batch`)."""

    def check(gamma: Array, torques: Array, lower: Array | None, upper: Array | None) -> npt.NDArray[np.object_]:
        return qp_optimality_batch(gamma, torques, diagonal, lower, upper)

    return check


def unlimited_instances(problem: ForceProblem) -> npt.NDArray[np.bool_]:
    """Per instance, whether it has no finite limit at all."""
    unlimited = np.ones(problem.size, dtype=bool)
    if problem.lower is not None:
        unlimited &= np.isneginf(problem.lower).all(axis=1)
    if problem.upper is not None:
        unlimited &= np.isposinf(problem.upper).all(axis=1)
    return unlimited


def _status_text(extras: dict[str, Any]) -> str:
    for key in ("status", "info"):
        value = extras.get(key)
        if value is not None:
            return str(getattr(value, "status", value))
    return "no status reported"


def qpsolvers_instance_solver(solver: str, weights: Array, settings: dict[str, Any]):
    """``solve(gamma, wrench, lower, upper)`` for one instance through ``qpsolvers.solve_problem``."""
    import qpsolvers

    n_actuators = weights.size
    cost = np.diag(weights)
    linear = np.zeros(n_actuators)

    def solve_instance(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None) -> InstanceAnswer:
        inequality, bound = finite_bounds_as_inequalities(lower, upper, n_actuators)
        qp = qpsolvers.Problem(cost, linear, G=inequality, h=bound, A=gamma.T.copy(), b=wrench.copy())
        solution = qpsolvers.solve_problem(qp, solver=solver, **settings)
        extras = solution.extras or {}
        info = extras.get("info")
        iterations = getattr(info, "iter", extras.get("iterations", -1))
        text = "solved" if solution.found else f"not solved ({_status_text(extras)})"
        return (solution.x if solution.found else None), text, {"iterations": iterations}

    return solve_instance


def closed_form_stage(weights: Sequence[float] | None, rcond: float | None, equilibrium_rtol: float) -> Stage:
    """The QP's closed form τ = W⁻¹Γ(ΓᵀW⁻¹Γ)⁻¹w for the instances without any finite limit (the ``min-norm`` distributor).

    It is the exact minimiser there (the KKT conditions Wτ = Γλ, Γᵀτ = w hold
    by construction); what it cannot balance (a Γ nearly singular in
    floating point) goes on to the next stage.
    """
    min_norm = MinimumNorm(weights, rcond=rcond)

    def attempt(problem: ForceProblem) -> Attempt:
        closed = min_norm.distribute(problem.gamma, problem.wrench)
        report = SolverReport.blank(problem.size)
        report.claimed_solved[:] = (closed.status == Status.OK) & (closed.relative_residual <= equilibrium_rtol)
        return Attempt(torques=closed.torques, report=report)

    return batch_stage(attempt, status_text=CLOSED_FORM_STATUS, applies=unlimited_instances)


def backend_stage(
    record: Backend,
    weights: Array,
    *,
    solver_options: dict[str, Any],
    time_limit: float | None,
    direct: bool,
) -> Stage:
    """The stage that calls ``record``'s backend once per instance: directly where it has a direct path, else through qpsolvers."""
    optimality = kkt_check(weights)
    settings = {**record.settings, **solver_options}
    if time_limit is not None and record.time_limit_key is not None:
        settings.setdefault(record.time_limit_key, time_limit)
    if direct and record.direct is not None and not solver_options:
        stage = per_instance_stage(prepare=record.direct(weights, settings), time_limit=time_limit, optimality=optimality)
    else:
        stage = per_instance_stage(
            qpsolvers_instance_solver(record.name, weights, settings), time_limit=time_limit, optimality=optimality
        )
    return replace(stage, certify_first=record.certify_first)


WARM_STATUS = "solved (a warm daqp model, KKT checked)"
"""The backend's text of an instance the warm-model stage settled."""


def warm_model_stage(
    weights: Array, *, rcond: float | None, equilibrium_rtol: float, limit_atol: float, time_limit: float | None
) -> Stage:
    """The batch's first stage for the exact active-set QP backends: one warm ``daqp.Model`` run along the batch in
    order (each solve starts from the last instance's active set), through the prepared call's fast path
    (:func:`qp_fast`: the same unit scale and rank certificate, τ scaled back, and every check of the pipeline, its
    KKT conditions from daqp's own multipliers, compiled). It applies where every instance has the first's limits;
    an instance it does not settle (an infeasible one, a failed check, a time-out) goes on to the backend's stage,
    as it would have without it. τ is the QP's unique minimiser either way."""

    def applies(problem: ForceProblem) -> npt.NDArray[np.bool_]:
        shared = all(bound is None or (bound == bound[:1]).all() for bound in (problem.lower, problem.upper))
        return np.full(problem.size, shared)

    def attempt(problem: ForceProblem) -> Attempt:
        size, n_actuators, task_dim = problem.gamma.shape
        first = (None if bound is None else bound[0] for bound in (problem.lower, problem.upper))
        limits = instance_limits(n_actuators, task_dim, *first)
        fast = qp_fast(
            "daqp", diagonal_weights(weights, n_actuators), task_dim, limits, rcond=rcond, equilibrium_rtol=equilibrium_rtol,
            limit_atol=limit_atol, time_limit=time_limit,
        )  # fmt: skip
        torques, report = np.full((size, n_actuators), np.nan), SolverReport.blank(size)
        accepted = np.zeros(size, dtype=bool)
        started = time.perf_counter()
        gamma, wrench = np.ascontiguousarray(problem.gamma), np.ascontiguousarray(problem.wrench)
        settle, answer = fast.settle, fast.torques
        for k in range(size):
            if settle(gamma[k], wrench[k]):
                torques[k], accepted[k] = answer, True
        report.claimed_solved[:] = accepted
        report.solver_status[accepted] = WARM_STATUS
        report.iterations[accepted] = 0
        report.wall_time[:] = (time.perf_counter() - started) / max(size, 1)
        return Attempt(torques=torques, report=report, certified=accepted)

    return Stage(attempt=attempt, applies=applies, judge=lambda problem, torques, attempt: attempt.certified)


class QuadraticProgram(Distributor):
    """min ½τᵀWτ s.t. Γᵀτ = w (eq. 7), lower ≤ τ ≤ upper: quadprog, daqp, osqp and clarabel called directly, any
    other backend through qpsolvers.

    Solved instance by instance. With no active limits the answer is the
    minimum-norm solution. Limits are honoured; an instance whose limits
    cannot balance w is ``INFEASIBLE``.

    Parameters
    ----------
    solver : str
        Any backend of ``qpsolvers.available_solvers`` (quadprog, daqp, osqp,
        clarabel, proxqp, piqp, highs, ...). quadprog and daqp are exact
        dense active-set methods; the others are held to the tolerance and
        use the settings of their record in :mod:`distributors.backends`.
    weights : sequence of float, optional
        Positive diagonal of W. Default: all ones.
    solver_options : dict, optional
        Extra keyword arguments for the backend; they override the defaults.
    time_limit : float, optional
        Seconds per instance before it is stopped as ``FAILED`` ("timeout");
        None for no limit.
    direct : bool
        For quadprog, daqp, osqp and clarabel (without ``solver_options``):
        call ``quadprog.solve_qp``, ``daqp.solve``, ``osqp.OSQP`` or
        ``clarabel.DefaultSolver`` itself rather than through qpsolvers, which
        is several times faster on these small problems for the first two (the
        limits go to daqp as its simple bounds), 1.2–1.5 times for OSQP (its
        own iterations dominate) and about 2 times for Clarabel; the last two
        get qpsolvers' very matrices, so their answers are the same bit for
        bit. ``direct=False`` keeps the qpsolvers path.
    fallback : str or None
        A second backend for the instances the first leaves unsolved, tried
        before an instance is called ``FAILED`` or ``INFEASIBLE``: 'auto'
        (default) pairs the exact active-set methods, quadprog with daqp and
        daqp with quadprog (quadprog refuses some instances that are feasible
        only on the boundary of the limits), and none for the others; or a
        backend name, or None.
    unlimited : {'solver', 'closed-form'}
        What solves an instance without any finite limit: the backend, like
        every other instance ('solver', default), or the QP's closed form
        τ = W⁻¹Γ(ΓᵀW⁻¹Γ)⁻¹w, which is its exact minimiser, batched
        ('closed-form', the ``min-norm`` distributor with the same weights;
        registered as ``qp``).
    prepared : {'fastest', 'own'}
        What a prepared call (:meth:`prepare`) solves with: for the exact
        active-set backends (quadprog, daqp), one warm ``daqp.Model`` whatever
        the backend ('fastest', default: the fastest raw solver of these
        problems here, 3–4× quadprog's time), its answer accepted only where
        its KKT conditions hold, so that τ is the QP's unique minimiser as the
        backend would give it; or the method's own backend ('own', as the
        ``qp-<backend>`` registrations do, so that each measures its own).
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).

    Notes
    -----
    ``Distribution.solver`` holds per instance the backend's own status text,
    whether it claimed a solution, iterations (where reported, else -1) and
    the wall time (s).
    """

    def __init__(
        self,
        solver: str = "quadprog",
        *,
        weights: Sequence[float] | None = None,
        solver_options: dict[str, Any] | None = None,
        time_limit: float | None = DEFAULT_TIME_LIMIT,
        direct: bool = True,
        fallback: str | None = "auto",
        unlimited: str = "solver",
        prepared: str = "fastest",
        rcond: float | None = None,
    ) -> None:
        record = require_qpsolvers_backend(solver)
        if prepared not in ("fastest", "own"):
            raise ValueError(f"prepared must be 'fastest' or 'own'; got {prepared!r}")
        self.prepared = prepared
        if record.name == "highs":  # HiGHS prints a banner on its first construction in a process: spend it silently
            new_highs()
        if fallback == "auto":
            fallback = EXACT_PARTNERS.get(solver)
        self._fallback = None if fallback is None else require_qpsolvers_backend(fallback)
        if unlimited not in ("solver", "closed-form"):
            raise ValueError(f"unlimited must be 'solver' or 'closed-form'; got {unlimited!r}")
        super().__init__(rcond=rcond)
        self.unlimited = unlimited
        self.solver = solver
        self.weights = validated_weights(weights)
        self.solver_options = dict(solver_options or {})
        self.time_limit = validated_time_limit(time_limit)
        self.direct = bool(direct)
        self.fallback = fallback
        self._record = record

    @property
    def capabilities(self) -> Capabilities:  # type: ignore[override]
        """Limits honoured; equilibrium to the backend's tolerance; the backend's cost class."""
        return Capabilities(
            guarantees=Guarantees(
                honours_limits=True,
                # min ½‖τ‖² within the limits: no τ that balances w within them has a smaller 2-norm
                lower_bound_of="norm2" if self.weights is None or len(set(self.weights)) == 1 else None,
                solves_rank_deficient=True,
                balances_wrench=True,
                deterministic=True,
                unique_solution=True,
                complete=True,
            ),
            tolerances=Tolerances(equilibrium_rtol=self._record.rtol, limit_atol=1e-8),
            performance=Performance(cost=self._record.cost),  # a direct path (osqp's) makes a slow backend faster, not fast
            family="baseline",
        )

    def stages(self, n_actuators: int) -> list[Stage]:
        """The pipeline of this QP for r = ``n_actuators``: the closed form where asked, then the backend."""
        weights = diagonal_weights(self.weights, n_actuators)
        stages = []
        if self.unlimited == "closed-form":
            stages.append(closed_form_stage(self.weights, self.rcond, self.capabilities.equilibrium_rtol))
        if self.prepared_backend == "daqp":  # qp-daqp's own backend, or qp's fastest (quadprog's answers, by KKT)
            capabilities = self.capabilities
            stages.append(
                warm_model_stage(
                    weights,
                    rcond=self.rcond,
                    equilibrium_rtol=capabilities.equilibrium_rtol,
                    limit_atol=capabilities.limit_atol,
                    time_limit=self.time_limit,
                )  # fmt: skip
            )
        stages.append(
            backend_stage(self._record, weights, solver_options=self.solver_options, time_limit=self.time_limit, direct=self.direct)
        )
        if self._fallback is not None:
            fallback = backend_stage(self._fallback, weights, solver_options={}, time_limit=self.time_limit, direct=True)
            stages.append(replace(fallback, after_certificates=True))
        return stages

    @property
    def prepared_backend(self) -> str | None:
        """The backend of the prepared call's fast path (see ``prepared``), or None where it has none (a backend
        called through qpsolvers, or with options of its own)."""
        if self._record.name not in ("daqp", "quadprog") or not self.direct or self.solver_options:
            return None
        return "daqp" if self.prepared == "fastest" else self._record.name

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: Any):
        """One instance per call (:meth:`prepare`): daqp (or quadprog) called directly on buffers kept between calls.

        Without any finite limit and ``unlimited='closed-form'``, the closed form of ``min-norm`` (its d = 2 kernel).
        """
        if self.unlimited == "closed-form" and not limits.any_finite:
            return MinimumNorm(self.weights, rcond=self.rcond)._instance_fast(n_actuators, task_dim, limits)
        backend = self.prepared_backend
        if backend is None:
            return None
        capabilities = self.capabilities
        return qp_fast(
            backend,
            diagonal_weights(self.weights, n_actuators),
            task_dim,
            limits,
            rcond=self.rcond,
            equilibrium_rtol=capabilities.equilibrium_rtol,
            limit_atol=capabilities.limit_atol,
            time_limit=self.time_limit,
        )

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        capabilities = self.capabilities
        tolerances = Tolerances(capabilities.equilibrium_rtol, capabilities.limit_atol)
        return solve_in_stages(problem, self.stages(problem.n_actuators), tolerances)[0]


# --- the prepared call's fast path (one instance per call; see distributors.prepared.call) ---------------------------
# It does what the solve pipeline does for an instance its first stage settles, in the same order and on the same
# numbers, with the data written into buffers kept between calls: unit scaling by powers of two (with the rank
# certificate), the backend call, τ scaled back, then the equilibrium, limit and KKT checks. daqp runs as one
# daqp.Model kept between calls and updated in place, so each solve starts from the last call's active set (a warm
# start along a path); quadprog has no warm start. Whatever it cannot certify returns None, and distribute decides.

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
    passes, clock, data, index, torques, numbers = (
        kernels.qp_answer_passes,
        time.perf_counter,
        space.data,
        space.index,
        space.torques,
        space.numbers,
    )
    no_limit = time_limit is None

    certify = BoxCertificate(space, task_dim) if backend == "daqp" else None

    def fast(gamma: np.ndarray, wrench: np.ndarray) -> InstanceResult | None:
        started = clock()
        answer, multipliers = scale_and_solve(gamma, wrench)
        if answer is None and certify is not None and multipliers is INFEASIBLE_FLAG:
            return certify.infeasible()  # daqp said infeasible: proven here from the data, or None (distribute decides)
        if answer is None or not (no_limit or clock() - started <= time_limit):
            return None
        if not passes(gamma, wrench, answer, multipliers, data, index):
            return None
        _, residual, relative, violation, _, _ = numbers.tolist()
        return InstanceResult(torques.copy(), Status.OK, residual, relative, violation)

    def settle(gamma: np.ndarray, wrench: np.ndarray) -> bool:
        """``fast`` without its answer's record: True where τ (in ``fast.torques``) passed every check; an instance
        daqp calls infeasible is not certified here (False)."""
        started = clock()
        answer, multipliers = scale_and_solve(gamma, wrench)
        if answer is None or not (no_limit or clock() - started <= time_limit):
            return False
        return bool(passes(gamma, wrench, answer, multipliers, data, index))

    fast.settle, fast.torques = settle, torques  # type: ignore[attr-defined]  # the batch stage's loop
    return fast


def _daqp_solver(weights: np.ndarray, task_dim: int, space: QPWorkspace):
    """``solve(gamma, wrench)``: daqp's answer at unit scale and its multipliers, or (None, ·).

    One ``daqp.Model``, set up on the first call and updated in place after
    (A, the bounds), keeps the last call's active set: a warm start. After a
    failed solve the next call sets it up afresh.
    """
    import daqp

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
        if exit_flag == DAQP_INFEASIBLE:  # the model stays warm: a later answer from it is checked like every answer
            return None, INFEASIBLE_FLAG
        if exit_flag <= 0:
            state["set up"] = False  # the next call starts afresh
            return None, none
        return solution, (info.get("lam", none) if isinstance(info, dict) else none)

    return solve


DAQP_INFEASIBLE = -1
"""daqp's exit flag of an infeasible problem."""

INFEASIBLE_FLAG = np.zeros(0)
"""What the daqp solve of the fast path returns as its multipliers when daqp said infeasible (compared by identity)."""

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
        self.empty = np.zeros((0, space.transposed.shape[1]))
        self.sense = np.zeros(space.transposed.shape[1], dtype=np.intc)
        self.set_up = False

    def infeasible(self) -> InstanceResult | None:
        """The INFEASIBLE answer, or None where no certificate checks: first y = w (the load too large along
        itself, no solve), then y of the bounded least squares."""
        transposed = self.space.transposed  # (Γ/a)ᵀ, (d, r)
        n_actuators = transposed.shape[1]
        high, low = self.space.high[:n_actuators], self.space.low[:n_actuators]
        wrench = self.space.high[n_actuators:]  # w/b
        if not (
            self.proves(wrench, transposed, wrench, high, low) or self.proves(self.least_squares(), transposed, wrench, high, low)
        ):
            return None
        nan = float("nan")
        return InstanceResult(np.full(n_actuators, nan), Status.INFEASIBLE, nan, nan, nan, DAQP_INFEASIBLE_MESSAGE)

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

    def proves(self, direction: Array | None, transposed: Array, wrench: Array, high: Array, low: Array) -> bool:
        """Whether y = ``direction`` proves the box cannot balance w
        (:func:`~distributors.kernels.instance.box_certificate_holds`)."""
        if direction is None:
            return False
        return kernels.box_certificate_holds(transposed, direction, wrench, high, low, kernels.DAQP_INFINITY, self.MARGIN)


def _quadprog_solver(weights: np.ndarray, task_dim: int, space: QPWorkspace):
    """``solve(gamma, wrench)``: quadprog's answer at unit scale and its multipliers, or (None, ·) (no warm start)."""
    import quadprog

    n_actuators = weights.size
    block = limit_block(n_actuators, space.lower_finite, space.upper_finite)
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
