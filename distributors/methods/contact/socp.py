"""Torques within exact friction cones: the minimum-norm SOCP, through Clarabel directly and through cvxpy.

    min ½ τᵀτ   subject to   Γᵀτ = w (eq. 7),   lower ≤ τ ≤ upper,
                             n_k·A_k τ ≥ f_min,k,   ‖(t₁, t₂)ᵀ A_k τ‖ ≤ μ_k n_k·A_k τ   for each contact k.

Registered as ``socp`` (Clarabel, one solver per instance) and ``socp-cvxpy``.
Without cones the problem is the limits QP. Where Clarabel reports the
problem infeasible, its Farkas certificate z (Aᵀz = 0, bᵀz < 0, z in the dual
cone) is re-checked here from the problem data before the verdict is
INFEASIBLE (:func:`exact_certificate`); a certificate that does not check
leaves the instance FAILED.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from distributors.checks.verification import relative_limit_violations, unit_scales
from distributors.core.capabilities import Guarantees, Tolerances
from distributors.core.distribution import Status, blank_texts
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.errors import SolverNotAvailableError
from distributors.core.problem import Array, ForceProblem, rank_threshold
from distributors.geometry.cones import FrictionCones, torsion_rows
from distributors.kernels import contact as contact_kernels
from distributors.methods.contact.prepared import InstanceChecks, infeasible_answer, original_certificate
from distributors.prepared.call import ConeFastPath, InstanceLimits, InstanceResult

CERTIFICATE_RTOL = 1e-7
"""A certificate checks when ‖Aᵀz‖∞ ≤ this · ‖A‖∞‖z‖∞, bᵀz < −this · ‖b‖∞‖z‖∞ and z lies in the dual cone within it."""


def clarabel_module():
    try:
        import clarabel
    except ImportError as error:  # pragma: no cover - a declared dependency
        raise SolverNotAvailableError("the socp distributor needs clarabel: pip install clarabel") from error
    return clarabel


def conic_data(
    gamma: Array, wrench: Array, lower: Array | None, upper: Array | None, cones: FrictionCones | None, index: int
) -> tuple[Array, Array, list[tuple[str, int]]]:
    """Clarabel's A, b (A τ + s = b, s in K) for instance ``index``, and the cones as (kind, size), in Clarabel's order."""
    n_actuators = gamma.shape[1]
    rows, right, kinds = [gamma[index].T], [wrench[index]], [("zero", gamma.shape[2])]
    inequalities, bounds = [], []
    for bound, sign in ((upper, 1.0), (lower, -1.0)):
        if bound is not None:
            finite = np.flatnonzero(np.isfinite(bound[index]))
            inequalities.append(sign * np.eye(n_actuators)[finite])
            bounds.append(sign * bound[index][finite])
    soc_rows, soc_right = [], []
    if cones is not None:
        maps, normals, offsets = cones.force_maps[index], cones.normals[index], cones.offset_rows(index)
        first, second = (axis[index] for axis in cones.tangents())
        least, most = cones.least_normal(index), cones.largest_normal(index)
        for k in range(cones.count):
            # f = A τ + b: n·f ≥ f_min is −n·A τ ≤ n·b − f_min, and (μ n·f, t₁·f, t₂·f) ∈ SOC has s = b' − A' τ
            normal_row = normals[k] @ maps[k]
            inequalities.append(-normal_row[None])
            bounds.append(np.array([normals[k] @ offsets[k] - least[k]]))
            if most is not None and np.isfinite(most[k]):  # n·f ≤ f_max is n·A τ ≤ f_max − n·b
                inequalities.append(normal_row[None])
                bounds.append(np.array([most[k] - normals[k] @ offsets[k]]))
            soc_rows.append(-np.vstack([cones.friction[k] * normal_row, first[k] @ maps[k], second[k] @ maps[k]]))
            soc_right.append(np.array([cones.friction[k] * normals[k] @ offsets[k], first[k] @ offsets[k], second[k] @ offsets[k]]))
        twist, limit = torsion_rows(cones.subset(np.array([index])) if cones.torsion is not None else cones)
        if twist.shape[1]:  # soft fingers: |m_n| ≤ γ f_n, two half-spaces each
            inequalities.append(twist[0])
            bounds.append(limit[0])
    if inequalities:
        rows.append(np.vstack(inequalities))
        right.append(np.concatenate(bounds))
        kinds.append(("nonnegative", sum(len(b) for b in bounds)))
    for block, value in zip(soc_rows, soc_right):
        rows.append(block)
        right.append(value)
        kinds.append(("soc", 3))
    return np.vstack(rows), np.concatenate(right), kinds


@functools.lru_cache(maxsize=64)
def identity_csc(size: int) -> Any:
    """The identity (size × size) in CSC, made once per size (the solvers copy their data; none writes into it)."""
    from scipy import sparse

    return sparse.identity(size, format="csc")


def dense_to_csc(matrix: Array) -> Any:
    """``scipy.sparse.csc_matrix(matrix)`` built directly: the nonzeros column by column, rows ascending (the same
    arrays scipy gives, without the conversions through COO that cost more than a small solve)."""
    from scipy import sparse

    columns, rows = np.nonzero(matrix.T)
    counts = np.bincount(columns, minlength=matrix.shape[1])
    pointers = np.concatenate(([0], np.cumsum(counts))).astype(np.int32)
    return sparse.csc_matrix((matrix[rows, columns], rows.astype(np.int32), pointers), shape=matrix.shape)


def clarabel_cones(kinds: list[tuple[str, int]]) -> list[Any]:
    clarabel = clarabel_module()
    make = {"zero": clarabel.ZeroConeT, "nonnegative": clarabel.NonnegativeConeT, "soc": clarabel.SecondOrderConeT}
    return [make[kind](size) for kind, size in kinds if size > 0]


def certificate_checks(matrix: Array, right: Array, kinds: list[tuple[str, int]], certificate: Array) -> bool:
    """Whether z proves {τ : A τ + s = b, s ∈ K} empty: Aᵀz = 0, bᵀz < 0 and z ∈ K* (free, ≥ 0, SOC), to tolerance."""
    size = float(np.abs(certificate).max(initial=0.0))
    if not np.isfinite(certificate).all() or size == 0:
        return False
    scale = CERTIFICATE_RTOL * size
    if np.abs(matrix.T @ certificate).max(initial=0.0) > scale * max(float(np.abs(matrix).max(initial=0.0)), 1.0):
        return False
    if not right @ certificate < -scale * max(float(np.abs(right).max(initial=0.0)), 1e-300):
        return False
    start = 0
    for kind, length in kinds:
        part = certificate[start : start + length]
        start += length
        if kind == "nonnegative" and part.min(initial=0.0) < -scale:
            return False
        if kind == "soc" and part[0] < np.linalg.norm(part[1:]) - scale:
            return False
    return True


TOLERANCE = 1e-10
"""Clarabel's gap and feasibility tolerances (its defaults are 1e-8), as for the ``qp-clarabel`` backend."""


def clarabel_settings(feasibility: bool = False) -> Any:
    settings = clarabel_module().DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = TOLERANCE
    if feasibility:
        settings.max_iter = 200
    return settings


def exact_certificate(
    gamma: Array, wrench: Array, lower: Array | None, upper: Array | None, cones: FrictionCones | None, index: int
) -> Array | None:
    """A Farkas certificate z that instance ``index`` is infeasible with the exact cones (Clarabel's, re-checked here
    by :func:`certificate_checks`), or None if there is none."""
    from scipy import sparse

    matrix, right, kinds = conic_data(gamma, wrench, lower, upper, cones, index)
    n_actuators = gamma.shape[1]
    solver = clarabel_module().DefaultSolver(
        sparse.csc_matrix((n_actuators, n_actuators)), np.zeros(n_actuators), dense_to_csc(matrix), right,
        clarabel_cones(kinds), clarabel_settings(feasibility=True),
    )  # fmt: skip
    solution = solver.solve()
    if str(solution.status) not in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
        return None
    certificate = np.asarray(solution.z)
    return certificate if certificate_checks(matrix, right, kinds, certificate) else None


def _rescaled_certificate(single: ForceProblem, certificate: Array, scales: tuple[float, float]) -> Array | None:
    """A certificate of the unit-scaled instance as one of the instance itself (:func:`original_certificate`; None if
    their rows differ). It was checked on the scaled data, where the solver worked; a test checks the rescaled one on
    the data as given.
    """
    _, right, kinds = conic_data(single.gamma, single.wrench, single.lower, single.upper, single.cones, 0)
    if len(certificate) != len(right):  # a limit became infinite (or finite) at unit scale: the rows differ
        return None
    return original_certificate(certificate, kinds[0][1], scales)


def _times(offsets: Array | None, ratio: float) -> Array | None:
    return None if offsets is None else offsets * ratio


def _instance(values: Array | None, rows: slice) -> Array | None:
    """A (K,) or (N, K) per-contact field of the cones at one instance ``rows``, as (K,)."""
    return values if values is None or values.ndim == 1 else values[rows][0]


def unit_scaled(problem: ForceProblem) -> tuple[ForceProblem, float, tuple[float, float]]:
    """``problem`` brought to unit scale by one exact power-of-two pair (a, b) for the batch, b/a, and (a, b).

    τ of (Γ/a, w/b, limits·a/b, f_min·a/b) times b/a is τ of the problem (eq. 7 and the cones are homogeneous, and
    the least normal force scales with τ), so a solver sees numbers near 1 whatever the units. For one instance,
    this is what :func:`each_at_unit_scale` gives each of its instances (made there for the batch at once); the
    tests hold the two to each other.
    """
    gamma_scale, wrench_scale = (
        float(values[0]) if len(values) else 1.0 for values in unit_scales(problem.gamma, problem.wrench, "batch")
    )
    ratio = gamma_scale / wrench_scale
    cones = problem.cones
    if cones is not None:
        torsion = None if cones.torsion is None else cones.torsion.scaled(ratio)
        cones = FrictionCones(
            cones.force_maps, cones.normals, cones.friction, cones.min_normal * ratio, _times(cones.offsets, ratio), torsion,
            _times(cones.max_normal, ratio), cones.activation,
        )  # fmt: skip
    scaled = replace(
        problem,
        gamma=problem.gamma / gamma_scale,
        wrench=problem.wrench / wrench_scale,
        lower=None if problem.lower is None else problem.lower * ratio,
        upper=None if problem.upper is None else problem.upper * ratio,
        cones=cones,
    )
    return scaled, 1.0 / ratio, (gamma_scale, wrench_scale)


def _unit_scaled_instances(problem: ForceProblem):
    """(index, single, b/a, (a, b)) for each instance: what ``unit_scaled(problem.subset([index]))`` gives, to the bit,
    without building and checking two cone objects per instance (the checks held for the batch).

    Each of those two objects normalised the cone axes again, so the axes here are normalised twice more, for the
    whole batch at once; the scales are the per-instance powers of two of :func:`unit_scales`.
    """
    gamma_scales, wrench_scales = unit_scales(problem.gamma, problem.wrench, "instance")
    cones = problem.cones
    if cones is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            normals = cones.normals / np.linalg.norm(cones.normals, axis=2, keepdims=True)  # as subset() did
            normals = normals / np.linalg.norm(normals, axis=2, keepdims=True)  # as unit_scaled() did
    for index, (gamma_scale, wrench_scale) in enumerate(zip(gamma_scales.tolist(), wrench_scales.tolist())):
        ratio = gamma_scale / wrench_scale
        rows = slice(index, index + 1)
        single_cones = None
        if cones is not None:
            single_cones = FrictionCones.checked_already(
                cones.force_maps[rows], normals[rows], cones.friction, _instance(cones.min_normal, rows) * ratio,
                None if cones.offsets is None else cones.offsets[rows] * ratio,
                None if cones.torsion is None else cones.torsion.rows(rows).scaled(ratio),
                _times(_instance(cones.max_normal, rows), ratio), _instance(cones.activation, rows),
            )  # fmt: skip
        single = replace(
            problem,
            gamma=problem.gamma[rows] / gamma_scale,
            wrench=problem.wrench[rows] / wrench_scale,
            lower=None if problem.lower is None else problem.lower[rows] * ratio,
            upper=None if problem.upper is None else problem.upper[rows] * ratio,
            valid=problem.valid[rows],
            positions=problem.flat_index[rows],
            cones=single_cones,
        )
        yield index, single, 1.0 / ratio, (gamma_scale, wrench_scale)


def each_at_unit_scale(problem: ForceProblem, solve_one, limit_atol: float = 1e-7, *, with_factor: bool = False) -> SolveOutput:
    """``solve_one`` on each instance brought to its own unit scale (:func:`unit_scaled`), in order.

    ``solve_one(single)`` takes a one-instance problem and returns (τ or None, status, message, certificate or None);
    with ``with_factor``, ``solve_one(single, factor)`` also gets b/a, the factor that brings its τ back to the
    problem's units (a method that carries τ from one instance to the next needs it).
    τ is scaled back here, and is FAILED if it leaves a limit by more than ``limit_atol`` of the limit's scale; an
    INFEASIBLE instance's certificate is turned into one of the instance itself (:func:`_rescaled_certificate`).
    ``info['certificate']`` holds it (NaN-padded, one row per instance; the rows follow :func:`conic_data`).
    Scaling each instance alone keeps a batched call equal to per-instance calls.
    """
    size, n_actuators = problem.size, problem.n_actuators
    torques = np.full((size, n_actuators), np.nan)
    status = np.full(size, Status.FAILED, dtype=np.int8)
    messages = blank_texts(size)
    certificates: dict[int, Array] = {}
    found_at = np.zeros(size, dtype=bool)
    for index, single, factor, scales in _unit_scaled_instances(problem):
        found, status[index], messages[index], certificate = solve_one(single, factor) if with_factor else solve_one(single)
        if found is not None:
            torques[index] = np.asarray(found) * factor
            found_at[index] = True
        if status[index] == Status.INFEASIBLE:
            instance = problem.subset(np.array([index]))
            original = None if certificate is None else _rescaled_certificate(instance, certificate, scales)
            if original is None:
                status[index], messages[index] = Status.FAILED, "failed: the solver's infeasibility certificate does not check"
            else:
                certificates[index] = original
    index = np.flatnonzero(found_at)  # the solver's "solved" is re-checked, not trusted: all answers at once
    bounds = [None if bound is None else bound[index] for bound in (problem.lower, problem.upper)]
    excess = relative_limit_violations(torques[index], *bounds)
    for k, amount in zip(index[~(excess <= limit_atol)], excess[~(excess <= limit_atol)]):
        torques[k], status[k] = np.nan, Status.FAILED
        messages[k] = f"failed: the solver's answer leaves a limit by {amount:.3g} of its scale"
    per_instance = {}
    if certificates:
        width = max(len(z) for z in certificates.values())
        table = np.full((size, width), np.nan)
        for index, certificate in certificates.items():
            table[index, : len(certificate)] = certificate
        per_instance["certificate"] = table
    return SolveOutput(torques=torques, status=status, messages=messages, per_instance=per_instance)


CVXPY_SETTINGS = {"tol_gap_abs": TOLERANCE, "tol_gap_rel": TOLERANCE, "tol_feas": TOLERANCE}

INFEASIBLE_MESSAGE = "infeasible: the limits and friction cones cannot balance w (Farkas certificate re-checked)"


# --- the prepared call: a kept Clarabel solver -----------------------------------------------------------------------------------


class ConicRows:
    """Clarabel's A, b (A x + s = b, s ∈ K) of one unit-scaled instance, written into kept buffers: equilibrium; upper
    and lower limits, each contact's least normal force, the soft fingers' torsion, and (``ceilings``: cones with
    largest normal forces) each contact's largest normal force; then one second-order cone per contact.

    The rows are those of :func:`~distributors.methods.contact.socp.conic_data`, in its order but for the ceilings,
    which it interleaves with the floors and leaves out where f_max is infinite. Here each contact keeps its ceiling
    row, which is 0 ≤ 1 where f_max is infinite or the contact's map is zero (always met): one layout for a whole path
    whose bounds change from point to point."""

    def __init__(self, n_actuators: int, task_dim: int, limits: InstanceLimits, cones: FrictionCones) -> None:
        self.upper_index = np.flatnonzero(np.isfinite(limits.upper))
        self.lower_index = np.flatnonzero(np.isfinite(limits.lower))
        self.limits = limits
        count = cones.count
        twist = 0 if cones.torsion is None else 2 * int((cones.torsion.coefficients > 0).sum())
        self.ceilings = cones.max_normal is not None
        self.task_dim, self.count = task_dim, count
        bounds = self.upper_index.size + self.lower_index.size
        self.linear = bounds + count + twist + (count if self.ceilings else 0)
        rows = task_dim + self.linear + 3 * count
        self.matrix, self.right = np.zeros((rows, n_actuators)), np.zeros(rows)
        start = task_dim
        for index, sign in ((self.upper_index, 1.0), (self.lower_index, -1.0)):
            self.matrix[start + np.arange(index.size), index] = sign
            start += index.size
        self.normal_start, self.twist_start, self.soc_start = start, start + count, task_dim + self.linear
        self.ceiling_start = self.twist_start + twist
        self.unbounded = np.full(count, np.inf)
        self.kinds = [("zero", task_dim), ("nonnegative", self.linear)] + [("soc", 3)] * count
        if self.linear == 0:
            self.kinds.pop(1)
        self.axes = np.empty((count, 3, 3))

    def fill(
        self, gamma: Array, wrench: Array, cones: FrictionCones, offsets: Array, rcond: float, work: Array, scales: Array
    ) -> bool:
        """A, b of this instance at unit scale (Γ/a, w/b, limits·a/b, f_min·a/b, offsets·a/b), with (a, b) into
        ``scales``, compiled (:func:`~distributors.kernels.contact.conic_inputs`; the soft fingers' torsion rows
        through numpy); False where the instance is not certified (numbers not finite, Γ near rank deficiency)."""
        limits = self.limits
        if cones.torsion is not None and not cones.usable()[0]:
            return False
        certified = contact_kernels.conic_inputs(
            gamma, wrench, rcond, work, self.upper_index, limits.upper, self.lower_index, limits.lower,
            cones.force_maps[0], cones.normals[0], offsets, cones.friction, cones.least_normal(0), self.axes,
            self.normal_start, self.soc_start, self.matrix, self.right, scales,
        )  # fmt: skip
        if certified and cones.torsion is not None and self.ceiling_start > self.twist_start:
            twist, limit = torsion_rows(cones.scaled(scales[0] / scales[1]))
            self.matrix[self.twist_start : self.ceiling_start] = twist[0]
            self.right[self.twist_start : self.ceiling_start] = limit[0]
        if certified and self.ceilings:
            self.fill_ceilings(cones, offsets, scales[0] / scales[1])
        return certified

    def fill_ceilings(self, cones: FrictionCones, offsets: Array, ratio: float) -> None:
        """n·A x ≤ (f_max − n·b)·a/b per contact (its floor row negated), or 0 ≤ 1 where f_max is infinite, absent, or
        the contact's row is zero (so that the row is always met and never sits on the cone's boundary), compiled
        (:func:`~distributors.kernels.contact.conic_ceilings`)."""
        most = cones.largest_normal(0)
        contact_kernels.conic_ceilings(
            self.matrix, self.right, self.normal_start, self.ceiling_start, cones.normals[0], offsets,
            self.unbounded if most is None else most, ratio,
        )  # fmt: skip


def socp_fast(
    n_actuators: int,
    task_dim: int,
    limits: InstanceLimits,
    cones: FrictionCones,
    *,
    rcond: float,
    equilibrium_rtol: float,
    limit_atol: float,
    objective: Callable[[FrictionCones, float], tuple[Array, Array]] | None = None,
) -> ConeFastPath:
    """The prepared call of ``socp`` for contacts of the layout of ``cones`` (see the module docstring).

    ``objective(cones, ratio)``, where given, is the instance's ½xᵀPx + qᵀx at unit scale (x = τ·``ratio``): (P, q),
    P symmetric r × r. The kept solver then holds P's whole upper triangle (its zeros kept) and takes P and q with
    the rows at each call; without it P = I, q = 0 (the minimum norm)."""
    from scipy import sparse

    clarabel = clarabel_module()
    if objective is not None:  # P's upper triangle in Clarabel's (CSC) order: column by column, rows ascending
        upper_columns, upper_rows = np.nonzero(np.triu(np.ones((n_actuators, n_actuators))).T)
        upper_pointers = np.concatenate(([0], np.cumsum(np.bincount(upper_columns, minlength=n_actuators)))).astype(np.int64)
    rows = ConicRows(n_actuators, task_dim, limits, cones)
    checks = InstanceChecks(n_actuators, cones.count, limits, equilibrium_rtol, limit_atol)
    settings = clarabel_settings()
    settings.presolve_enable = False  # data updates need the problem as given
    settings.input_sparse_dropzeros = False
    cone_list = clarabel_cones(rows.kinds)
    work, scales = np.empty((task_dim, task_dim)), np.empty(2)
    state: dict[str, Any] = {"solver": None, "pattern": None}

    def build(pattern: np.ndarray) -> None:
        columns, row_of = np.nonzero(pattern.T)
        pointers = np.concatenate(([0], np.cumsum(np.bincount(columns, minlength=n_actuators)))).astype(np.int64)
        values = rows.matrix.T[pattern.T]
        matrix = sparse.csc_matrix((values, row_of.astype(np.int64), pointers), shape=pattern.shape)
        if objective is None:
            cost, linear = identity_csc(n_actuators), np.zeros(n_actuators)
        else:
            hessian, linear = state["objective"]
            shape = (n_actuators, n_actuators)
            cost = sparse.csc_matrix((hessian[upper_rows, upper_columns], upper_rows.astype(np.int64), upper_pointers), shape=shape)
        state["solver"] = clarabel.DefaultSolver(cost, linear, matrix, rows.right.copy(), cone_list, settings)
        state["pattern"], state["transposed"] = pattern, pattern.T.copy()

    def fast(gamma: Array, wrench: Array, instance_cones: FrictionCones) -> InstanceResult | None:
        if not rows.fill(gamma, wrench, instance_cones, checks.offsets(instance_cones), rcond, work, scales):
            return None
        gamma_scale, wrench_scale = scales.tolist()
        pattern = state["pattern"]
        nonzero = rows.matrix != 0.0
        extra: dict[str, Any] = {}
        if objective is not None:
            hessian, linear = state["objective"] = objective(instance_cones, gamma_scale / wrench_scale)
            extra = {"P": hessian[upper_rows, upper_columns], "q": linear}
        try:
            if pattern is None or (nonzero & ~pattern).any():
                build(nonzero if pattern is None else nonzero | pattern)
            else:
                state["solver"].update(A=rows.matrix.T[state["transposed"]], b=rows.right, **extra)
            solution = state["solver"].solve()
        except Exception:  # noqa: BLE001 - distribute keeps the solver's error as the instance's message
            state["pattern"] = None
            return None
        said = str(solution.status)
        if said in ("Solved", "AlmostSolved"):
            return checks.ok(gamma, wrench, np.asarray(solution.x), wrench_scale / gamma_scale, instance_cones)
        if said in ("PrimalInfeasible", "AlmostPrimalInfeasible") and not rows.ceilings:  # a ceiling's row is not
            certificate = np.asarray(solution.z)  # one of the instance's own data where it is 0 ≤ 1: distribute decides
            if certificate_checks(rows.matrix, rows.right, rows.kinds, certificate):
                return infeasible_answer(certificate, INFEASIBLE_MESSAGE, task_dim, gamma_scale, wrench_scale, n_actuators)
        return None

    fast.normal_bounds = True  # type: ignore[attr-defined]  # it takes the instance's own f_min and f_max
    return fast


class ConeSOCP(Distributor):
    """Minimum-norm torques within the limits and the exact friction cones, one Clarabel solve per instance.

    Registered as ``socp``. ``OK`` answers are re-checked for equilibrium,
    limits and cones by :meth:`Distributor.distribute`; ``INFEASIBLE`` carries
    a re-checked Farkas certificate. Each instance is solved at unit scale.

    Parameters
    ----------
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).
    """

    capabilities = Capabilities(
        guarantees=Guarantees(
            lower_bound_of="norm2",
            honours_limits=True,
            honours_cones=True,
            balances_wrench=True,
            deterministic=True,
            unique_solution=True,
            complete=True,
        ),
        tolerances=Tolerances(equilibrium_rtol=1e-7, limit_atol=1e-7),
        family="baseline",
    )

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        return each_at_unit_scale(problem, self._one, self.capabilities.limit_atol)

    def _instance_fast_cones(self, n_actuators: int, task_dim: int, limits: Any, cones: FrictionCones):
        """One instance per call with its own cones: a kept Clarabel solver updated in place
        (:func:`socp_fast`)."""
        capabilities = self.capabilities
        return socp_fast(
            n_actuators, task_dim, limits, cones, rcond=rank_threshold(n_actuators, task_dim, self.rcond),
            equilibrium_rtol=capabilities.equilibrium_rtol, limit_atol=capabilities.limit_atol,
        )  # fmt: skip

    def _one(self, single: ForceProblem) -> tuple[Array | None, int, str, Array | None]:
        return conic_answer(single)


def conic_answer(
    single: ForceProblem, hessian: Array | None = None, linear: Array | None = None
) -> tuple[Array | None, int, str, Array | None]:
    """One instance of :class:`ConeSOCP`'s constraints with the objective ½ τᵀPτ + qᵀτ (default P = I, q = 0), through
    one Clarabel solve: (τ or None, status, message, the checked Farkas certificate or None)."""
    n_actuators = single.n_actuators
    matrix, right, kinds = conic_data(single.gamma, single.wrench, single.lower, single.upper, single.cones, 0)
    objective = identity_csc(n_actuators) if hessian is None else dense_to_csc(np.triu(hessian))
    solver = clarabel_module().DefaultSolver(
        objective, np.zeros(n_actuators) if linear is None else linear, dense_to_csc(matrix), right,
        clarabel_cones(kinds), clarabel_settings(),
    )  # fmt: skip
    solution = solver.solve()
    said = str(solution.status)
    if said in ("Solved", "AlmostSolved"):
        return np.asarray(solution.x), Status.OK, "", None
    if "Infeasible" in said and certificate_checks(matrix, right, kinds, np.asarray(solution.z)):
        return None, Status.INFEASIBLE, INFEASIBLE_MESSAGE, np.asarray(solution.z)
    suffix = " (its certificate does not check)" if "Infeasible" in said else ""
    return None, Status.FAILED, f"clarabel: {said}{suffix}", None


class CvxpyConeSOCP(Distributor):
    """The SOCP of :class:`ConeSOCP` through cvxpy (``cp.SOC``), per instance; registered as ``socp-cvxpy``.

    Where cvxpy says infeasible, the verdict is INFEASIBLE only if the exact
    problem's certificate checks (:func:`exact_certificate`), else FAILED.

    Parameters
    ----------
    solver : str
        A cvxpy solver that takes second-order cones (default 'CLARABEL'; 'SCS', 'ECOS' where installed).
    """

    capabilities = replace(ConeSOCP.capabilities, cost="slow")

    def __init__(self, solver: str = "CLARABEL", *, rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        self.solver = str(solver)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        import cvxpy as cp

        if self.solver not in cp.installed_solvers():
            raise SolverNotAvailableError(f"cvxpy solver {self.solver!r} is not installed; installed: {cp.installed_solvers()}")
        return each_at_unit_scale(problem, self._one, self.capabilities.limit_atol)

    def _one(self, single: ForceProblem) -> tuple[Array | None, int, str, Array | None]:
        import cvxpy as cp

        tau = cp.Variable(single.n_actuators)
        constraints = [single.gamma[0].T @ tau == single.wrench[0]]
        for bound, upper_side in ((single.upper, True), (single.lower, False)):
            if bound is not None and np.isfinite(bound[0]).any():
                finite = np.flatnonzero(np.isfinite(bound[0]))
                constraints.append(tau[finite] <= bound[0][finite] if upper_side else tau[finite] >= bound[0][finite])
        cones = single.cones
        if cones is not None:
            first, second = cones.tangents()
            for k in range(cones.count):
                force = cones.force_maps[0, k] @ tau + cones.offset_rows(0)[k]
                normal = cones.normals[0, k] @ force
                tangential = cp.hstack([first[0, k] @ force, second[0, k] @ force])
                constraints += [normal >= cones.least_normal(0)[k], cp.SOC(cones.friction[k] * normal, tangential)]
                most = cones.largest_normal(0)
                if most is not None and np.isfinite(most[k]):
                    constraints.append(normal <= most[k])
                if cones.torsion is not None and cones.torsion.coefficients[k] > 0:  # a soft finger: |m_n| ≤ γ f_n
                    offset = 0.0 if cones.torsion.offsets is None else cones.torsion.offsets[0, k]
                    moment = cones.torsion.maps[0, k] @ tau + offset
                    constraints.append(cp.abs(moment) <= cones.torsion.coefficients[k] * normal)
        program = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(tau)), constraints)
        try:
            with warnings.catch_warnings():  # an inaccurate optimum is judged below and re-checked like every answer
                warnings.filterwarnings("ignore", message="Solution may be inaccurate", category=UserWarning)
                program.solve(solver=self.solver, **(CVXPY_SETTINGS if self.solver == "CLARABEL" else {}))
        except cp.error.SolverError as error:
            return None, Status.FAILED, f"cvxpy: {error}", None
        if program.status in ("optimal", "optimal_inaccurate") and tau.value is not None:
            return tau.value, Status.OK, "", None
        if program.status in ("infeasible", "infeasible_inaccurate"):
            certificate = exact_certificate(single.gamma, single.wrench, single.lower, single.upper, cones, 0)
            if certificate is not None:
                return None, Status.INFEASIBLE, INFEASIBLE_MESSAGE, certificate
        return None, Status.FAILED, f"cvxpy: {program.status}", None
