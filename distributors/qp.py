"""Quadratic-programming baselines: min ½τᵀWτ s.t. Γᵀτ = w, lower ≤ τ ≤ upper.

Two front doors to the same problem:

- :class:`QuadraticProgram` (``qp``, ``qp-quadprog``, ``qp-daqp``, ``qp-osqp``,
  ``qp-clarabel``) reaches every backend that qpsolvers knows;
- :class:`CvxpyQuadraticProgram` (``qp-cvxpy``) builds the problem once per
  (r, d, limit pattern) as a parameterised (DPP) cvxpy problem and re-solves it.

Every answer is re-checked from the problem data (:mod:`distributors.verification`);
an answer that fails is ``FAILED`` ("inaccurate") whatever the backend said.
When a backend finds no solution, a separate HiGHS LP decides whether the
limits are infeasible (``INFEASIBLE``) or the backend failed (``FAILED``).
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.base import Capabilities, Distributor, SolveOutput, merge_outputs
from distributors.distribution import Status, blank_texts
from distributors.errors import SolverNotAvailableError
from distributors.min_norm import MinimumNorm
from distributors.problem import Array, ForceProblem
from distributors.rows import row_max
from distributors.verification import (
    FeasibilityLP,
    check_answers,
    planar_infeasibility,
    power_of_two,
    powers_of_two,
    qp_optimality_batch,
)

DEFAULT_TIME_LIMIT = 10.0
"""Seconds one instance may take before it is stopped and recorded as FAILED ("timeout")."""


class InstanceTimeout(Exception):
    """Raised inside a solver call that ran past its time limit."""


SOLVER_SETTINGS: dict[str, dict[str, Any]] = {
    "osqp": {
        "eps_abs": 1e-10,
        "eps_rel": 1e-10,
        "eps_prim_inf": 1e-12,
        "eps_dual_inf": 1e-12,
        "polishing": True,
        "max_iter": 200_000,
    },
    "clarabel": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
    "piqp": {"eps_abs": 1e-10, "eps_rel": 1e-10},
    "scs": {"eps_abs": 1e-9, "eps_rel": 1e-9},
    "highs": {"output_flag": False},
}
"""Settings per qpsolvers backend, chosen for accurate answers (OSQP's
defaults are off by about 1e-2 on these problems)."""

NATIVE_TIME_LIMIT: dict[str, str] = {"osqp": "time_limit", "clarabel": "time_limit", "highs": "time_limit"}
"""Backends with their own time limit, and the name of its setting: they stop even inside C code."""

SOLVER_RTOL: dict[str, float] = {"osqp": 1e-8, "clarabel": 1e-8, "proxqp": 1e-8, "piqp": 1e-8, "scs": 1e-6, "highs": 1e-8}
"""Relative equilibrium tolerance each backend is held to (exact active-set
backends, quadprog and daqp, are held to 1e-9)."""

INSTALL_HINTS: dict[str, str] = {
    "quadprog": "pip install quadprog",
    "daqp": "pip install daqp",
    "osqp": "pip install osqp",
    "clarabel": "pip install clarabel",
    "proxqp": "pip install proxsuite",
    "piqp": "pip install piqp",
    "highs": "pip install highspy",
    "scs": "pip install scs",
    "ecos": "pip install ecos",
    "cvxopt": "pip install cvxopt",
    "gurobi": "pip install gurobipy",
    "mosek": "pip install mosek",
}


def require_qpsolvers_backend(solver: str) -> None:
    """Raise :class:`SolverNotAvailableError` unless qpsolvers has ``solver``."""
    import qpsolvers

    if solver in qpsolvers.available_solvers:
        return
    hint = INSTALL_HINTS.get(solver, f"pip install 'qpsolvers[{solver}]'")
    raise SolverNotAvailableError(
        f"QP solver {solver!r} is not installed. Installed backends: "
        f"{', '.join(sorted(qpsolvers.available_solvers))}. To install it: {hint}"
    )


def _diagonal_weights(weights: Sequence[float] | None, n_actuators: int) -> Array:
    if weights is None:
        return np.ones(n_actuators)
    if len(weights) != n_actuators:
        raise ValueError(f"weights has {len(weights)} entries for r = {n_actuators} actuators")
    return np.asarray(weights, dtype=np.float64)


def validated_time_limit(time_limit: float | None) -> float | None:
    """``time_limit`` as seconds (or None), else a ValueError that names it."""
    if time_limit is None:
        return None
    if not (isinstance(time_limit, int | float) and np.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a positive number of seconds or None; got {time_limit!r}")
    return float(time_limit)


def _kkt_check(diagonal: Array) -> Callable[[Array, Array, Array | None, Array | None], npt.NDArray[np.object_]]:
    def check(gamma: Array, torques: Array, lower: Array | None, upper: Array | None) -> npt.NDArray[np.object_]:
        return qp_optimality_batch(gamma, torques, diagonal, lower, upper)

    return check


def _validated_weights(weights: Sequence[float] | None) -> tuple[float, ...] | None:
    if weights is None:
        return None
    values = tuple(float(x) for x in weights)
    if not all(np.isfinite(x) and x > 0 for x in values):
        raise ValueError(f"weights must be finite and positive; got {values!r}")
    return values


InstanceAnswer = tuple["Array | None", str, dict[str, Any]]
"""What a per-instance solve returns: τ (None if none), the backend's status text, extra numbers."""

InstanceSolver = Callable[[Array, Array, "Array | None", "Array | None"], InstanceAnswer]


def problem_scales(gamma: Array, wrench: Array) -> tuple[float, float]:
    """Powers of two (a, b) near max|Γ| and max|w|; τ of (Γ/a, w/b) times b/a is τ of (Γ, w)."""
    return power_of_two(float(np.abs(gamma).max(initial=0.0))), power_of_two(float(np.abs(wrench).max(initial=0.0)))


def solve_each(
    problem: ForceProblem,
    solve_instance: InstanceSolver,
    *,
    equilibrium_rtol: float,
    limit_atol: float,
    normalise: str = "instance",
    time_limit: float | None = DEFAULT_TIME_LIMIT,
    optimality: Callable[[Array, Array, Array | None, Array | None], npt.NDArray[np.object_]] | None = None,
    prepare: Callable[[Array, Array, Array | None, Array | None], Callable[[int], InstanceAnswer]] | None = None,
) -> SolveOutput:
    """Run a per-instance solver over the batch, then check every answer, batched.

    ``solve_instance(gamma, wrench, lower, upper)`` returns (τ or None, the
    backend's status text, extra per-instance numbers). An exception in one
    instance makes that instance ``FAILED`` with the message kept; the rest of
    the batch goes on. The loop only calls the solver; the checks run on the
    whole batch afterwards, vectorised.

    Solvers have absolute tolerances, so the data are first brought to unit
    scale: Γ/a, w/b and the limits times a/b, with a and b powers of two near
    max|Γ| and max|w| (eq. 7 is homogeneous: Γᵀτ = w ⇔ (Γ/a)ᵀ(aτ/b) = w/b, and
    the QP and LP objectives scale with τ, so the minimiser is the same). The
    answer is scaled back, exactly, and checked against the original data.
    ``normalise`` is 'instance' (each instance its own a, b), 'batch' (one a, b
    for the whole batch, for solvers that couple instances) or 'none'.

    An instance that runs past ``time_limit`` seconds is stopped where it can
    be (an alarm signal, in the main thread on POSIX, interrupts it when it
    next runs Python code; OSQP and Clarabel also get their own limit) and is ``FAILED`` ("timeout") in any case.
    ``optimality(gamma, torques, lower, upper)``, if given, re-checks the
    optimality (e.g. the KKT conditions) of a batch of answers that passed the
    equilibrium and limit checks, returning a message per instance ('' when
    it holds); a message makes the instance ``FAILED``.

    ``info['claimed_solved']`` says per instance whether the backend returned
    an answer as solved, so that "correct when it said solved" can be counted.

    ``prepare(gamma, wrench, lower, upper)``, if given, receives the whole
    unit-scale batch before the loop and returns ``solve(k)`` for instance k,
    used instead of ``solve_instance``: whatever a backend needs can then be
    built for all instances at once, outside the loop.
    """
    if normalise not in ("instance", "batch", "none"):
        raise ValueError(f"normalise must be 'instance', 'batch' or 'none'; got {normalise!r}")
    size, n_actuators = problem.size, problem.n_actuators
    gamma_scale, wrench_scale = _scales(problem, normalise)
    torque_scale = wrench_scale / gamma_scale
    scaled_gamma = problem.gamma / gamma_scale[:, None, None]
    scaled_wrench = problem.wrench / wrench_scale[:, None]
    scaled_lower = None if problem.lower is None else problem.lower / torque_scale[:, None]
    scaled_upper = None if problem.upper is None else problem.upper / torque_scale[:, None]
    answers = np.full((size, n_actuators), np.nan)
    status = np.full(size, Status.OK, dtype=np.int8)
    messages = blank_texts(size)
    solver_status = blank_texts(size)
    wall_time = np.full(size, np.nan)
    iterations = np.full(size, -1, dtype=np.int64)
    claimed = np.zeros(size, dtype=bool)
    raised = np.zeros(size, dtype=bool)
    solve_index = None if prepare is None else prepare(scaled_gamma, scaled_wrench, scaled_lower, scaled_upper)
    with warnings.catch_warnings(), _alarm(time_limit) as arm:
        warnings.simplefilter("ignore")
        for k in range(size):
            started = time.perf_counter()
            try:
                arm(True)  # restarts the clock; it is stopped once, when the loop ends
                if solve_index is not None:
                    answer, backend_status, extras = solve_index(k)
                else:
                    answer, backend_status, extras = solve_instance(
                        scaled_gamma[k],
                        scaled_wrench[k],
                        None if scaled_lower is None else scaled_lower[k],
                        None if scaled_upper is None else scaled_upper[k],
                    )
                if answer is not None:
                    answers[k] = np.asarray(answer, dtype=np.float64).reshape(n_actuators) * torque_scale[k]
                    claimed[k] = True
            except Exception as error:  # a backend error must not abort the batch
                arm(False)
                wall_time[k] = time.perf_counter() - started
                raised[k] = True
                status[k] = Status.FAILED
                messages[k] = str(error) if isinstance(error, InstanceTimeout) else f"{type(error).__name__}: {error}"
                continue
            wall_time[k] = time.perf_counter() - started
            solver_status[k] = backend_status
            iterations[k] = _as_count(extras.get("iterations"))

    timed_out = ~raised & (wall_time > time_limit) if time_limit is not None else np.zeros(size, dtype=bool)
    for k in np.flatnonzero(timed_out):
        status[k] = Status.FAILED
        messages[k] = f"timeout: {wall_time[k]:.3g} s > {time_limit:g} s (solver status: {solver_status[k]})"
    problems = check_answers(
        problem.gamma,
        problem.wrench,
        problem.lower,
        problem.upper,
        answers,
        claimed,
        equilibrium_rtol=equilibrium_rtol,
        limit_atol=limit_atol,
    )
    candidates = ~raised & ~timed_out
    passed = candidates & (problems == "")
    if optimality is not None and passed.any():
        index = np.flatnonzero(passed)
        verdicts = optimality(
            problem.gamma[index],
            answers[index],
            None if problem.lower is None else problem.lower[index],
            None if problem.upper is None else problem.upper[index],
        )
        for k, verdict in zip(index, verdicts):
            if verdict:
                status[k] = Status.FAILED
                messages[k] = f"{verdict} (solver status: {solver_status[k]})"
                passed[k] = False
    torques = np.where(passed[:, None], answers, np.nan)
    unsolved = np.flatnonzero(candidates & (problems != ""))
    if unsolved.size and problem.task_dim == 2 and (problem.lower is not None or problem.upper is not None):
        size_unsolved = (unsolved.size, n_actuators)
        lower = np.full(size_unsolved, -np.inf) if problem.lower is None else problem.lower[unsolved]
        upper = np.full(size_unsolved, np.inf) if problem.upper is None else problem.upper[unsolved]
        proven = planar_infeasibility(problem.gamma[unsolved], problem.wrench[unsolved], lower, upper)
        for k in unsolved[proven]:
            status[k] = Status.INFEASIBLE
            messages[k] = f"limits cannot balance the wrench (a Farkas certificate; solver status: {solver_status[k]})"
        unsolved = unsolved[~proven]
    feasibility: FeasibilityLP | None = None
    for k in unsolved:
        lower = None if problem.lower is None else problem.lower[k]
        upper = None if problem.upper is None else problem.upper[k]
        has_limits = any(b is not None and np.isfinite(b).any() for b in (lower, upper))
        if has_limits and feasibility is None:
            feasibility = FeasibilityLP(n_actuators, problem.task_dim)
        feasible = (
            feasibility(problem.gamma[k], problem.wrench[k], lower, upper) if feasibility is not None and has_limits else True
        )
        if feasible is False:
            status[k] = Status.INFEASIBLE
            messages[k] = f"limits cannot balance the wrench (solver status: {solver_status[k]})"
        else:
            status[k] = Status.FAILED
            messages[k] = f"{problems[k]} (solver status: {solver_status[k]})"
    return SolveOutput(
        torques=torques,
        status=status,
        messages=messages,
        per_instance={"solver_status": solver_status, "wall_time": wall_time, "iterations": iterations, "claimed_solved": claimed},
    )


def _scales(problem: ForceProblem, normalise: str) -> tuple[Array, Array]:
    """Per instance, the powers of two that bring Γ and w to unit scale (ones for 'none')."""
    size = problem.size
    if normalise == "none":
        return np.ones(size), np.ones(size)
    if normalise == "batch":
        gamma_scale, wrench_scale = problem_scales(problem.gamma, problem.wrench)
        return np.full(size, gamma_scale), np.full(size, wrench_scale)
    return powers_of_two(row_max(np.abs(problem.gamma), initial=0.0)), powers_of_two(row_max(np.abs(problem.wrench), initial=0.0))


@contextlib.contextmanager
def _alarm(seconds: float | None) -> Iterator[Callable[[bool], None]]:
    """The SIGALRM handler installed once; ``arm(True)`` (re)starts one instance's clock, ``arm(False)`` stops it.

    The loop restarts the clock before each instance and the context stops it
    at the end, so the little work between two solves runs on the next
    instance's clock, well inside any sensible limit.
    """
    usable = seconds is not None and hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable:
        yield lambda on: None
        return

    def expire(signum: int, frame: Any) -> None:
        raise InstanceTimeout(f"timeout: no answer within {seconds:g} s")

    def arm(on: bool) -> None:
        signal.setitimer(signal.ITIMER_REAL, seconds if on else 0)

    previous = signal.signal(signal.SIGALRM, expire)
    try:
        yield arm
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _as_count(value: Any) -> int:
    """An iteration count from whatever a backend reports (-1 if none)."""
    if isinstance(value, int | np.integer):
        return int(value)
    try:
        flat = np.ravel(np.asarray(value, dtype=np.float64))
    except (TypeError, ValueError):
        return -1
    return int(flat[0]) if flat.size and np.isfinite(flat[0]) else -1


def finite_bounds_as_inequalities(lower: Array | None, upper: Array | None, n_actuators: int) -> tuple[Array | None, Array | None]:
    """G τ ≤ h from the finite entries of the limits (None when there are none)."""
    rows, bounds = [], []
    eye = np.eye(n_actuators)
    if upper is not None:
        finite = np.isfinite(upper)
        rows.append(eye[finite])
        bounds.append(upper[finite])
    if lower is not None:
        finite = np.isfinite(lower)
        rows.append(-eye[finite])
        bounds.append(-lower[finite])
    if not rows or sum(len(b) for b in bounds) == 0:
        return None, None
    return np.vstack(rows), np.concatenate(bounds)


class QuadraticProgram(Distributor):
    """min ½τᵀWτ s.t. Γᵀτ = w (eq. 7), lower ≤ τ ≤ upper, through qpsolvers.

    Solved instance by instance. With no active limits the answer is the
    minimum-norm solution. Limits are honoured; an instance whose limits
    cannot balance w is ``INFEASIBLE``.

    Parameters
    ----------
    solver : str
        Any backend of ``qpsolvers.available_solvers`` (quadprog, daqp, osqp,
        clarabel, proxqp, piqp, highs, ...). quadprog and daqp are exact
        dense active-set methods; the others are held to the tolerance in
        :data:`SOLVER_RTOL`, with settings from :data:`SOLVER_SETTINGS`.
    weights : sequence of float, optional
        Positive diagonal of W. Default: all ones.
    solver_options : dict, optional
        Extra keyword arguments for the backend; they override the defaults.
    time_limit : float, optional
        Seconds per instance before it is stopped as ``FAILED`` ("timeout");
        None for no limit.
    direct : bool
        For quadprog and daqp (without ``solver_options``): call
        ``quadprog.solve_qp`` or ``daqp.solve`` itself rather than through
        qpsolvers, which is several times faster on these small problems
        (the limits go to daqp as its simple bounds). The answers are the
        same; ``direct=False`` keeps the qpsolvers path.
    unlimited : {'solver', 'closed-form'}
        What solves an instance without any finite limit: the backend, like
        every other instance ('solver', default), or the QP's closed form
        τ = W⁻¹Γ(ΓᵀW⁻¹Γ)⁻¹w, which is its exact minimiser (the KKT
        conditions Wτ = Γλ, Γᵀτ = w hold by construction), batched
        ('closed-form', the ``min-norm`` distributor with the same weights;
        registered as ``qp``).
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).

    Notes
    -----
    ``info`` holds per instance ``solver_status`` (the backend's own text),
    ``iterations`` (where reported, else -1) and ``wall_time`` (s).
    """

    def __init__(
        self,
        solver: str = "quadprog",
        *,
        weights: Sequence[float] | None = None,
        solver_options: dict[str, Any] | None = None,
        time_limit: float | None = DEFAULT_TIME_LIMIT,
        direct: bool = True,
        unlimited: str = "solver",
        rcond: float | None = None,
    ) -> None:
        require_qpsolvers_backend(solver)
        if unlimited not in ("solver", "closed-form"):
            raise ValueError(f"unlimited must be 'solver' or 'closed-form'; got {unlimited!r}")
        super().__init__(rcond=rcond)
        self.unlimited = unlimited
        self.solver = solver
        self.weights = _validated_weights(weights)
        self.solver_options = dict(solver_options or {})
        self.time_limit = validated_time_limit(time_limit)
        self.direct = bool(direct)

    @property
    def capabilities(self) -> Capabilities:  # type: ignore[override]
        """Limits honoured; equilibrium to the backend's tolerance (:data:`SOLVER_RTOL`)."""
        return Capabilities(
            honours_limits=True, closed_form=False, equilibrium_rtol=SOLVER_RTOL.get(self.solver, 1e-9), limit_atol=1e-8
        )

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        if self.unlimited == "closed-form":
            candidates = np.flatnonzero(unlimited_instances(problem))
            if candidates.size:
                started = time.perf_counter()
                min_norm = MinimumNorm(self.weights, rcond=self.rcond)
                closed = min_norm.distribute(problem.gamma[candidates], problem.wrench[candidates])
                # what the closed form cannot balance (a Γ nearly singular in floating point) goes to the solver
                balanced = (closed.status == Status.OK) & (closed.relative_residual <= self.capabilities.equilibrium_rtol)
                unlimited = np.zeros(problem.size, dtype=bool)
                unlimited[candidates[balanced]] = True
                torques = np.full((problem.size, problem.n_actuators), np.nan)
                torques[candidates[balanced]] = closed.torques[balanced]
                seconds = (time.perf_counter() - started) / problem.size
                output = SolveOutput(
                    torques=torques,
                    status=np.full(problem.size, Status.OK, dtype=np.int8),
                    messages=blank_texts(problem.size),
                    per_instance={
                        "solver_status": np.where(unlimited, "closed form (no limits)", "").astype(object),
                        "wall_time": np.full(problem.size, seconds),
                        "iterations": np.zeros(problem.size, dtype=np.int64),
                        "claimed_solved": unlimited.copy(),
                    },
                )
                rest = np.flatnonzero(~unlimited)
                if rest.size:
                    output = merge_outputs(output, self._solve_each(problem.subset(rest)), rest)
                return output
        return self._solve_each(problem)

    def _solve_each(self, problem: ForceProblem) -> SolveOutput:
        import qpsolvers

        n_actuators = problem.n_actuators
        diagonal = _diagonal_weights(self.weights, n_actuators)
        cost = np.diag(diagonal)
        linear = np.zeros(n_actuators)
        settings = {**SOLVER_SETTINGS.get(self.solver, {}), **self.solver_options}
        if self.time_limit is not None and self.solver in NATIVE_TIME_LIMIT:
            settings.setdefault(NATIVE_TIME_LIMIT[self.solver], self.time_limit)
        use_quadprog = self.direct and self.solver == "quadprog" and not self.solver_options
        use_daqp = self.direct and self.solver == "daqp" and not self.solver_options
        sense = np.zeros(n_actuators + problem.task_dim, dtype=np.intc)
        sense[n_actuators:] = DAQP_EQUALITY

        def solve_instance(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None):
            if use_quadprog:
                return _quadprog_direct(cost, gamma, wrench, lower, upper)
            if use_daqp:
                return _daqp_direct(cost, linear, sense, gamma, wrench, lower, upper)
            inequality, bound = finite_bounds_as_inequalities(lower, upper, n_actuators)
            qp = qpsolvers.Problem(cost, linear, G=inequality, h=bound, A=gamma.T.copy(), b=wrench.copy())
            solution = qpsolvers.solve_problem(qp, solver=self.solver, **settings)
            extras = solution.extras or {}
            info = extras.get("info")
            iterations = getattr(info, "iter", extras.get("iterations", -1))
            text = "solved" if solution.found else f"not solved ({_status_text(extras)})"
            return (solution.x if solution.found else None), text, {"iterations": iterations}

        capabilities = self.capabilities
        return solve_each(
            problem,
            solve_instance,
            equilibrium_rtol=capabilities.equilibrium_rtol,
            limit_atol=capabilities.limit_atol,
            time_limit=self.time_limit,
            optimality=_kkt_check(diagonal),
            prepare=_quadprog_batch(cost) if use_quadprog else None,
        )


_LIMIT_BLOCKS: dict[tuple[int, bytes, bytes], Array] = {}


def _limit_block(n_actuators: int, lower_finite: npt.NDArray[np.bool_], upper_finite: npt.NDArray[np.bool_]) -> Array:
    """[I_lower, −I_upper]: the columns of quadprog's Cᵀτ ≥ b for the finite limits (cached per pattern)."""
    key = (n_actuators, lower_finite.tobytes(), upper_finite.tobytes())
    block = _LIMIT_BLOCKS.get(key)
    if block is None:
        eye = np.eye(n_actuators)
        block = np.concatenate((eye[:, lower_finite], -eye[:, upper_finite]), axis=1)
        _LIMIT_BLOCKS[key] = block
    return block


def _quadprog_batch(cost: Array) -> Callable[[Array, Array, Array | None, Array | None], Callable[[int], InstanceAnswer]]:
    """quadprog's constraint matrices [Γ, I_lower, −I_upper] and right-hand sides for a whole batch, built at once.

    When every instance has the same pattern of finite limits (the usual case)
    the loop only calls ``quadprog.solve_qp``; otherwise each instance builds
    its own (:func:`_quadprog_direct`).
    """

    def prepare(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None) -> Callable[[int], InstanceAnswer]:
        import quadprog

        count, n_actuators, task_dim = gamma.shape
        none = np.zeros((count, n_actuators), dtype=bool)
        lower_finite = none if lower is None else np.isfinite(lower)
        upper_finite = none if upper is None else np.isfinite(upper)
        shared = (lower_finite == lower_finite[:1]).all() and (upper_finite == upper_finite[:1]).all()
        if not shared:
            return lambda k: _quadprog_direct(
                cost, gamma[k], wrench[k], None if lower is None else lower[k], None if upper is None else upper[k]
            )
        block = _limit_block(n_actuators, lower_finite[0], upper_finite[0])
        constraints = np.concatenate((gamma, np.broadcast_to(block, (count,) + block.shape)), axis=2)
        rhs = np.concatenate(
            (
                wrench,
                lower[:, lower_finite[0]] if lower is not None else wrench[:, :0],
                -upper[:, upper_finite[0]] if upper is not None else wrench[:, :0],
            ),
            axis=1,
        )
        linear = np.zeros(n_actuators)

        def solve(k: int) -> InstanceAnswer:
            try:
                solution, _, _, iterations, _, _ = quadprog.solve_qp(cost, linear, constraints[k], rhs[k], task_dim)
            except ValueError as error:  # "constraints are inconsistent, no solution" and the like
                return None, f"not solved ({error})", {}
            return solution, "solved", {"iterations": iterations[0]}

        return solve

    return prepare


def _quadprog_direct(cost: Array, gamma: Array, wrench: Array, lower: Array | None, upper: Array | None):
    """min ½τᵀWτ with Γᵀτ = w and the finite limits, by ``quadprog.solve_qp`` (Goldfarb–Idnani)."""
    import quadprog

    n_actuators = gamma.shape[0]
    none = np.zeros(n_actuators, dtype=bool)
    lower_finite = none if lower is None else np.isfinite(lower)
    upper_finite = none if upper is None else np.isfinite(upper)
    if lower_finite.any() or upper_finite.any():
        constraints = np.concatenate((gamma, _limit_block(n_actuators, lower_finite, upper_finite)), axis=1)
        rhs = np.concatenate(
            (
                wrench,
                lower[lower_finite] if lower is not None else wrench[:0],
                -upper[upper_finite] if upper is not None else wrench[:0],
            )
        )
    else:
        constraints, rhs = gamma, wrench
    try:
        solution, _, _, iterations, _, _ = quadprog.solve_qp(cost, np.zeros(n_actuators), constraints, rhs, gamma.shape[1])
    except ValueError as error:  # "constraints are inconsistent, no solution" and the like
        return None, f"not solved ({error})", {}
    return solution, "solved", {"iterations": iterations[0]}


DAQP_EQUALITY = 5
"""daqp's sense flag for a constraint that is active and stays so: an equality."""

DAQP_INFINITY = 1e30
"""daqp's infinite bound."""

DAQP_EXIT_FLAGS = {-1: "infeasible", -2: "cycling", -3: "unbounded", -4: "iteration limit", -5: "non-convex", -6: "overdetermined"}


def _daqp_direct(
    cost: Array, linear: Array, sense: np.ndarray, gamma: Array, wrench: Array, lower: Array | None, upper: Array | None
):
    """min ½τᵀWτ with Γᵀτ = w and the limits as simple bounds, by ``daqp.solve`` (dual active set)."""
    import daqp

    n_actuators = gamma.shape[0]
    high = np.full(n_actuators, DAQP_INFINITY) if upper is None else np.minimum(upper, DAQP_INFINITY)
    low = np.full(n_actuators, -DAQP_INFINITY) if lower is None else np.maximum(lower, -DAQP_INFINITY)
    solution, _, exit_flag, info = daqp.solve(
        cost, linear, np.ascontiguousarray(gamma.T), np.concatenate((high, wrench)), np.concatenate((low, wrench)), sense
    )
    iterations = info.get("iterations", -1) if isinstance(info, dict) else -1
    if exit_flag <= 0:
        text = f"not solved (daqp exit flag {exit_flag}: {DAQP_EXIT_FLAGS.get(exit_flag, 'unknown')})"
        return None, text, {"iterations": iterations}
    return solution, "solved", {"iterations": iterations}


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


CVXPY_SETTINGS: dict[str, dict[str, Any]] = {
    "CLARABEL": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "OSQP": {"eps_abs": 1e-10, "eps_rel": 1e-10, "polish": True, "max_iter": 200_000},
}


class CvxpyQuadraticProgram(Distributor):
    """The QP of :class:`QuadraticProgram` through cvxpy, built once and re-solved.

    For each (r, d) and pattern of finite limits, one parameterised problem
    (DPP: Γᵀ, w and the limits are cvxpy Parameters) is built and cached on
    the instance; each problem instance only assigns parameter values and
    re-solves. Registered as ``qp-cvxpy``.

    Parameters
    ----------
    solver : str
        A cvxpy solver name, e.g. 'CLARABEL' (default) or 'OSQP'.
    weights : sequence of float, optional
        Positive diagonal of W. Default: all ones.
    solver_options : dict, optional
        Extra keyword arguments for ``Problem.solve``.
    time_limit : float, optional
        Seconds per instance before it is stopped as ``FAILED`` ("timeout");
        None for no limit.
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).
    """

    capabilities = Capabilities(honours_limits=True, closed_form=False, equilibrium_rtol=1e-8, limit_atol=1e-8)

    def __init__(
        self,
        solver: str = "CLARABEL",
        *,
        weights: Sequence[float] | None = None,
        solver_options: dict[str, Any] | None = None,
        time_limit: float | None = DEFAULT_TIME_LIMIT,
        rcond: float | None = None,
    ) -> None:
        import cvxpy

        solver = solver.upper()
        if solver not in cvxpy.installed_solvers():
            raise SolverNotAvailableError(
                f"cvxpy solver {solver!r} is not installed. Installed: {', '.join(cvxpy.installed_solvers())}. "
                f"To install it: {INSTALL_HINTS.get(solver.lower(), 'see the cvxpy installation guide')}"
            )
        super().__init__(rcond=rcond)
        self.solver = solver
        self.weights = _validated_weights(weights)
        self.solver_options = dict(solver_options or {})
        self.time_limit = validated_time_limit(time_limit)
        self._problems: dict[tuple, tuple] = {}

    def _build(self, n_actuators: int, task_dim: int, lower_mask: tuple[bool, ...], upper_mask: tuple[bool, ...]):
        import cvxpy as cp

        key = (n_actuators, task_dim, lower_mask, upper_mask)
        if key not in self._problems:
            torques = cp.Variable(n_actuators)
            gamma_t = cp.Parameter((task_dim, n_actuators))
            wrench = cp.Parameter(task_dim)
            root = np.sqrt(_diagonal_weights(self.weights, n_actuators))
            constraints = [gamma_t @ torques == wrench]
            lower = upper = None
            lower_index = np.flatnonzero(lower_mask)
            upper_index = np.flatnonzero(upper_mask)
            if lower_index.size:
                lower = cp.Parameter(lower_index.size)
                constraints.append(torques[lower_index] >= lower)
            if upper_index.size:
                upper = cp.Parameter(upper_index.size)
                constraints.append(torques[upper_index] <= upper)
            objective = cp.Minimize(0.5 * cp.sum_squares(cp.multiply(root, torques)))
            qp = cp.Problem(objective, constraints)
            self._problems[key] = (qp, torques, gamma_t, wrench, lower, upper, lower_index, upper_index)
        return self._problems[key]

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        import cvxpy as cp

        n_actuators, task_dim = problem.n_actuators, problem.task_dim
        settings = {**CVXPY_SETTINGS.get(self.solver, {}), **self.solver_options}
        if self.time_limit is not None and self.solver == "CLARABEL":
            settings.setdefault("time_limit", self.time_limit)

        def solve_instance(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None):
            lower_mask = tuple(bool(x) for x in (np.isfinite(lower) if lower is not None else np.zeros(n_actuators, bool)))
            upper_mask = tuple(bool(x) for x in (np.isfinite(upper) if upper is not None else np.zeros(n_actuators, bool)))
            qp, torques, gamma_t, wrench_p, lower_p, upper_p, lower_index, upper_index = self._build(
                n_actuators, task_dim, lower_mask, upper_mask
            )
            gamma_t.value = gamma.T
            wrench_p.value = wrench
            if lower_p is not None:
                lower_p.value = lower[lower_index]
            if upper_p is not None:
                upper_p.value = upper[upper_index]
            try:
                qp.solve(solver=self.solver, **settings)
            except cp.error.SolverError as error:
                return None, f"solver error: {error}", {}
            found = qp.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
            iterations = getattr(qp.solver_stats, "num_iters", None)
            return (torques.value if found else None), str(qp.status), {"iterations": iterations}

        return solve_each(
            problem,
            solve_instance,
            equilibrium_rtol=1e-8,
            limit_atol=self.capabilities.limit_atol,
            time_limit=self.time_limit,
            optimality=_kkt_check(_diagonal_weights(self.weights, n_actuators)),
        )
