"""The one place where an answer is judged, from the problem data alone.

A backend's own claim ("solved") is never taken on trust: every QP and LP
answer is re-checked here for equilibrium (eq. 7) and limits
(:func:`check_answers`), QP answers for optimality (:func:`qp_optimality_batch`,
the KKT conditions), and whether a problem with limits is feasible at all is
decided by Farkas certificates (:func:`infeasibility_certificate`,
:func:`planar_infeasibility`) or a separate LP (:class:`FeasibilityLP`).
Solvers see their data at unit scale: :func:`unit_scales` gives the exact
power-of-two factors (:mod:`distributors.kernels.baselines.box_qp` holds the compiled twin
of the equilibrium, limit and KKT checks).
"""

from __future__ import annotations

import os
import sys
from typing import Any

import numpy as np
import numpy.typing as npt

from distributors.checks.residuals import equilibrium_residuals
from distributors.core.distribution import blank_texts
from distributors.core.problem import Array
from distributors.core.rows import row_all, row_max, row_sum
from distributors.geometry.zonotope import normal_count, outside_zonotope


def limit_scale(lower: Array | None, upper: Array | None) -> float:
    """max(1, largest finite |limit|): one scale for a whole case's limits."""
    finite = [np.abs(b[np.isfinite(b)]) for b in (lower, upper) if b is not None]
    values = np.concatenate(finite) if finite else np.zeros(0)
    return float(max(1.0, values.max(initial=0.0)))


LIMIT_SCALE_FLOOR = np.finfo(np.float64).tiny
"""The least scale of a bound's tolerance (where the bound and τ are all exactly 0)."""


def bound_scales(bound: Array | None, torques: Array) -> Array:
    """The scale of each bound's tolerance: max(|bound|, ‖τ‖∞ of the instance), per actuator (N, r).

    The rule, for every limit check of the library: τ may leave a bound by ``limit_atol`` times the larger of that
    bound's magnitude and the instance's largest |τ|. Rounding in a solver is relative to the size of what it
    computes, so a 1 mN cable floor beside 100 N tensions gets 100 N's rounding (a 5 nN excess is 5e-11 of it, not a
    failure), and no unit is assumed (no absolute floor of 1). Each bound's own, or the answer's: a violation of 1
    on a lower limit of 1 does not pass because another actuator's upper limit is 1e154.
    """
    size = np.abs(np.where(np.isfinite(torques), torques, 0.0)).max(axis=-1, keepdims=True, initial=0.0)
    own = 0.0 if bound is None else np.where(np.isfinite(bound), np.abs(bound), 0.0)
    return np.maximum(np.maximum(own, size), LIMIT_SCALE_FLOOR)


def _activity_scales(bound: Array) -> Array:
    """max(1, |bound|) (1 where infinite): the scale within which the KKT check takes a bound as active, as the
    compiled screens do (``kkt_rtol``·max(1, |bound|))."""
    return np.maximum(1.0, np.where(np.isfinite(bound), np.abs(bound), 0.0))


def relative_limit_violations(torques: Array, lower: Array | None, upper: Array | None) -> Array:
    """Per instance, the largest amount outside a limit, each over its bound's :func:`bound_scales` (0 inside)."""
    excess = np.zeros(torques.shape)
    with np.errstate(invalid="ignore"):
        if lower is not None:
            excess = np.maximum(excess, np.where(np.isfinite(lower), lower - torques, 0.0) / bound_scales(lower, torques))
        if upper is not None:
            excess = np.maximum(excess, np.where(np.isfinite(upper), torques - upper, 0.0) / bound_scales(upper, torques))
    return row_max(excess, initial=0.0)


def check_answers(
    gamma: Array,
    wrench: Array,
    lower: Array | None,
    upper: Array | None,
    torques: Array,
    returned: npt.NDArray[np.bool_],
    *,
    equilibrium_rtol: float,
    limit_atol: float,
) -> npt.NDArray[np.object_]:
    """Re-check a batch of answers: per instance '' when it passes, else what failed.

    Parameters
    ----------
    gamma : Array, shape (N, r, d)
    wrench : Array, shape (N, d)
    lower, upper : Array, shape (N, r), or None
    torques : Array, shape (N, r)
        The answers (anything where none was returned).
    returned : ndarray of bool, shape (N,)
        Whether the backend returned an answer.
    equilibrium_rtol : float
        Bound on the relative residual of eq. (7).
    limit_atol : float
        Bound on each limit's violation, relative to that limit (:func:`bound_scales`).
    """
    size = gamma.shape[0]
    messages = blank_texts(size)
    finite = row_all(np.isfinite(torques))
    safe = np.where(finite[:, None], torques, 0.0)
    _, relative = equilibrium_residuals(gamma, wrench, safe)
    violation = relative_limit_violations(safe, lower, upper)
    for k in np.flatnonzero(~returned | ~finite | ~(relative <= equilibrium_rtol) | ~(violation <= limit_atol)):
        if not returned[k]:
            messages[k] = "no solution vector returned"
        elif not finite[k]:
            messages[k] = "solution vector is non-finite"
        elif not relative[k] <= equilibrium_rtol:
            messages[k] = f"inaccurate: relative equilibrium residual {relative[k]:.3g} > {equilibrium_rtol:.3g}"
        else:
            messages[k] = f"inaccurate: limit violation {violation[k]:.3g} (relative to the limit) > {limit_atol:.3g}"
    return messages


LARGEST_POWER = 1023.0
"""log₂ of the largest finite power of two: above 2^1023.5 the nearest power, 2^1024, is no float."""


def power_of_two(value: float) -> float:
    """The power of two nearest to ``value`` (1 for 0 or non-finite; 2^1023 above 2^1023.5, where the nearest is
    ∞): scaling by it is exact in floating point."""
    if not (np.isfinite(value) and value > 0):
        return 1.0
    return float(2.0 ** min(np.round(np.log2(value)), LARGEST_POWER))


def powers_of_two(values: Array) -> Array:
    """:func:`power_of_two` of each entry."""
    values = np.asarray(values, dtype=np.float64)
    usable = np.isfinite(values) & (values > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        exponents = np.minimum(np.round(np.log2(np.where(usable, values, 1.0))), LARGEST_POWER)
        return np.where(usable, 2.0**exponents, 1.0)


SCALINGS = ("instance", "batch", "none")
"""How :func:`unit_scales` brings data to unit scale: each instance its own factors, one pair for the batch, none."""


def unit_scales(gamma: Array, wrench: Array, mode: str = "instance") -> tuple[Array, Array]:
    """Per instance, powers of two (a, b) near max|Γ| and max|w|: τ of (Γ/a, w/b, limits·a/b) times b/a is τ of (Γ, w).

    Eq. (7) is homogeneous, Γᵀτ = w ⇔ (Γ/a)ᵀ(aτ/b) = w/b, and the QP and LP
    objectives scale with τ, so the minimiser is the same; powers of two make
    the scaling exact in floating point. ``mode`` is 'instance' (each instance
    its own a, b), 'batch' (one a, b for the whole batch, for solvers that
    couple instances) or 'none' (ones).
    """
    size = gamma.shape[0]
    if mode == "none":
        return np.ones(size), np.ones(size)
    if mode == "batch":
        gamma_scale = power_of_two(float(np.abs(gamma).max(initial=0.0)))
        wrench_scale = power_of_two(float(np.abs(wrench).max(initial=0.0)))
        return np.full(size, gamma_scale), np.full(size, wrench_scale)
    if mode == "instance":
        return powers_of_two(row_max(np.abs(gamma), initial=0.0)), powers_of_two(row_max(np.abs(wrench), initial=0.0))
    raise ValueError(f"scaling must be one of {', '.join(map(repr, SCALINGS))}; got {mode!r}")


def new_highs() -> Any:
    """A silent ``highspy.Highs``; its one-time banner goes to /dev/null instead of stdout."""
    import highspy

    sys.stdout.flush()
    saved, devnull = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        highs = highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
    highs.setOptionValue("output_flag", False)
    return highs


def infeasibility_certificate(gamma: Array, wrench: Array, lower: Array, upper: Array, direction: Array) -> np.ndarray:
    """Where ``direction`` y proves the box infeasible: Σᵢ max(lᵢ(Γy)ᵢ, uᵢ(Γy)ᵢ) < wᵀy (Farkas).

    Any τ with Γᵀτ = w and l ≤ τ ≤ u gives wᵀy = τᵀ(Γy) ≤ Σᵢ max(lᵢ(Γy)ᵢ, uᵢ(Γy)ᵢ),
    so a y that breaks this inequality (by more than round-off) is a proof.
    """
    # scaled by a power of two, exactly, so that a direction orthogonal to some Γᵢ stays exactly so
    # (an unlimited actuator then contributes 0, not ±inf)
    y = direction / powers_of_two(row_max(np.abs(direction)))[:, None]
    signal = np.einsum("nrd,nd->nr", gamma, y)
    with np.errstate(invalid="ignore"):
        support = row_sum(np.where(signal > 0, upper * signal, np.where(signal < 0, lower * signal, 0.0)))
    demand = row_sum(wrench * y)
    margin = 1e-9 * (
        np.abs(demand)
        + row_sum(np.abs(np.where(np.isfinite(upper), upper, 0) * signal))
        + row_sum(np.abs(np.where(np.isfinite(lower), lower, 0) * signal))
    )
    return np.isfinite(support) & (support < demand - margin)


def planar_infeasibility(gamma: Array, wrench: Array, lower: Array, upper: Array) -> np.ndarray:
    """d = 2: where a Farkas certificate among the 2r edge normals ±Γᵢ^⟂ proves the limits infeasible.

    The torques that the limits allow produce the zonotope Σᵢ Γᵢ[lᵢ, uᵢ], a
    polygon whose edges are parallel to the Γᵢ; w lies outside it exactly when
    it breaks the inequality of one of its edge normals, and each such normal y
    is a direction that :func:`infeasibility_certificate` checks. False means
    "not proven" (a feasible instance, or one too close to call).
    """
    proven = np.zeros(gamma.shape[0], dtype=bool)
    for actuator in range(gamma.shape[1]):
        normal = np.stack((-gamma[:, actuator, 1], gamma[:, actuator, 0]), axis=1)
        for sign in (1.0, -1.0):
            proven |= infeasibility_certificate(gamma, wrench, lower, upper, sign * normal)
    return proven


def set_balance_coefficients(highs: Any, gamma: Array) -> None:
    """Put Γᵀ (from Γ, (r, d)) into the first d rows of a HiGHS model whose first r columns are τ: one call per
    entry, from Python floats (indexing numpy scalars costs three times as much)."""
    for actuator, coefficients in enumerate(gamma.tolist()):
        for column, value in enumerate(coefficients):
            highs.changeCoeff(column, actuator, value)


class FeasibilityLP:
    """Whether some τ satisfies Γᵀτ = w and lower ≤ τ ≤ upper: one HiGHS LP, updated in place per instance.

    The LP sees the data at unit scale (Γ/a, w/b, limits·a/b with a, b powers
    of two near max|Γ| and max|w|), so that HiGHS's absolute tolerances mean
    the same at every scale. A call returns True, False, or None when HiGHS
    ends without a verdict.
    """

    def __init__(self, n_actuators: int, task_dim: int) -> None:
        import highspy

        self.n_actuators, self.task_dim = n_actuators, task_dim
        self._infinity = highspy.kHighsInf
        self._status = highspy.HighsModelStatus
        self._highs = new_highs()
        self._highs.addVars(n_actuators, np.full(n_actuators, -self._infinity), np.full(n_actuators, self._infinity))
        columns = np.arange(n_actuators, dtype=np.int32)
        for _ in range(task_dim):
            self._highs.addRow(0.0, 0.0, n_actuators, columns, np.ones(n_actuators))
        self._rows, self._columns = np.arange(task_dim, dtype=np.int32), columns
        self._free_low, self._free_high = np.full(n_actuators, -self._infinity), np.full(n_actuators, self._infinity)

    def __call__(
        self, gamma: Array, wrench: Array, lower: Array | None, upper: Array | None, scales: tuple[float, float] | None = None
    ) -> bool | None:
        """The verdict on one instance; ``scales`` are its :func:`unit_scales` (a, b) if the caller has them (batched)."""
        if scales is None:
            scales = (float(scale[0]) for scale in unit_scales(gamma[None], wrench[None], "instance"))
        gamma_scale, wrench_scale = scales
        torque_scale = wrench_scale / gamma_scale
        highs, infinity = self._highs, self._infinity
        set_balance_coefficients(highs, gamma / gamma_scale)  # the rows' and columns' bounds in one call each
        balance = np.array(wrench / wrench_scale, dtype=np.float64)
        highs.changeRowsBounds(self.task_dim, self._rows, balance, balance)
        with np.errstate(invalid="ignore"):
            low = self._free_low if lower is None else np.where(np.isfinite(lower), lower / torque_scale, -infinity)
            high = self._free_high if upper is None else np.where(np.isfinite(upper), upper / torque_scale, infinity)
        highs.changeColsBounds(self.n_actuators, self._columns, low, high)
        highs.run()
        status = highs.getModelStatus()
        if status == self._status.kOptimal:
            return True
        highs.clearSolver()
        if status == self._status.kInfeasible:
            return False
        return None


def full_limits(lower: Array | None, upper: Array | None, shape: tuple[int, int]) -> tuple[Array, Array]:
    """The limits as (N, r) arrays: ±inf where there are none, broadcast views where they are given."""
    low = np.full(shape, -np.inf) if lower is None else np.broadcast_to(lower, shape)
    high = np.full(shape, np.inf) if upper is None else np.broadcast_to(upper, shape)
    return low, high


def infeasible_by_lp(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None) -> np.ndarray:
    """Where one feasibility LP per instance with a finite limit (:class:`FeasibilityLP`, at unit scale, the scales
    computed for all at once) proves that the limits cannot balance w (N,); False where HiGHS finds τ or no verdict."""
    count, n_actuators, task_dim = gamma.shape
    low, high = full_limits(lower, upper, (count, n_actuators))
    index = np.flatnonzero(np.isfinite(low).any(axis=1) | np.isfinite(high).any(axis=1))
    proven = np.zeros(count, dtype=bool)
    if index.size:
        feasibility = FeasibilityLP(n_actuators, task_dim)
        gamma_scales, wrench_scales = unit_scales(gamma[index], wrench[index], "instance")
        for k, scales in zip(index, zip(gamma_scales.tolist(), wrench_scales.tolist())):
            proven[k] = feasibility(gamma[k], wrench[k], low[k], high[k], scales) is False
    return proven


FACET_PROOF_MAX_NORMALS = 256
"""Up to this many candidate facet normals C(r, d − 1), a d ≥ 3 instance with a finite box is first tried by the
zonotope's facets (compiled; interleaved with the LP: 0.8, 7 and 28 µs an instance at (4, 3), (8, 6) and (9, 6)
against 45, 106 and 140 µs); beyond, the LP is cheaper (792 candidates at (12, 6): 259 against 106 µs)."""


def certified_infeasible(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None) -> np.ndarray:
    """Where a Farkas certificate proves that the limits cannot balance w (N,), without an LP.

    d = 2: an edge normal of the zonotope Σᵢ Γᵢ[lᵢ, uᵢ] (:func:`planar_infeasibility`). d ≥ 3: a facet normal of it
    (:func:`distributors.geometry.zonotope.outside_zonotope`), for the instances whose limits are all finite, when there are at
    most :data:`FACET_PROOF_MAX_NORMALS` candidates. False means "not proven": a feasible instance, one too close to
    call, or one left to :func:`infeasible_by_lp`.
    """
    count, n_actuators, task_dim = gamma.shape
    low, high = full_limits(lower, upper, (count, n_actuators))
    if task_dim == 2:
        return planar_infeasibility(gamma, wrench, low, high)
    proven = np.zeros(count, dtype=bool)
    if task_dim < 2 or normal_count(n_actuators, task_dim) > FACET_PROOF_MAX_NORMALS:
        return proven
    boxed = np.flatnonzero(row_all(np.isfinite(low) & np.isfinite(high)))
    if boxed.size:
        box_low, box_high = np.ascontiguousarray(low[boxed]), np.ascontiguousarray(high[boxed])
        proven[boxed] = outside_zonotope(gamma[boxed], wrench[boxed], box_low, box_high)
    return proven


CERTIFICATE = "a Farkas certificate"
LP_PROOF = "a feasibility LP"


def proven_infeasible(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None) -> tuple[np.ndarray, np.ndarray]:
    """Where the limits provably cannot balance w (N,), and by what (N,; '' where not proven).

    First a Farkas certificate (:func:`certified_infeasible`); for d = 2 that is all (it leaves instances too close
    to call unproven), for d ≥ 3 the instances it leaves go to :func:`infeasible_by_lp`.
    """
    low, high = full_limits(lower, upper, gamma.shape[:2])
    proven = certified_infeasible(gamma, wrench, low, high)
    means = blank_texts(gamma.shape[0])
    means[proven] = CERTIFICATE
    if gamma.shape[2] != 2:
        rest = np.flatnonzero(~proven)
        by_lp = infeasible_by_lp(gamma[rest], wrench[rest], low[rest], high[rest])
        proven[rest[by_lp]] = True
        means[rest[by_lp]] = LP_PROOF
    return proven, means


def _free_row_multipliers(normal: Array, right: Array) -> tuple[np.ndarray, Array]:
    """λ from the normal equations (Γ_FᵀΓ_F)λ = Γ_Fᵀ(Wτ)_F (N, d, d), (N, d), where they are well conditioned.

    Returns the mask of the instances where cond < 1e12 (elsewhere λ = 0 and
    the KKT check does not apply), and λ. For d = 2 the eigenvalues and the
    solve of the symmetric 2 × 2 are in closed form.
    """
    size, task_dim = right.shape
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        if task_dim == 2:
            a, b, c = normal[:, 0, 0], normal[:, 0, 1], normal[:, 1, 1]
            determinant = a * c - b * b
            half_trace = 0.5 * (a + c)
            spread = np.sqrt(np.maximum(half_trace * half_trace - determinant, 0.0))
            smallest, largest = half_trace - spread, half_trace + spread
        else:
            finite = row_all(np.isfinite(normal))
            smallest, largest = np.full(size, np.nan), np.full(size, np.nan)
            if finite.any():
                eigenvalues = np.linalg.eigvalsh(normal[finite])
                smallest[finite], largest[finite] = eigenvalues[:, 0], eigenvalues[:, -1]
        condition = largest / smallest
    usable = np.isfinite(condition) & (smallest > 0) & (condition < 1e12)
    multipliers = np.zeros((size, task_dim))
    if usable.any():
        if task_dim == 2:
            inverse_det = 1.0 / determinant[usable]
            first, second = right[usable, 0], right[usable, 1]
            multipliers[usable, 0] = (c[usable] * first - b[usable] * second) * inverse_det
            multipliers[usable, 1] = (a[usable] * second - b[usable] * first) * inverse_det
        else:
            multipliers[usable] = np.linalg.solve(normal[usable], right[usable][..., None])[..., 0]
    return usable, multipliers


def qp_optimality_batch(
    gamma: Array,
    torques: Array,
    weights: Array,
    lower: Array | None,
    upper: Array | None,
    *,
    rtol: float = 1e-6,
) -> npt.NDArray[np.object_]:
    """The KKT conditions of min ½τᵀWτ s.t. Γᵀτ = w, lower ≤ τ ≤ upper, for a batch, where cheap.

    Stationarity: ν = Wτ − Γλ must vanish on the free actuators, be ≤ 0 at an
    upper limit and ≥ 0 at a lower one (ν = ν_lower − ν_upper with both
    multipliers non-negative); an actuator at both limits (locked) may have
    either sign. λ is fitted on the free rows (normal equations
    (Γ_FᵀΓ_F)λ = Γ_Fᵀ(Wτ)_F, batched); the check applies where those rows
    determine λ (Γ_FᵀΓ_F well conditioned), and gives '' elsewhere.
    Equilibrium and the limits themselves are :func:`check_answers`' job.

    Parameters
    ----------
    gamma : Array, shape (N, r, d)
    torques : Array, shape (N, r)
        Answers that already passed :func:`check_answers`.
    weights : Array, shape (r,)
        The diagonal of W.
    rtol : float
        Tolerance relative to ‖Wτ‖∞ (and to the limit scale for activity).

    Returns
    -------
    ndarray of object, shape (N,)
        '' where the conditions hold (or cannot be checked cheaply), else what fails.
    """
    size, n_actuators, task_dim = gamma.shape
    # at unit scale (exact powers of two per instance), so that Γ_FᵀΓ_F neither overflows nor underflows anywhere in
    # the float range; ν/‖Wτ‖∞ does not change
    gradient = weights[None, :] * torques
    gradient = gradient / powers_of_two(row_max(np.abs(gradient), initial=0.0))[:, None]
    gamma = gamma / powers_of_two(row_max(np.abs(gamma), initial=0.0))[:, None, None]
    scale = np.maximum(row_max(np.abs(gradient), initial=0.0), np.finfo(float).tiny)
    shape = (size, n_actuators)
    at_upper = (
        np.zeros(shape, dtype=bool) if upper is None else np.isfinite(upper) & (torques >= upper - rtol * _activity_scales(upper))
    )
    at_lower = (
        np.zeros(shape, dtype=bool) if lower is None else np.isfinite(lower) & (torques <= lower + rtol * _activity_scales(lower))
    )
    free = ~(at_upper | at_lower)
    masked = gamma * free[:, :, None]
    normal = np.einsum("nri,nrj->nij", masked, masked)
    right = np.einsum("nri,nr->ni", masked, gradient)
    usable, multipliers = _free_row_multipliers(normal, right)
    bound_multipliers = gradient - np.einsum("nrd,nd->nr", gamma, multipliers)
    stationarity = row_max(np.where(free, np.abs(bound_multipliers), 0.0)) / scale
    # an actuator at both of its limits (lower = upper, or limits closer than the band) is locked: its multiplier
    # may have either sign
    only_upper, only_lower = at_upper & ~at_lower, at_lower & ~at_upper
    wrong_sign = (
        np.maximum(
            row_max(np.where(only_upper, bound_multipliers, -np.inf)), row_max(np.where(only_lower, -bound_multipliers, -np.inf))
        )
        / scale
    )
    messages = blank_texts(size)
    for k in np.flatnonzero(usable & ((stationarity > rtol) | (wrong_sign > rtol))):
        if stationarity[k] > rtol:
            messages[k] = f"not optimal: KKT stationarity residual {stationarity[k]:.3g} > {rtol:.3g}"
        else:
            messages[k] = f"not optimal: a limit multiplier has the wrong sign ({wrong_sign[k]:.3g})"
    return messages


def qp_optimality(
    gamma: Array,
    torques: Array,
    weights: Array,
    lower: Array | None,
    upper: Array | None,
    *,
    rtol: float = 1e-6,
) -> str:
    """:func:`qp_optimality_batch` for one instance (Γ (r, d), τ (r,), limits (r,) or None)."""
    return str(
        qp_optimality_batch(
            gamma[None],
            np.asarray(torques, dtype=np.float64)[None],
            weights,
            None if lower is None else lower[None],
            None if upper is None else upper[None],
            rtol=rtol,
        )[0]
    )
