"""The cable-robot field's closed-form tension distributors, beside the paper's methods.

Cables only pull and their tensions must stay in [t_min, t_max]: every method
here needs finite bounds on every actuator (``needs_bounds``), and works on any
box, so it applies to motors with |τᵢ| ≤ τ_max too. Γ is the structure matrix
transposed: its rows are the cables' unit wrenches, Γᵀτ = w (eq. 7 of Kumar &
Gardner 1990).

- :class:`ClosedForm` — Pott, Bruckmann & Mikelsons (2009);
- :class:`ImprovedClosedForm` — Pott (2014);
- :class:`Puncture` — from the minimum-norm τ along the null-space projection of
  the interval's middle.

Where a method's answer leaves the bounds, it fails and says so: the instance
is ``INFEASIBLE`` when a facet of the available-wrench zonotope proves that no
tension in the bounds balances w (:func:`settle_failures`), else ``FAILED``
with the method's reason and the note that the problem is feasible.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.checks.verification import infeasible_by_lp
from distributors.core.capabilities import Guarantees, Needs, Performance
from distributors.core.distribution import Status, blank_texts
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.problem import Array, ForceProblem
from distributors.geometry.zonotope import MAX_NORMALS, normal_count, outside_zonotope

BOUND_RTOL = 1e-9
"""A tension counts as within a bound up to this times :func:`allowance_scales` (relative: the tests scale problems)."""


def allowance_scales(torques: Array, bound: Array) -> Array:
    """max(|bound_i|, max_j |τ_j|) per tension: round-off in τ grows with the whole answer, and each bound is its own.

    No floor at 1, so that scaling a problem scales its tolerances, and no bound
    of another actuator: a huge upper bound on one cable must not loosen the
    check of another's lower bound.
    """
    with np.errstate(invalid="ignore"):
        size = np.nan_to_num(np.abs(torques), nan=0.0).max(axis=1, keepdims=True)
    return np.maximum(np.abs(bound), size)


TENSION_CAPABILITIES = Capabilities(
    needs=Needs(needs_bounds=True),
    guarantees=Guarantees(honours_limits=True, balances_wrench=True, deterministic=True, unique_solution=True),
    # not `closed_form`: that flag marks the unbounded closed forms with compiled d = 2 twins, which these are not
    performance=Performance(cost="batch"),
    family="tension distribution",
)
"""What the three closed-form tension methods declare: they honour the bounds, need them, and may miss a feasible τ."""


def bounded_instances(problem: ForceProblem) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.object_]]:
    """Which instances have finite lower and upper bounds on every actuator, and why the others are INVALID."""
    messages = blank_texts(problem.size)
    if problem.lower is None or problem.upper is None:
        messages.fill("needs finite lower and upper limits on every actuator; got none on one side")
        return np.zeros(problem.size, dtype=bool), messages
    finite = np.isfinite(problem.lower) & np.isfinite(problem.upper)
    bounded = finite.all(axis=1)
    for k in np.flatnonzero(~bounded):
        actuator = int(np.flatnonzero(~finite[k])[0])
        messages[k] = (
            f"needs finite lower and upper limits on every actuator; actuator {actuator + 1} has "
            f"[{problem.lower[k, actuator]:g}, {problem.upper[k, actuator]:g}]"
        )
    return bounded, messages


def within_bounds(torques: Array, lower: Array, upper: Array) -> npt.NDArray[np.bool_]:
    """Every tension within its bounds, up to :data:`BOUND_RTOL` · :func:`allowance_scales` (NaN counts as outside)."""
    slack_low = (torques - lower) >= -BOUND_RTOL * allowance_scales(torques, lower)
    slack_high = (upper - torques) >= -BOUND_RTOL * allowance_scales(torques, upper)
    return (slack_low & slack_high).all(axis=1)


INFEASIBLE_MESSAGE = "the bounds cannot balance the wrench (a facet of the available-wrench zonotope separates it)"

FEASIBLE_MESSAGE = "the problem is feasible (a τ within the bounds balances w, re-checked)"
"""What a failed instance's message adds where a witness shows the bounds can balance w (min-max's τ in ``distribute``,
the limits QP's in a prepared call): the method failed, not the problem."""


def proven_infeasible(problem: ForceProblem) -> npt.NDArray[np.bool_]:
    """Where no tension within the (finite) bounds balances w: a zonotope facet, or a feasibility LP for large C(r, d − 1).

    With :data:`WITNESS_FROM_NORMALS` candidate facets or more, instances that :func:`feasible_by_witness` proves
    feasible are not searched: a facet cannot separate a w that a tension within the bounds balances, and the search
    costs C(r, d − 1) factorisations per instance (792 at (12, 6): 80× the witness there, 18× at (9, 6), 1.3× at
    (8, 6); at (4, 2) the four facets cost a third of it).
    """
    proven = np.zeros(problem.size, dtype=bool)
    index = np.arange(problem.size)
    if problem.size and normal_count(problem.n_actuators, problem.task_dim) >= WITNESS_FROM_NORMALS:
        index = np.flatnonzero(~feasible_by_witness(problem))
    if index.size == 0:
        return proven
    undecided = problem if index.size == problem.size else problem.subset(index)
    if normal_count(problem.n_actuators, problem.task_dim) <= MAX_NORMALS:
        proven[index] = outside_zonotope(undecided.gamma, undecided.wrench, undecided.lower, undecided.upper)
        return proven
    proven[index] = infeasible_by_lp(undecided.gamma, undecided.wrench, undecided.lower, undecided.upper)
    return proven


WITNESS_FROM_NORMALS = 32
"""From this many candidate facet normals C(r, d − 1) on, a feasibility witness is tried before the facets."""

WITNESS_RTOL = 1e-12
"""A witness counts where ‖Γᵀτ − w‖∞ ≤ this × (‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼ τᵢ|): a thousandth of the facet test's allowance."""


def feasible_by_witness(problem: ForceProblem) -> npt.NDArray[np.bool_]:
    """Where the τ nearest the middle of the bounds that balances w (Pott's closed form) lies within them, exactly.

    Such a τ proves the instance feasible. Elsewhere nothing is decided (most of a feasible workspace is witnessed).
    An exactly singular ΓᵀΓ gives no witness.
    """
    gamma, wrench, lower, upper = problem.gamma, problem.wrench, problem.lower, problem.upper
    normal = np.einsum("nrd,nre->nde", gamma, gamma)
    with np.errstate(all="ignore"):
        singular = np.linalg.slogdet(normal)[0] == 0  # exactly the matrices that np.linalg.solve refuses
        normal[singular] = np.eye(problem.task_dim)
        tau = closed_form(gamma, wrench, middle(problem), normal)
        residual = np.abs(np.einsum("nrd,nr->nd", gamma, tau) - wrench).max(axis=1)
        scale = np.abs(wrench).max(axis=1) + np.abs(gamma * tau[..., None]).sum(axis=1).max(axis=1)
        balanced = residual <= WITNESS_RTOL * scale
        inside = ((tau >= lower) & (tau <= upper)).all(axis=1)
    return inside & balanced & ~singular


def settle_failures(problem: ForceProblem, failed: npt.NDArray[np.bool_], reason: npt.NDArray[np.object_] | str) -> tuple:
    """Statuses and messages for instances a method could not solve: INFEASIBLE where proven, else FAILED.

    The proof is a facet of the zonotope of available wrenches that separates
    w (:func:`distributors.geometry.zonotope.outside_zonotope`), or a feasibility LP
    when C(r, d − 1) is too large to enumerate (:func:`proven_infeasible`).
    """
    status = np.where(failed, Status.FAILED, Status.OK).astype(np.int8)
    messages = blank_texts(problem.size)
    index = np.flatnonzero(failed)
    if index.size == 0:
        return status, messages
    reasons = np.broadcast_to(np.asarray(reason, dtype=object), (problem.size,))
    proven = proven_infeasible(problem.subset(index))
    open_index = index[~proven]
    witnessed = feasible_by_peak_lp(problem.subset(open_index)) if open_index.size else np.zeros(0, dtype=bool)
    found = dict(zip(open_index.tolist(), witnessed.tolist()))
    for k, is_proven in zip(index, proven):
        if is_proven:
            status[k] = Status.INFEASIBLE
            messages[k] = INFEASIBLE_MESSAGE
        elif found[int(k)]:
            messages[k] = f"{reasons[k]}; {FEASIBLE_MESSAGE}"
        else:  # neither proof: say so, rather than claim either
            messages[k] = f"{reasons[k]}; feasibility not decided (no separating facet was proven, and no τ was found)"
    return status, messages


def feasible_by_peak_lp(problem: ForceProblem) -> npt.NDArray[np.bool_]:
    """Where a τ within the bounds that balances w is found and re-checked (``min-max``'s OK answers): a feasibility
    claim needs this witness; a facet test that separates nothing only says no proof of infeasibility was found."""
    from distributors.methods.baselines.min_max import MinimumPeak

    found = MinimumPeak().distribute(problem.gamma, problem.wrench, problem.lower, problem.upper)
    return np.asarray(found.status == Status.OK).reshape(-1)


class BoundedMethod(Distributor):
    """The shared frame: INVALID without bounds, the method on the rest, failures settled by certificates."""

    certify_first: bool = False
    """Iterative methods: settle the provably infeasible instances before running the method on the others."""

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        bounded, invalid_messages = bounded_instances(problem)
        torques = np.full((problem.size, problem.n_actuators), np.nan)
        status = np.full(problem.size, Status.INVALID, dtype=np.int8)
        messages = invalid_messages
        index = np.flatnonzero(bounded)
        if self.certify_first and index.size:
            proven = proven_infeasible(problem.subset(index))
            status[index[proven]] = Status.INFEASIBLE
            messages[index[proven]] = INFEASIBLE_MESSAGE
            index = index[~proven]
        if index.size:
            sub = problem.subset(index)
            found, reasons = self._tensions(sub)
            ok = within_bounds(found, sub.lower, sub.upper) & np.isfinite(found).all(axis=1)
            sub_status, sub_messages = settle_failures(sub, ~ok, reasons)
            torques[index] = np.where(ok[:, None], found, np.nan)
            status[index], messages[index] = sub_status, sub_messages
        return SolveOutput(torques=torques, status=status, messages=messages)

    def _tensions(self, problem: ForceProblem) -> tuple[Array, npt.NDArray[np.object_]]:
        """τ for every instance (NaN or out of bounds where the method fails), and each failure's reason."""
        raise NotImplementedError

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: Any):
        """One instance per call (:meth:`prepare`): :func:`tensions_fast`, the method's own :meth:`_tensions` on the
        instance, where every bound is finite."""
        if not (np.isfinite(limits.lower).all() and np.isfinite(limits.upper).all()):
            return None  # distribute says which bound is missing (INVALID)
        return tensions_fast(self, n_actuators, task_dim, limits)


def middle(problem: ForceProblem) -> Array:
    """τ_m = (t_min + t_max)/2 per cable, shape (N, r)."""
    return 0.5 * (problem.lower + problem.upper)


def closed_form(gamma: Array, wrench: Array, reference: Array, normal: Array | None = None) -> Array:
    """τ = τ_ref + Γ(ΓᵀΓ)⁻¹(w − Γᵀτ_ref): the τ nearest τ_ref (in 2-norm) that balances w (``normal``: ΓᵀΓ, if the
    caller has it)."""
    normal = np.einsum("nrd,nre->nde", gamma, gamma) if normal is None else normal
    defect = wrench - np.einsum("nrd,nr->nd", gamma, reference)
    return reference + np.einsum("nrd,nd->nr", gamma, np.linalg.solve(normal, defect[..., None])[..., 0])


class ClosedForm(BoundedMethod):
    """Pott, Bruckmann & Mikelsons (2009): τ = τ_m + Γ(ΓᵀΓ)⁻¹(w − Γᵀτ_m), τ_m the middle of the bounds.

    The τ nearest the middle of the tension interval that balances w (eq. 7).
    It is continuous and costs one d × d solve, but it ignores the bounds:
    where it leaves them the method fails. Registered as ``cable-closed-form``.

    Reference: A. Pott, T. Bruckmann, L. Mikelsons, "Closed-form force
    distribution for parallel wire robots", Computational Kinematics, 2009.
    """

    capabilities = TENSION_CAPABILITIES

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: Any):
        """One instance per call (:meth:`prepare`): :func:`closed_form_fast`, where every bound is finite."""
        if not (np.isfinite(limits.lower).all() and np.isfinite(limits.upper).all()):
            return None  # distribute says which bound is missing (INVALID)
        return closed_form_fast(task_dim, limits, self.capabilities.equilibrium_rtol)

    def _tensions(self, problem: ForceProblem) -> tuple[Array, npt.NDArray[np.object_]]:
        tensions = closed_form(problem.gamma, problem.wrench, middle(problem))
        return tensions, np.full(problem.size, CLOSED_FORM_REASON, dtype=object)


CLOSED_FORM_REASON = "the closed form leaves the bounds"


def method_failed(torques: Array, lower: Array, upper: Array) -> bool:
    """Whether a method's τ of one instance is what ``distribute`` settles as its failure: outside the bounds (as
    :func:`within_bounds` has them, by its compiled twin) or not finite."""
    from distributors.kernels.tension.bounds import within_one

    return not within_one(torques, lower, upper, BOUND_RTOL)


def checked_tensions(
    gamma: Array, wrench: Array, torques: Array, lower: Array, upper: Array, rtol: float, *, inside: bool | None = None
) -> tuple[float, float, float] | None:
    """(residual, relative residual, limit violation) of τ where ``distribute`` would call it OK: every tension within
    its bounds (:func:`within_bounds`, which counts NaN as outside; ``inside`` where the caller has checked it), and
    the relative equilibrium residual (eq. 7, by the compiled :func:`~distributors.kernels.instance.answer_checks`) at
    most ``rtol``; else None."""
    from distributors.kernels.instance import answer_checks

    if not (within_bounds(torques[None], lower[None], upper[None])[0] if inside is None else inside):
        return None
    numbers = np.empty(6)
    answer_checks(gamma, wrench, lower, upper, torques, 1.0, torques, numbers)
    _, residual, relative, violation, _, _ = numbers.tolist()
    return (residual, relative, violation) if relative <= rtol else None


def failure_fast(n_actuators: int, task_dim: int, limits: Any) -> Any:
    """``settle(gamma, wrench, reason)`` for one instance the method failed on (its τ outside the bounds, or none), as
    ``distribute``'s :func:`settle_failures` settles it: INFEASIBLE where a facet of the available-wrench zonotope
    separates w (the compiled test ``distribute`` runs, :func:`~distributors.geometry.zonotope.outside_zonotope`, its
    row sets made once); else FAILED with the reason and :data:`FEASIBLE_MESSAGE` where the limits QP's warm daqp
    model (:func:`~distributors.methods.baselines.qp_prepared.qp_fast`, every answer checked) finds a τ within the
    bounds; else None (``distribute`` decides, by its LP where C(r, d − 1) is too large to enumerate)."""
    from distributors.geometry.zonotope import instance_outside_test
    from distributors.methods.baselines.qp_prepared import qp_fast
    from distributors.prepared.call import InstanceResult

    nan = float("nan")
    outside = instance_outside_test(n_actuators, task_dim)
    lower, upper = np.array(limits.lower), np.array(limits.upper)
    from distributors.methods.baselines.qp import QuadraticProgram

    held = QuadraticProgram("daqp").capabilities  # the witness is an answer qp-daqp would give, checked as it checks
    witness = qp_fast(
        "daqp", np.ones(n_actuators), task_dim, limits, rcond=None, equilibrium_rtol=held.equilibrium_rtol,
        limit_atol=held.limit_atol, time_limit=None,
    ).settle  # fmt: skip

    def settle(gamma: Array, wrench: Array, reason: str) -> Any:
        if outside is not None and outside(gamma, wrench, lower, upper):
            return InstanceResult(np.full(n_actuators, nan), Status.INFEASIBLE, nan, nan, nan, INFEASIBLE_MESSAGE)
        if witness(gamma, wrench) is True:  # None: daqp says infeasible (but no facet proves it: distribute decides)
            return InstanceResult(np.full(n_actuators, nan), Status.FAILED, nan, nan, nan, f"{reason}; {FEASIBLE_MESSAGE}")
        return None

    return settle


def tensions_fast(method: BoundedMethod, n_actuators: int, task_dim: int, limits: Any) -> Any:
    """The prepared call's fast path of a tension method: Γ's rank certified as ``distribute``'s fast paths do
    (:func:`~distributors.kernels.instance.unit_scale_certified`), the method's :meth:`~BoundedMethod._tensions` (its
    compiled core) on a one-instance problem made once and refilled, and :func:`checked_tensions`. An instance the
    method fails on is settled as ``distribute`` settles it (:func:`failure_fast`); what neither decides goes to
    ``distribute``."""
    from dataclasses import replace

    from distributors.core.problem import prepare_problem, rank_threshold
    from distributors.kernels.instance import unit_scale_certified
    from distributors.prepared.call import InstanceResult

    lower, upper = np.array(limits.lower), np.array(limits.upper)
    template = prepare_problem(np.zeros((n_actuators, task_dim)), np.zeros(task_dim), lower, upper)
    template = replace(template, lower=lower[None], upper=upper[None], batch_shape=(1,))
    rcond, rtol = rank_threshold(n_actuators, task_dim, method.rcond), method.capabilities.equilibrium_rtol
    work = np.empty((task_dim, task_dim))
    settle = failure_fast(n_actuators, task_dim, limits)

    def fast(gamma: Array, wrench: Array) -> Any:
        if unit_scale_certified(gamma, wrench, rcond, work)[0] == 0.0:
            return None
        found, reasons = method._tensions(replace(template, gamma=gamma[None], wrench=wrench[None]))
        torques = np.array(found[0], dtype=np.float64)
        if method_failed(torques, lower, upper):
            return settle(gamma, wrench, str(reasons[0]))
        checked = checked_tensions(gamma, wrench, torques, lower, upper, rtol, inside=True)
        return None if checked is None else InstanceResult(torques, Status.OK, *checked)

    return fast


def closed_form_fast(task_dim: int, limits: Any, rtol: float) -> Any:
    """The prepared call's fast path of ``cable-closed-form``: τ = τ_m + τ', τ' the minimum-norm solution of
    Γᵀτ' = w − Γᵀτ_m (the same τ, by the compiled Cholesky solve of
    :func:`~distributors.kernels.baselines.min_norm_any.min_norm_passes`, which certifies Γ's rank); then the checks of
    ``distribute``: the relative equilibrium residual of τ against w, and every tension within its bounds as
    :func:`within_bounds` has it. An answer outside the bounds is settled as ``distribute`` settles it
    (:func:`failure_fast`); what that does not decide goes to ``distribute``."""
    from distributors.kernels.baselines.min_norm_any import min_norm_passes, min_norm_scratch
    from distributors.prepared.call import InstanceResult

    lower, upper = np.array(limits.lower), np.array(limits.upper)
    reference = 0.5 * (lower + upper)
    ones, unbounded = np.ones(lower.size), np.full(lower.size, np.inf)
    numbers, shifted = np.empty(6), np.empty(lower.size)
    matrices, vectors = min_norm_scratch(task_dim)
    settle = failure_fast(lower.size, task_dim, limits)

    def fast(gamma: Array, wrench: Array) -> Any:
        defect = wrench - gamma.T @ reference
        if not min_norm_passes(gamma, defect, ones, -unbounded, unbounded, rtol, shifted, numbers, matrices, vectors):
            return None
        torques = reference + shifted
        if method_failed(torques, lower, upper):
            return settle(gamma, wrench, CLOSED_FORM_REASON)
        checked = checked_tensions(gamma, wrench, torques, lower, upper, rtol, inside=True)
        return None if checked is None else InstanceResult(torques, Status.OK, *checked)

    return fast


class ImprovedClosedForm(BoundedMethod):
    """Pott (2014): the closed form, then, while a cable is out of bounds, fix the worst one at its bound and re-solve.

    Each round fixes the free cable with the largest violation at the bound it
    crossed, takes its tension out of w and solves the closed form on the
    cables still free. It fails only when the redundancy runs out: d free
    cables remain and still some leaves its bounds, or the free rows lose
    rank. Registered as ``cable-improved-closed-form``. Fixing a cable
    switches the answer, so it is not continuous along paths.

    Reference: A. Pott, "An improved force distribution algorithm for
    over-constrained cable-driven parallel robots", Computational Kinematics,
    2014.
    """

    capabilities = TENSION_CAPABILITIES

    def _tensions(self, problem: ForceProblem) -> tuple[Array, npt.NDArray[np.object_]]:
        count, n_actuators, task_dim = problem.gamma.shape
        lower, upper, reference = problem.lower, problem.upper, middle(problem)
        free = np.ones((count, n_actuators), dtype=bool)
        fixed = np.zeros((count, n_actuators))
        tensions = np.full((count, n_actuators), np.nan)
        reasons = np.full(count, "", dtype=object)
        open_ = np.arange(count)
        for _ in range(n_actuators - task_dim + 1):
            if open_.size == 0:
                break
            gamma_free = problem.gamma[open_] * free[open_][..., None]
            wrench_left = problem.wrench[open_] - np.einsum("nrd,nr->nd", problem.gamma[open_], fixed[open_])
            rank_ok = np.linalg.matrix_rank(gamma_free) == task_dim
            trial = np.full((open_.size, n_actuators), np.nan)
            if rank_ok.any():
                trial[rank_ok] = closed_form(
                    gamma_free[rank_ok], wrench_left[rank_ok], reference[open_][rank_ok] * free[open_][rank_ok]
                )
            trial = np.where(free[open_], trial, fixed[open_])
            excess = np.maximum(lower[open_] - trial, trial - upper[open_])  # Pott: the largest violation is fixed first
            excess = np.where(free[open_], excess, -np.inf)
            inside = rank_ok & within_bounds(trial, lower[open_], upper[open_])
            tensions[open_[inside]] = trial[inside]
            exhausted = ~rank_ok | (~inside & (free[open_].sum(axis=1) <= task_dim))
            reasons[open_[exhausted & ~rank_ok]] = "the cables still free lose rank: the redundancy ran out"
            reasons[open_[exhausted & rank_ok]] = "d cables remain free and one still leaves its bounds: the redundancy ran out"
            tensions[open_[exhausted]] = trial[exhausted]
            going = ~inside & ~exhausted
            rows, worst = np.flatnonzero(going), np.argmax(excess[going], axis=1)
            targets = open_[rows]
            crossed_low = trial[rows, worst] < lower[targets, worst]
            fixed[targets, worst] = np.where(crossed_low, lower[targets, worst], upper[targets, worst])
            free[targets, worst] = False
            open_ = targets
        return tensions, reasons


class Puncture(BoundedMethod):
    """From the minimum-norm τ₀, move along p = NNᵀτ_m (N a null-space basis of Γᵀ) until τ enters the bounds.

    τ(λ) = τ₀ + λp with the least λ ≥ 0 at which l ≤ τ(λ) ≤ u: the line pierces
    the box of bounds where the null-space direction of the interval's middle
    first takes every tension inside. It fails when the line misses the box
    for every λ ≥ 0, though another τ may still lie in it. Registered as
    ``cable-puncture``. The entry point can jump when the set of cables that
    bind on entry changes.
    """

    capabilities = TENSION_CAPABILITIES

    def _tensions(self, problem: ForceProblem) -> tuple[Array, npt.NDArray[np.object_]]:
        gamma, lower, upper = problem.gamma, problem.lower, problem.upper
        start = closed_form(gamma, problem.wrench, np.zeros_like(lower))
        reference = middle(problem)
        direction = closed_form(gamma, np.zeros_like(problem.wrench), reference)  # τ_m − Γ(ΓᵀΓ)⁻¹Γᵀτ_m = NNᵀτ_m
        with np.errstate(divide="ignore", invalid="ignore"):
            first = (lower - start) / direction
            second = (upper - start) / direction
        moving = np.abs(direction) > 1e-14 * np.abs(reference).max(axis=1, keepdims=True)  # relative to τ_m, whose part p is
        entry = np.where(moving, np.minimum(first, second), np.where(start >= lower, -np.inf, np.inf))
        leave = np.where(moving, np.maximum(first, second), np.where(start <= upper, np.inf, -np.inf))
        low, high = np.maximum(entry.max(axis=1), 0.0), leave.min(axis=1)
        hits = (low <= high) & np.isfinite(low)  # an idle tension outside its bounds makes the entry point +inf: a miss
        tensions = np.where(hits[:, None], start + np.where(hits, low, 0.0)[:, None] * np.where(moving, direction, 0.0), np.nan)
        return tensions, np.full(problem.size, "the line from the minimum-norm tensions misses the bounds", dtype=object)
