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

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.backends import Backend, finite_bounds_as_inequalities, require_qpsolvers_backend
from distributors.checks.pipeline import (
    DEFAULT_TIME_LIMIT,
    Attempt,
    InstanceAnswer,
    Optimality,
    Stage,
    Tolerances,
    batch_stage,
    per_instance_stage,
    solve_in_stages,
    validated_time_limit,
)
from distributors.checks.verification import new_highs, qp_optimality_batch
from distributors.core.capabilities import Guarantees, Performance
from distributors.core.distribution import SolverReport, Status
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.problem import Array, ForceProblem
from distributors.methods.baselines.min_norm import MinimumNorm
from distributors.methods.baselines.qp_prepared import qp_fast, warm_model_stage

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
