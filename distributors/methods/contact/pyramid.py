"""The friction cones linearised as inscribed pyramids, for every QP backend and for the min-max LP.

Each cone becomes ``facets`` half-spaces (default 4) and f_n ≥ f_min
(:func:`distributors.geometry.cones.pyramid_rows`). The pyramid is inscribed, so an
answer inside it is inside the exact cone; but it is conservative, so a load
it cannot balance may still be balanced within the cones. An instance the
pyramid cannot balance is therefore INFEASIBLE only when the exact problem is
proven infeasible (:func:`distributors.methods.contact.socp.exact_certificate`); otherwise it
is FAILED, with a message that says the exact cones can balance it where socp finds such a τ (re-checked), and
"not decided" where neither a certificate nor a τ is found.

Registered as ``qp-cones`` (min ½ τᵀτ through qpsolvers, option ``solver``:
any installed backend, default quadprog) and ``min-max-cones`` (min max |τᵢ|,
an LP through HiGHS).
"""

from __future__ import annotations

import threading
from dataclasses import replace
from typing import Any

import numpy as np

from distributors.checks.verification import new_highs
from distributors.core.capabilities import Guarantees, Performance, Tolerances
from distributors.core.distribution import Status
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.errors import SolverNotAvailableError
from distributors.core.problem import Array, ForceProblem, rank_threshold
from distributors.geometry.cones import CONE_RTOL, DEFAULT_FACETS, FrictionCones, pyramid_rows, torsion_rows, validated_facets
from distributors.kernels import contact as contact_kernels
from distributors.kernels.instance import DAQP_INFINITY
from distributors.methods.baselines.min_max import peak_model
from distributors.methods.contact.prepared import InstanceChecks
from distributors.methods.contact.socp import INFEASIBLE_MESSAGE, ConeSOCP, each_at_unit_scale, exact_certificate
from distributors.prepared.call import ConeFastPath, InstanceLimits, InstanceResult

KKT_RTOL = 1e-6
"""The KKT tolerance of the prepared call's certificate (:func:`~distributors.kernels.contact.pyramid_kkt`), relative to
‖x‖∞ at unit scale, as for the limits QP's."""

PYRAMID_CAPABILITIES = Capabilities(
    guarantees=Guarantees(
        honours_limits=True,
        honours_cones=True,
        balances_wrench=True,
        deterministic=True,
        unique_solution=True,
        complete=True,
    ),
    tolerances=Tolerances(equilibrium_rtol=1e-7, limit_atol=1e-7),
    performance=Performance(cost="slow"),
    family="baseline",
)


def _linear_rows(problem: ForceProblem, facets: int) -> tuple[Array | None, Array | None]:
    if problem.cones is None:
        return None, None
    return pyramid_rows(problem.cones, facets)


def _bounds(problem: ForceProblem, index: int) -> tuple[Array | None, Array | None]:
    lower = None if problem.lower is None else problem.lower[index]
    upper = None if problem.upper is None else problem.upper[index]
    return lower, upper


_FEASIBILITY = threading.local()
"""The thread's ``Highs`` object for :func:`pyramid_feasible` (a Highs object is not thread-safe)."""


def pyramid_feasible(problem: ForceProblem, rows: Array | None, right: Array | None, index: int) -> bool:
    """Whether some τ balances instance ``index`` within its limits and pyramids: a feasibility LP through HiGHS.

    The LP goes to ``highspy`` directly, built afresh in one ``Highs`` object kept per thread (as scipy's
    ``linprog`` would build it: no cost, Γᵀτ = w, Gτ ≤ h, the finite limits as bounds, no warm start);
    ``linprog``'s checks of its arguments cost most of its 1.4 ms a call.
    """
    import highspy

    n_actuators, infinity = problem.n_actuators, highspy.kHighsInf
    lower, upper = _bounds(problem, index)
    low = np.full(n_actuators, -infinity) if lower is None else np.where(np.isfinite(lower), lower, -infinity)
    high = np.full(n_actuators, infinity) if upper is None else np.where(np.isfinite(upper), upper, infinity)
    matrix, wrench = problem.gamma[index].T, problem.wrench[index].astype(np.float64)
    row_low, row_high = wrench, wrench
    if rows is not None:
        matrix = np.vstack([matrix, rows[index]])
        row_low = np.r_[wrench, np.full(len(rows[index]), -infinity)]
        row_high = np.r_[wrench, right[index]]
    highs = getattr(_FEASIBILITY, "highs", None)
    if highs is None:
        highs = _FEASIBILITY.highs = new_highs()  # made once per thread: a new Highs costs more than the LP
    highs.clearModel()
    highs.addVars(n_actuators, low.astype(np.float64), high.astype(np.float64))
    row_of, column_of = np.nonzero(matrix)
    starts = np.searchsorted(row_of, np.arange(len(matrix))).astype(np.int32)
    values = matrix[row_of, column_of].astype(np.float64)
    highs.addRows(len(matrix), row_low, row_high, row_of.size, starts, column_of.astype(np.int32), values)
    highs.run()
    return highs.getModelStatus() == highspy.HighsModelStatus.kOptimal


PYRAMID_SHORT_MESSAGE = (
    "failed: the inscribed pyramids cannot balance w, though the exact cones can (the pyramid is conservative): "
    "more facets (facets=8) or the exact cones (socp) would solve it"
)


PYRAMID_UNDECIDED_MESSAGE = (
    "failed: the inscribed pyramids cannot balance w; whether the exact cones can is not decided (no certificate "
    "either way): more facets (facets=8) or the exact cones (socp) may solve it"
)


def exact_cones_can(problem: ForceProblem, index: int) -> bool:
    """Whether the exact cones balance instance ``index``, by a witness: ``socp``'s answer, re-checked for
    equilibrium, limits and cones. The pyramid's message claims it only then."""
    single = problem.subset(np.array([index]))
    found = ConeSOCP().distribute(single.gamma, single.wrench, single.lower, single.upper, cones=single.cones)
    return bool(np.all(found.status == Status.OK))


def settle_unanswered(problem: ForceProblem, rows: Array | None, right: Array | None, index: int) -> tuple[int, str, Array | None]:
    """The status, message and (if INFEASIBLE) the exact problem's certificate of an instance with no answer in the pyramids."""
    certificate = exact_certificate(problem.gamma, problem.wrench, problem.lower, problem.upper, problem.cones, index)
    if certificate is not None:
        return Status.INFEASIBLE, INFEASIBLE_MESSAGE, certificate
    if not pyramid_feasible(problem, rows, right, index):
        if exact_cones_can(problem, index):
            return Status.FAILED, PYRAMID_SHORT_MESSAGE, None
        return Status.FAILED, PYRAMID_UNDECIDED_MESSAGE, None
    return Status.FAILED, "failed: the solver gave no answer, though the pyramids can balance w", None


class PyramidQP(Distributor):
    """Minimum-norm torques within the limits and the inscribed friction pyramids, through any qpsolvers backend.

    Registered as ``qp-cones``. ``OK`` answers are re-checked against the
    *exact* cones by :meth:`Distributor.distribute`. Each instance is solved at unit scale.

    Parameters
    ----------
    solver : str
        A qpsolvers backend (``qpsolvers.available_solvers``), default 'quadprog'.
    facets : int
        Side facets of each pyramid (≥ 3, default 4).
    """

    capabilities = PYRAMID_CAPABILITIES

    def __init__(self, solver: str = "quadprog", facets: int = DEFAULT_FACETS, *, rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        import qpsolvers

        if solver not in qpsolvers.available_solvers:
            raise SolverNotAvailableError(
                f"qpsolvers backend {solver!r} is not installed; installed: {qpsolvers.available_solvers}"
            )
        self.solver = str(solver)
        self.facets = validated_facets(facets)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        return each_at_unit_scale(problem, self._one, self.capabilities.limit_atol)

    def _instance_fast_cones(self, n_actuators: int, task_dim: int, limits: Any, cones: Any):
        """One instance per call with its own cones: a warm daqp model whose answer is certified by its KKT conditions
        (:func:`pyramid_qp_fast`); for the exact active-set backends (quadprog,
        daqp), whose answer is the same unique minimiser. Other backends (and ``distribute``'s verdicts on the
        instances the model does not settle) keep every call on ``distribute``."""
        if self.solver not in ("quadprog", "daqp"):
            return None
        capabilities = self.capabilities
        return pyramid_qp_fast(
            n_actuators, task_dim, limits, cones, self.facets, rcond=rank_threshold(n_actuators, task_dim, self.rcond),
            equilibrium_rtol=capabilities.equilibrium_rtol, limit_atol=capabilities.limit_atol,
        )  # fmt: skip

    def _one(self, single: ForceProblem) -> tuple[Array | None, int, str, Array | None]:
        import qpsolvers

        n_actuators = single.n_actuators
        rows, right = _linear_rows(single, self.facets)
        lower, upper = _bounds(single, 0)
        try:
            found = qpsolvers.solve_qp(
                np.eye(n_actuators), np.zeros(n_actuators),
                G=None if rows is None else rows[0], h=None if right is None else right[0],
                A=single.gamma[0].T, b=single.wrench[0],
                lb=None if lower is None else np.where(np.isfinite(lower), lower, -1e20),
                ub=None if upper is None else np.where(np.isfinite(upper), upper, 1e20),
                solver=self.solver,
            )  # fmt: skip
        except Exception as error:  # noqa: BLE001 - a backend's error is this instance's FAILED message
            status, message, certificate = settle_unanswered(single, rows, right, 0)
            return None, status, f"{message} ({self.solver}: {type(error).__name__}: {error})", certificate
        if found is not None and np.isfinite(found).all():
            return found, Status.OK, "", None
        return (None, *settle_unanswered(single, rows, right, 0))


class PyramidRows:
    """The unit-scale data of one instance that the prepared pyramid calls give their solver, in buffers kept between
    calls: the limits as simple bounds (``high``, ``low`` [:r]), then Γᵀ and each contact's pyramid as rows
    (``matrix``, the rows' bounds after r), and the checks of ``distribute`` (:class:`InstanceChecks`). ``extra``
    rows follow the pyramids (the soft fingers' torsion, the caller's to write); ``infinity`` is the solver's."""

    def __init__(self, n_actuators: int, task_dim: int, limits: InstanceLimits, cones: FrictionCones, facets: int,
                 rcond: float, tolerances: tuple[float, float], infinity: float, extra: int = 0) -> None:  # fmt: skip
        self.checks = InstanceChecks(n_actuators, cones.count, limits, *tolerances)
        self.limits, self.facets, self.rcond, self.infinity = limits, facets, rcond, infinity
        self.work, self.scales, self.axes = np.empty((task_dim, task_dim)), np.empty(2), np.empty((cones.count, 3, 3))
        self.pyramid_end = task_dim + cones.count * (facets + 1)
        general = self.pyramid_end + extra
        self.matrix = np.zeros((general, n_actuators))
        self.high, self.low = np.empty(n_actuators + general), np.empty(n_actuators + general)
        self.unbounded = np.full(cones.count, np.inf)

    def fill(self, gamma: Array, wrench: Array, cones: FrictionCones) -> bool:
        """This instance's data at unit scale (:func:`~distributors.kernels.contact.pyramid_inputs`, (a, b) into
        ``scales``); False where it is not certified (numbers not finite, Γ near rank deficiency). Largest normal
        forces become the lower bounds of the floor rows (:meth:`fill_ceilings`)."""
        limits, checks = self.limits, self.checks
        certified = contact_kernels.pyramid_inputs(
            gamma, wrench, self.rcond, self.work, limits.upper, limits.lower, cones.force_maps[0], cones.normals[0],
            checks.offsets(cones), cones.friction, cones.least_normal(0), self.facets, self.axes, self.matrix, self.high,
            self.low, self.infinity, self.scales,
        )  # fmt: skip
        if certified and (cones.max_normal is not None or self.ceilings_set):
            self.fill_ceilings(cones)
        return certified

    ceilings_set = False
    """Whether a call has set a floor row's lower bound (reset to −∞ by the next call without largest normal forces)."""

    def fill_ceilings(self, cones: FrictionCones) -> None:
        """Each contact's floor row −n·A x ≤ (n·b − f_min)·a/b gets the lower bound (n·b − f_max)·a/b, which is
        n·f ≤ f_max: no row of its own. −∞ where f_max is infinite or absent, or the row is zero (always met); compiled
        (:func:`~distributors.kernels.contact.pyramid_ceilings`)."""
        n_actuators, count = self.matrix.shape[1], cones.count
        most = cones.largest_normal(0)
        self.ceilings_set = contact_kernels.pyramid_ceilings(
            self.matrix, self.high, self.low, n_actuators, self.pyramid_end - count * (self.facets + 1) + self.facets,
            self.facets + 1, cones.least_normal(0), self.unbounded if most is None else most, self.scales[0] / self.scales[1],
            self.infinity,
        )  # fmt: skip


def set_changed_coefficients(highs: Any, rows: np.ndarray, current: Array, wanted: Array) -> None:
    """Set in a HiGHS model the coefficients of τ in ``rows`` where ``wanted`` differs from ``current`` (the model's,
    kept by the caller and updated here): a pyramid row is zero outside its contact's actuators, so most entries
    never change, and each change keeps the basis."""
    changed, column_of = np.nonzero(wanted != current)
    for row, column, value in zip(rows[changed].tolist(), column_of.tolist(), wanted[changed, column_of].tolist()):
        highs.changeCoeff(row, column, value)
    current[...] = wanted


# --- the prepared call: a warm daqp model -------------------------------------------------------------------------------------


def pyramid_qp_fast(
    n_actuators: int,
    task_dim: int,
    limits: InstanceLimits,
    cones: FrictionCones,
    facets: int,
    *,
    rcond: float,
    equilibrium_rtol: float,
    limit_atol: float,
) -> ConeFastPath:
    """The prepared call of ``qp-cones`` for contacts of the layout of ``cones`` (see the module docstring)."""
    import daqp

    twist = 0 if cones.torsion is None else 2 * int((cones.torsion.coefficients > 0).sum())
    data = PyramidRows(n_actuators, task_dim, limits, cones, facets, rcond, (equilibrium_rtol, limit_atol), DAQP_INFINITY, twist)
    checks, scales, matrix, high, low, pyramid_end = data.checks, data.scales, data.matrix, data.high, data.low, data.pyramid_end
    low[n_actuators + task_dim :] = -DAQP_INFINITY
    sense = np.zeros(high.size, dtype=np.intc)
    sense[n_actuators : n_actuators + task_dim] = 5  # daqp's equality constraints
    cost, linear = np.eye(n_actuators), np.zeros(n_actuators)
    model = daqp.Model()
    state = {"set up": False}

    def fast(gamma: Array, wrench: Array, instance_cones: FrictionCones) -> InstanceResult | None:
        if instance_cones.torsion is not None and not instance_cones.usable()[0]:
            return None
        if not data.fill(gamma, wrench, instance_cones):
            return None
        ratio = scales[0] / scales[1]
        if instance_cones.torsion is not None:  # the soft fingers' rows after the pyramids, through numpy
            twist, limit = torsion_rows(instance_cones.scaled(ratio))
            matrix[pyramid_end:] = twist[0]
            high[n_actuators + pyramid_end :] = limit[0]
        try:
            if state["set up"]:
                model.update(A=matrix, bupper=high, blower=low)
            else:
                model.setup(cost, linear, matrix, high, low, sense)
                state["set up"] = True
            solution, _, exit_flag, info = model.solve()
        except Exception:  # noqa: BLE001 - distribute decides, and keeps the backend's message
            state["set up"] = False
            return None
        if exit_flag <= 0:
            state["set up"] = False  # the next call starts afresh
            return None
        solution = np.asarray(solution)
        multipliers = np.asarray(info.get("lam", ())) if isinstance(info, dict) else np.zeros(0)
        if instance_cones.torsion is not None:
            if not contact_kernels.pyramid_kkt(solution, multipliers, matrix, high, low, task_dim, KKT_RTOL, DAQP_INFINITY):
                return None
            return checks.ok(gamma, wrench, solution, 1.0 / ratio, instance_cones)
        passes = contact_kernels.pyramid_answer_passes(
            gamma, wrench, solution, multipliers, matrix, high, low, KKT_RTOL, DAQP_INFINITY, checks.lower, checks.upper,
            1.0 / ratio, checks.torques, checks.numbers, instance_cones.force_maps[0], instance_cones.normals[0],
            checks.offsets(instance_cones), instance_cones.friction, instance_cones.least_normal(0), equilibrium_rtol,
            limit_atol, CONE_RTOL,
        )  # fmt: skip
        if not passes:
            return None
        return checks.within_ceilings(checks.point_contacts_ok(checks.torques, checks.numbers), instance_cones)

    fast.normal_bounds = True  # type: ignore[attr-defined]  # it takes the instance's own f_min and f_max
    return fast


def pyramid_peak_fast(
    n_actuators: int,
    task_dim: int,
    limits: InstanceLimits,
    cones: FrictionCones,
    facets: int,
    *,
    rcond: float,
    equilibrium_rtol: float,
    limit_atol: float,
) -> ConeFastPath | None:
    """The prepared call of ``min-max-cones`` for point contacts of the layout of ``cones``: the unit-scale data of
    :func:`~distributors.kernels.contact.pyramid_inputs`, one HiGHS model of :func:`pyramid_peak_model` kept between
    calls (only the coefficients that changed are set, so that each solve starts from the last basis, as
    ``distribute``'s own warm model does), then the checks of ``distribute`` (equilibrium, limits, exact cones). The
    peak is what is unique (``info['peak']``); the τ of a tied optimum may differ from ``distribute``'s. Soft fingers
    keep every call on ``distribute`` (None)."""
    import highspy

    if cones.torsion is not None:
        return None
    infinity, optimal = highspy.kHighsInf, highspy.HighsModelStatus.kOptimal
    data = PyramidRows(n_actuators, task_dim, limits, cones, facets, rcond, (equilibrium_rtol, limit_atol), infinity)
    checks, scales, high, low = data.checks, data.scales, data.high, data.low
    low[n_actuators:] = -infinity  # the rows' lower bounds: −∞ but where fill_ceilings sets a floor's
    count = cones.count * (facets + 1)
    general = task_dim + count
    highs = pyramid_peak_model(n_actuators, task_dim, count)
    current = np.ones((general, n_actuators))  # the model's coefficients of τ in its Γᵀ and pyramid rows, as built
    rows = np.r_[np.arange(task_dim), task_dim + 2 * n_actuators + np.arange(count)].astype(np.int32)
    columns = np.arange(n_actuators, dtype=np.int32)
    row_low = np.full(general, -infinity)

    def fast(gamma: Array, wrench: Array, instance_cones: FrictionCones) -> InstanceResult | None:
        if not data.fill(gamma, wrench, instance_cones):
            return None
        set_changed_coefficients(highs, rows, current, data.matrix)
        row_low[:] = low[n_actuators:]  # −∞ but where a floor row carries a largest normal force
        row_low[:task_dim] = high[n_actuators : n_actuators + task_dim]  # w/b, an equality
        highs.changeRowsBounds(general, rows, row_low, high[n_actuators:])
        highs.changeColsBounds(n_actuators, columns, low[:n_actuators], high[:n_actuators])
        highs.run()
        if highs.getModelStatus() != optimal:
            highs.clearSolver()  # no stale basis for the next call; distribute decides this one
            return None
        solution = np.array(highs.getSolution().col_value[:n_actuators])
        answer = checks.ok(gamma, wrench, solution, scales[1] / scales[0], instance_cones)
        if answer is not None:
            peak = float(np.abs(answer.torques).max())
            answer.info = {"peak": peak, "objective": peak}
        return answer

    fast.normal_bounds = True  # type: ignore[attr-defined]  # it takes the instance's own f_min and f_max
    return fast


def _variable_bounds(lower: Array | None, upper: Array | None, n_actuators: int) -> list[tuple[float | None, float | None]]:
    def side(bound: Array | None, i: int) -> float | None:
        return None if bound is None or not np.isfinite(bound[i]) else float(bound[i])

    return [(side(lower, i), side(upper, i)) for i in range(n_actuators)]


class PyramidMinMax(Distributor):
    """The least peak max |τᵢ| within the limits and the inscribed pyramids: an LP through HiGHS.

    Registered as ``min-max-cones``. Its optimal face may hold many τ; the peak
    (``info['objective']``) is what is unique. Each instance is solved at unit scale.

    Parameters
    ----------
    facets : int
        Side facets of each pyramid (≥ 3, default 4).
    """

    capabilities = replace(PYRAMID_CAPABILITIES, unique_solution=False)

    def __init__(self, facets: int = DEFAULT_FACETS, *, rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        self.facets = validated_facets(facets)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        output = each_at_unit_scale(problem, self._warm_solver(problem), self.capabilities.limit_atol)
        peak = np.abs(output.torques).max(axis=1)
        output.per_instance.update(peak=peak, objective=peak)
        return output

    def _instance_fast_cones(self, n_actuators: int, task_dim: int, limits: Any, cones: Any):
        """One instance per call with its own cones: one HiGHS model kept warm between calls
        (:func:`pyramid_peak_fast`)."""
        capabilities = self.capabilities
        return pyramid_peak_fast(
            n_actuators, task_dim, limits, cones, self.facets, rcond=rank_threshold(n_actuators, task_dim, self.rcond),
            equilibrium_rtol=capabilities.equilibrium_rtol, limit_atol=capabilities.limit_atol,
        )  # fmt: skip

    def _warm_solver(self, problem: ForceProblem):
        """``solve_one`` for :func:`each_at_unit_scale`: one HiGHS model per batch (per count of pyramid rows), each
        instance's coefficients, bounds and right-hand sides set in place, so that each solve starts from the last basis.

        Only the coefficients that differ from the model's are changed: a
        pyramid row is zero outside its contact's actuators, so most of its
        entries never change.
        """
        import highspy

        n_actuators, task_dim = problem.n_actuators, problem.task_dim
        infinity, optimal = highspy.kHighsInf, highspy.HighsModelStatus.kOptimal
        models: dict[int, tuple[Any, Array, np.ndarray]] = {}
        columns = np.arange(n_actuators, dtype=np.int32)

        def model(count: int) -> tuple[Any, Array, np.ndarray]:
            if count not in models:  # the model, its coefficients of τ (all ones when built), and their row numbers
                first = task_dim + 2 * n_actuators  # the pyramid rows follow the equilibrium and peak rows
                rows = np.r_[np.arange(task_dim), first + np.arange(count)].astype(np.int32)
                models[count] = (pyramid_peak_model(n_actuators, task_dim, count), np.ones((rows.size, n_actuators)), rows)
            return models[count]

        def solve_one(single: ForceProblem) -> tuple[Array | None, int, str, Array | None]:
            pyramid, right = _linear_rows(single, self.facets)
            count = 0 if pyramid is None else pyramid.shape[1]
            highs, current, rows = model(count)
            wanted = single.gamma[0].T if pyramid is None else np.vstack([single.gamma[0].T, pyramid[0]])
            set_changed_coefficients(highs, rows, current, wanted)
            wrench = single.wrench[0].astype(np.float64)
            low = np.r_[wrench, np.full(count, -infinity)]
            high = np.r_[wrench, np.zeros(0) if right is None else right[0]]
            highs.changeRowsBounds(rows.size, rows, low, high)
            lower, upper = _bounds(single, 0)
            highs.changeColsBounds(
                n_actuators,
                columns,
                np.full(n_actuators, -infinity) if lower is None else np.where(np.isfinite(lower), lower, -infinity),
                np.full(n_actuators, infinity) if upper is None else np.where(np.isfinite(upper), upper, infinity),
            )
            highs.run()
            if highs.getModelStatus() == optimal:
                return np.array(highs.getSolution().col_value[:n_actuators]), Status.OK, "", None
            highs.clearSolver()  # no stale basis for the next instance
            return (None, *settle_unanswered(single, pyramid, right, 0))

        return solve_one

    def _one(self, single: ForceProblem) -> tuple[Array | None, int, str, Array | None]:
        """One instance through scipy's ``linprog`` (HiGHS): the reference that the warm model is tested against."""
        from scipy.optimize import linprog

        n_actuators = single.n_actuators
        rows, right = _linear_rows(single, self.facets)
        identity, ones = np.eye(n_actuators), np.ones((n_actuators, 1))
        inequality = np.vstack([np.hstack([identity, -ones]), np.hstack([-identity, -ones])])
        limit = np.zeros(2 * n_actuators)
        if rows is not None:
            inequality = np.vstack([inequality, np.hstack([rows[0], np.zeros((len(rows[0]), 1))])])
            limit = np.concatenate([limit, right[0]])
        cost = np.zeros(n_actuators + 1)
        cost[-1] = 1.0
        result = linprog(
            cost, A_ub=inequality, b_ub=limit, A_eq=np.hstack([single.gamma[0].T, np.zeros((single.task_dim, 1))]),
            b_eq=single.wrench[0], bounds=_variable_bounds(*_bounds(single, 0), n_actuators) + [(0, None)], method="highs",
        )  # fmt: skip
        if result.status == 0:
            return result.x[:-1], Status.OK, "", None
        return (None, *settle_unanswered(single, rows, right, 0))


def pyramid_peak_model(n_actuators: int, task_dim: int, pyramid_rows: int) -> Any:
    """:func:`~distributors.methods.baselines.min_max.peak_model` with ``pyramid_rows`` rows Gτ ≤ h after its own, whose
    coefficients and right-hand sides, like Γ's, w and the limits, the caller sets per instance."""
    import highspy

    highs = peak_model(n_actuators, task_dim)
    actuators = np.arange(n_actuators, dtype=np.int32)
    for _ in range(pyramid_rows):
        highs.addRow(-highspy.kHighsInf, 0.0, n_actuators, actuators, np.ones(n_actuators))
    return highs
