"""The paper's coordination schemes: weighted averages of basic solutions.

Kumar & Gardner (1990), section IV. Every primary set S gives a basic
solution u_S (eq. 9); the schemes blend them as

    τ = Σ_S ρ_S u_S / Σ_S ρ_S                                    (eq. 14)

with ρ_S = μ_S^p (μ_S = |det Γ_S|, eq. 10) or ρ_S = r_S^p (r_S = 1/cond Γ_S).
For ρ = μ the paper rewrites (14) with adjugates (eq. 15).

Identity worth knowing (Cauchy–Binet): with ρ_S = μ_S² the average is the
minimum 2-norm solution Γ(ΓᵀΓ)⁻¹w, so ``mu2`` equals ``min-norm``.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from distributors import kernels
from distributors.core.capabilities import Guarantees, Performance
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.problem import Array, ForceProblem, rank_threshold
from distributors.geometry.primary_sets import (
    adjugate,
    determinants,
    hadamard_ratios,
    primary_set_labels,
    primary_sets,
    rcond_of_singular_values,
    scaled_basic_solutions,
    scaled_basic_solutions_by_solve,
    scatter_to_actuators,
    set_temporaries_bytes,
    singular_values_of_sets,
    square_determinants,
    submatrices,
)
from distributors.kernels import validated_kernel
from distributors.kernels.paper import averages_d2 as averages
from distributors.kernels.paper.mu_any import ADJUGATE_PRINTED, ADJUGATE_SIGNED, MU_WEIGHTS, finish_limit_form_instance
from distributors.methods.paper.instance_averages import mu_average_any_d, r_average_any_d

Weighting = Literal["mu", "r"]


def _instance_scale(gamma: Array) -> Array:
    """max |Γ| per instance (N,), 1 where Γ = 0: τ is homogeneous of degree −1 in Γ."""
    scale = np.max(np.abs(gamma), axis=(1, 2))
    return np.where(scale > 0, scale, 1.0)


EXACTLY_SINGULAR = 1e-15
"""For d ≥ 3, a set whose scale-free index (Hadamard ratio |det Γ_S| / ∏‖rows‖, or σ_min/σ_max) is at most this is
exactly singular: its determinant from LU or the SVD is rounding noise of either sign, so sign(det Γ_S)·adj(Γ_Sᵀ)w
(the limit form) would add a term of random sign; it contributes nothing, as at det Γ_S = 0 exactly. A point-contact
grasp has such sets at every pose (a set that leaves some direction unresisted): on the built-in spatial cases their
index is 1e-17 to 1e-22, where a genuinely near-singular set's is 1e-8 or more. For d = 2 the closed-form
determinant of two rows is exact enough that no such floor is needed (and the compiled kernels have none)."""


def exactly_singular(index: Array, task_dim: int) -> Array:
    """Which sets count as exactly singular (see :data:`EXACTLY_SINGULAR`); none for d = 2."""
    if task_dim < 3:
        return np.zeros(np.shape(index), dtype=bool)
    return index <= EXACTLY_SINGULAR


def _averaged(problem: ForceProblem, weighted: Array, weights: Array, scale: Array) -> SolveOutput:
    """Σ_S ρ_S u_S / Σ_S ρ_S on the actuators (eq. 14), from the per-set products ρ_S u_S (N, C, d) and ρ_S (N, C)."""
    total = weights.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):  # Σ ρ_S = 0 (every ρ_S underflowed): NaN τ, which fails the checks
        torques = scatter_to_actuators(weighted, problem.n_actuators).sum(axis=1) / total[:, None]
        torques /= scale[:, None]
        normalised = weights / total[:, None]
    return SolveOutput(
        torques=torques,
        per_instance={"weights": normalised},
        meta={"primary_sets": primary_set_labels(problem.n_actuators, problem.task_dim)},
    )


KERNEL_FLOOR_MARGIN = 100.0
"""The compiled kernels drop a set as exactly singular only where its Hadamard ratio is below
``EXACTLY_SINGULAR / KERNEL_FLOOR_MARGIN``. Near the floor, two LU factorisations can disagree about the ratio by a
large factor (the determinant is then mostly rounding), so the sets between are handed back as poor and classified
with LAPACK's determinant, exactly as the numpy paths do."""


def kernel_floor(task_dim: int) -> float:
    """The compiled kernels' exactly-singular threshold (see :data:`KERNEL_FLOOR_MARGIN`; −1, none, for d = 2)."""
    return EXACTLY_SINGULAR / KERNEL_FLOOR_MARGIN if task_dim >= 3 else -1.0


def _finished_sums(problem: ForceProblem, sets: np.ndarray, sums: kernels.SetSums, mode: int, power: float) -> Array:
    """τ of eq. (14) or (15) from the compiled sums (:func:`distributors.kernels.mu_average_sets`), completed in place.

    The poor sets' terms are added in limit form, c_S·adj(Γ_Sᵀ)w (:func:`limit_form_numerators`) on Γ_S / max|Γ| as in
    the kernel, with c_S = sign(det Γ_S)|det Γ_S|ᵖ⁻¹ (eq. 14), sign(det Γ_S) (eq. 15) or 1 (eq. 15 as printed), det Γ_S by LAPACK
    as in the numpy paths. Those that are exactly singular by :func:`exactly_singular` contribute nothing (but as
    printed): their ρ_S leaves ``totals``, their weight and det become 0. Then τ = Σ / Σρ / max|Γ|.
    """
    accumulated = sums.accumulated
    where = np.nonzero(sums.poor)
    if where[0].size:
        instances, members = where[0], sets[where[1]]
        sub = problem.gamma[instances[:, None], members] / sums.scales[instances][:, None, None]
        det = square_determinants(sub)
        exact = exactly_singular(hadamard_ratios(sub, det), problem.task_dim) & (mode != ADJUGATE_PRINTED)
        rho = sums.weights[where] if mode == MU_WEIGHTS else np.abs(sums.weights[where])
        np.subtract.at(sums.totals, instances[exact], rho[exact])
        det = np.where(exact, 0.0, det)
        sums.dets[where] = det
        sums.weights[where] = np.where(exact, 0.0, sums.weights[where])
        if mode == MU_WEIGHTS:
            coefficient = np.sign(det) * np.abs(det) ** (power - 1.0)
        else:
            coefficient = np.sign(det) if mode == ADJUGATE_SIGNED else np.ones_like(det)
        kept = ~exact  # an exactly singular set's coefficient is 0: its adjugate (an SVD for d > 3) is not needed
        instances, members, sub, coefficient = instances[kept], members[kept], sub[kept], coefficient[kept]
        numerators = limit_form_numerators(sub, problem.wrench[instances])
        np.add.at(accumulated, (instances[:, None], members), coefficient[:, None] * numerators)
    with np.errstate(divide="ignore", invalid="ignore"):
        return accumulated / sums.totals[:, None] / sums.scales[:, None]


def limit_form_numerators(sub: Array, wrench: Array) -> Array:
    """adj(Γ_Sᵀ)w = det Γ_S · u_S for sets (S, d, d) and their wrenches (S, d), the numerators of the limit-form terms
    of the compiled paths: numpy's closed-form adjugates for d ≤ 3, beyond them the compiled pivoted-QR adjugate
    (:func:`distributors.kernels.adjugate_transpose_times`, 0.6 µs a 6 × 6 set against 13 µs for the SVD
    adjugate that the numpy paths keep)."""
    if sub.shape[-1] <= 3:
        return np.einsum("sji,sj->si", adjugate(sub), wrench)
    return kernels.adjugate_transpose_times(sub, wrench)


def _r_limit_form(sub: Array, sigma: Array, wrench: Array, power: float, *, compiled: bool = False) -> Array:
    """r_Sᵖ u_S = (r_Sᵖ / det Γ_S)·adj(Γ_Sᵀ)w for sets (S, d, d) with singular values ``sigma`` (S, d), descending.

    r_Sᵖ / det Γ_S = sign(det Γ_S) · σ_minᵖ⁻¹ / (σ_maxᵖ ∏_{k<d} σ_k): no division by σ_min, so the product stays finite
    as Γ_S becomes singular. A set with σ_max = 0 contributes 0. ``compiled``: adj(Γ_Sᵀ)w by
    :func:`limit_form_numerators`, else (the numpy reference) from :func:`~distributors.geometry.primary_sets.adjugate`.
    """
    largest = sigma[:, 0]
    head = np.prod(sigma[:, :-1], axis=-1)
    sign = np.sign(square_determinants(sub))
    with np.errstate(divide="ignore", invalid="ignore"):
        coefficient = np.where(
            largest > 0,
            sign * sigma[:, -1] ** (power - 1.0) / (np.where(largest > 0, largest, 1.0) ** power * np.where(head > 0, head, 1.0)),
            0.0,
        )
    numerators = limit_form_numerators(sub, wrench) if compiled else np.einsum("sji,sj->si", adjugate(sub), wrench)
    return coefficient[:, None] * numerators


class WeightedAverage(Distributor):
    """Weighted average of all C(r, d) basic solutions, eq. (14).

    τ = Σ_S ρ_S u_S / Σ_S ρ_S, with u_S the basic solution of primary set S
    (eq. 9) and ρ_S = μ_S^p or r_S^p (eq. 10). Registered as ``mu`` (μ, p = 1),
    ``mu2`` (μ, p = 2) and ``r`` (r, p = 1); ``get("mu", power=p)`` gives any p.

    u_S is found by solving Γ_Sᵀ u_S = w. For a set whose Γ_S is nearly
    singular (r_S ≤ ``set_rcond``) that division would lose most digits, while
    the product ρ_S u_S has a finite limit. There it is evaluated without the
    division as (ρ_S / det Γ_S) · adj(Γ_Sᵀ) w, which equals ρ_S u_S
    wherever u_S exists. The μ weights vanish at static singularities (Γ_S
    singular) and blow up at kinematic ones (a chain's Jacobian singular, Γ
    unbounded), which is how the scheme avoids the former and exploits the
    latter. With ρ = μ (p = 1), μ_S u_S = sign(det Γ_S) adj(Γ_Sᵀ) w changes
    sign where det Γ_S crosses zero, so the torques jump at static
    singularities (at det Γ_S = 0 exactly the set contributes nothing); for
    p > 1 the product vanishes there and τ is continuous.

    Parameters
    ----------
    weighting : {'mu', 'r'}
        Index of performance of eq. (10).
    power : float
        Exponent p ≥ 1 of the weights.
    set_rcond : float
        Below this r_S a set's product ρ_S u_S is computed in limit form.
    kernel : {'auto', 'compiled', 'generic'}
        'auto' (default) uses the compiled d = 2 kernel of
        :mod:`distributors.kernels` when d = 2 (ρ = r only with p = 1), else
        numpy; 'generic' always uses numpy, which also fills ``info``.
    rcond : float, optional
        Rank threshold of the whole Γ (see :class:`Distributor`).

    Notes
    -----
    On the generic path, ``info['weights']`` (..., C) holds the normalised ρ_S / Σρ and
    ``info['primary_sets']`` the set labels, e.g. '1,3'.
    """

    capabilities = Capabilities(
        guarantees=Guarantees(balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        performance=Performance(closed_form=True, cost="batch"),
        family="weighted average",
        paper_equation="14",
    )

    def __init__(
        self,
        weighting: Weighting = "mu",
        power: float = 1.0,
        *,
        set_rcond: float = 1e-8,
        kernel: str = "auto",
        rcond: float | None = None,
    ) -> None:
        if weighting not in ("mu", "r"):
            raise ValueError(f"weighting must be 'mu' or 'r'; got {weighting!r}")
        if not np.isfinite(power) or power < 1:
            raise ValueError(f"power must be a finite number >= 1; got {power!r}")
        super().__init__(rcond=rcond)
        self.weighting = weighting
        self.power = float(power)
        self.kernel = validated_kernel(kernel)
        self.set_rcond = float(set_rcond)

    def force_form_power(self) -> float | None:
        """The power p of the μ weights; None for the r weights, which the force formulation cannot evaluate."""
        return self.power if self.weighting == "mu" else None

    def _kernel_weighting(self, task_dim: int) -> int | None:
        """The compiled kernel's weighting code, or None where the numpy path runs."""
        if self.kernel == "generic" or task_dim != 2 or (self.weighting == "r" and self.power != 1.0):
            return None
        return averages.R_WEIGHTS if self.weighting == "r" else averages.MU_POWER

    def _compiled(self, problem: ForceProblem):
        weighting = self._kernel_weighting(problem.task_dim)
        return None if weighting is None else averages.compiled_average(problem, weighting, power=self.power, rcond=self.rcond)

    def _instance_kernel(self, n_actuators: int, task_dim: int):
        weighting = self._kernel_weighting(task_dim)
        return None if weighting is None else averages.instance_kernel(n_actuators, weighting, power=self.power, rcond=self.rcond)

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: Any):
        """One instance per call (:meth:`prepare`): the d = 2 kernel, else the compiled LU kernel of any d (for
        ρ = r_Sᵖ after the compiled singular values of every set, as in :meth:`_solve_r`)."""
        if self._kernel_weighting(task_dim) is not None or self.kernel == "generic":
            return super()._instance_fast(n_actuators, task_dim, limits)
        sets = np.ascontiguousarray(primary_sets(n_actuators, task_dim), dtype=np.int64)
        labels = primary_set_labels(n_actuators, task_dim)
        rcond = rank_threshold(n_actuators, task_dim, self.rcond)
        rtol = self.capabilities.equilibrium_rtol
        if self.weighting == "r":
            return r_average_any_d(sets, labels, self.power, self.set_rcond, rcond, limits, rtol)
        complete = limit_form_completion(sets, self.power, self.set_rcond, n_actuators, task_dim, rcond)
        return mu_average_any_d(sets, labels, self.power, self.set_rcond, rcond, limits, rtol, complete=complete)

    def working_bytes(self, n_actuators: int, task_dim: int) -> int:
        """Every set's Γ_S, its SVD or LU and its solve: about six copies of Γ_S per instance (5.6 measured for r)."""
        return set_temporaries_bytes(n_actuators, task_dim, copies=8)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        if self.weighting == "mu":
            if self.kernel == "generic":
                return self._solve_mu(problem)
            return self._solve_mu_compiled(problem)
        if self.kernel == "generic":
            return self._solve_r(problem)
        return self._solve_r_compiled(problem)

    def _solve_r(self, problem: ForceProblem) -> SolveOutput:
        """ρ = r_Sᵖ: one SVD of every set for the weights, LU solves for the well-conditioned sets, and the limit form
        (r_Sᵖ / det Γ_S)·adj(Γ_Sᵀ)w only for the sets with r_S ≤ ``set_rcond`` (only they pay for an adjugate and a
        determinant's sign)."""
        scale = _instance_scale(problem.gamma)
        gamma = problem.gamma / scale[:, None, None]
        sub = submatrices(gamma)
        sigma = np.linalg.svd(sub, compute_uv=False)
        set_rcond = rcond_of_singular_values(sigma)
        exact = exactly_singular(set_rcond, problem.task_dim)
        weights = np.where(exact, 0.0, set_rcond**self.power)
        well_conditioned = set_rcond > self.set_rcond
        safe_sub = np.where(well_conditioned[..., None, None], sub, np.eye(sub.shape[-1]))
        wrench = np.broadcast_to(problem.wrench[:, None, :, None], set_rcond.shape + (problem.task_dim, 1))
        solutions = np.linalg.solve(np.swapaxes(safe_sub, -1, -2), wrench)[..., 0]
        weighted = np.where(well_conditioned[..., None], weights[..., None] * solutions, 0.0)
        poor = np.nonzero(~well_conditioned & ~exact)
        if poor[0].size:
            weighted[poor] = _r_limit_form(sub[poor], sigma[poor], problem.wrench[poor[0]], self.power)
        return _averaged(problem, weighted, weights, scale)

    def _solve_r_compiled(self, problem: ForceProblem) -> SolveOutput:
        """ρ = r_Sᵖ in compiled code: the singular values of every set (:mod:`distributors.kernels.geometry.singular_values`),
        the LU sums of the sets it finds well conditioned (:func:`distributors.kernels.r_average_sets`), and the
        limit form of :meth:`_solve_r` for the sets with r_S ≤ ``set_rcond``."""
        sets = primary_sets(problem.n_actuators, problem.task_dim)
        sigma = singular_values_of_sets(problem.gamma)  # (N, C, d); r_S is scale-free
        set_rcond = rcond_of_singular_values(sigma)
        exact_floor = EXACTLY_SINGULAR if problem.task_dim >= 3 else -1.0  # as exactly_singular
        sums = kernels.r_average_sets(problem.gamma, problem.wrench, sets, set_rcond, self.power, self.set_rcond, exact_floor)
        poor = np.nonzero(sums.poor)
        if poor[0].size:  # the limit form on Γ_S / max|Γ|, as in the kernel's sums
            sub = problem.gamma[poor[0][:, None], sets[poor[1]]] / sums.scales[poor[0]][:, None, None]
            scaled_sigma = sigma[poor] / sums.scales[poor[0]][:, None]  # σ(Γ_S / s) = σ(Γ_S) / s: not computed again
            terms = _r_limit_form(sub, scaled_sigma, problem.wrench[poor[0]], self.power, compiled=True)
            np.add.at(sums.accumulated, (poor[0][:, None], sets[poor[1]]), terms)
        with np.errstate(divide="ignore", invalid="ignore"):  # Σ ρ_S = 0: NaN τ, which fails the checks
            torques = sums.accumulated / sums.totals[:, None] / sums.scales[:, None]
            weights = sums.weights / sums.totals[:, None]
        return SolveOutput(
            torques=torques,
            per_instance={"weights": weights},
            meta={"primary_sets": primary_set_labels(problem.n_actuators, problem.task_dim)},
        )

    def _solve_mu_compiled(self, problem: ForceProblem) -> SolveOutput:
        """ρ = μᵖ for any (r, d) in compiled code (:func:`distributors.kernels.mu_average_sets`), with the terms of the
        sets whose Hadamard ratio is at most ``set_rcond`` added in limit form from their adjugates, as in
        :meth:`_solve_mu` (the numpy path)."""
        sets = primary_sets(problem.n_actuators, problem.task_dim)
        sums = kernels.mu_average_sets(
            problem.gamma, problem.wrench, sets, self.power, self.set_rcond, kernel_floor(problem.task_dim)
        )
        torques = _finished_sums(problem, sets, sums, MU_WEIGHTS, self.power)
        with np.errstate(divide="ignore", invalid="ignore"):
            weights = sums.weights / sums.totals[:, None]
        return SolveOutput(
            torques=torques,
            per_instance={"weights": weights},
            meta={"primary_sets": primary_set_labels(problem.n_actuators, problem.task_dim)},
        )

    def _solve_mu(self, problem: ForceProblem) -> SolveOutput:
        """ρ = μᵖ without an SVD of every set: LU determinants and solves, and the limit form where they would lose digits.

        A set is treated in limit form, (ρ_S / det Γ_S)·adj(Γ_Sᵀ)w, when its
        Hadamard ratio |det Γ_S| / ∏ᵢ‖rowᵢ‖ (scale-free, 1 for orthogonal rows,
        0 for dependent ones) is at most ``set_rcond``; only those sets pay for
        an adjugate.
        """
        scale = _instance_scale(problem.gamma)
        gamma = problem.gamma / scale[:, None, None]
        sub = submatrices(gamma)
        dets = square_determinants(sub)
        hadamard = hadamard_ratios(sub, dets)
        well_conditioned = hadamard > self.set_rcond
        exact = exactly_singular(hadamard, problem.task_dim)
        weights = np.where(exact, 0.0, np.abs(dets) ** self.power)
        safe_sub = np.where(well_conditioned[..., None, None], sub, np.eye(sub.shape[-1]))
        wrench = np.broadcast_to(problem.wrench[:, None, :, None], dets.shape + (problem.task_dim, 1))
        weighted = weights[..., None] * np.linalg.solve(np.swapaxes(safe_sub, -1, -2), wrench)[..., 0]
        poor = np.nonzero(~well_conditioned & ~exact)
        if poor[0].size:
            coefficient = np.sign(dets[poor]) * np.abs(dets[poor]) ** (self.power - 1.0)
            numerators = np.einsum("sji,sj->si", adjugate(sub[poor]), problem.wrench[poor[0]])
            weighted[poor] = coefficient[:, None] * numerators
        weighted[exact] = 0.0
        return _averaged(problem, weighted, weights, scale)


ADJUGATE_SET_RCOND = 1e-8
"""The Hadamard ratio at or below which a set's adjugate is computed from its minors rather than as det Γ_S · u_S
(as ``WeightedAverage``'s ``set_rcond``): that solve would lose digits."""


class AdjugateAverage(Distributor):
    """The μ-weighted average through adjugates, eq. (15) with the sign kept.

    τ = Σ_S sign(det Γ_S) · adj(Γ_Sᵀ) w / Σ_S μ_S.

    Because μ_S u_S = |det Γ_S| · adj(Γ_Sᵀ) w / det Γ_S
    = sign(det Γ_S) · adj(Γ_Sᵀ) w, this is exactly eq. (14) with ρ = μ, and it
    needs no inverse and no division by a small number (only by Σ μ_S, which
    is positive whenever rank Γ = d). Registered as ``mu-adjugate``.

    Eq. (15) as printed omits sign(det Γ_S); see :class:`PrintedEquation15`.
    """

    capabilities = Capabilities(
        guarantees=Guarantees(balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        performance=Performance(closed_form=True, cost="batch"),
        family="weighted average",
        paper_equation="15 (with the sign of det Γ_S)",
    )

    keep_sign = True

    def __init__(self, *, kernel: str = "auto", rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        self.kernel = validated_kernel(kernel)

    def force_form_power(self) -> float | None:
        """1: eq. (15) with the sign kept is eq. (14) with ρ = μ; the printed form, which breaks equilibrium, has none."""
        return 1.0 if self.keep_sign else None

    def _kernel_weighting(self, task_dim: int) -> int | None:
        """The compiled kernel's weighting code, or None where the numpy path runs."""
        if self.kernel == "generic" or task_dim != 2:
            return None
        if self.keep_sign:
            return averages.MU_POWER
        return averages.PRINTED_EQ15 if getattr(self, "transpose", True) else None

    def _compiled(self, problem: ForceProblem):
        weighting = self._kernel_weighting(problem.task_dim)
        return None if weighting is None else averages.compiled_average(problem, weighting, rcond=self.rcond)

    def _instance_kernel(self, n_actuators: int, task_dim: int):
        weighting = self._kernel_weighting(task_dim)
        return None if weighting is None else averages.instance_kernel(n_actuators, weighting, rcond=self.rcond)

    def _instance_fast(self, n_actuators: int, task_dim: int, limits: Any):
        """One instance per call (:meth:`prepare`): the d = 2 kernel, else the compiled LU kernel of :meth:`_solve`
        (the numpy path for ``kernel='generic'`` and ``transpose=False``)."""
        if self._kernel_weighting(task_dim) is not None or self.kernel == "generic" or not getattr(self, "transpose", True):
            return super()._instance_fast(n_actuators, task_dim, limits)
        sets = np.ascontiguousarray(primary_sets(n_actuators, task_dim), dtype=np.int64)
        labels = primary_set_labels(n_actuators, task_dim)
        rcond = rank_threshold(n_actuators, task_dim, self.rcond)
        rtol = self.capabilities.equilibrium_rtol  # an unbalanced answer goes to distribute, which calls it UNBALANCED
        mode = ADJUGATE_SIGNED if self.keep_sign else ADJUGATE_PRINTED
        return mu_average_any_d(sets, labels, 1.0, ADJUGATE_SET_RCOND, rcond, limits, rtol, mode)

    def working_bytes(self, n_actuators: int, task_dim: int) -> int:
        """Every set's Γ_S, its adjugate and numerators: about five copies of Γ_S per instance (measured 4.6); eight declared."""
        return set_temporaries_bytes(n_actuators, task_dim, copies=8)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        """The compiled LU kernel (adj(Γ_Sᵀ)w = det Γ_S · u_S) for the well-conditioned sets, and the adjugates of
        the others added by :func:`_finished_sums`; :meth:`_solve_adjugates` with ``kernel='generic'`` (and for
        ``transpose=False``)."""
        if self.kernel == "generic" or not getattr(self, "transpose", True):
            return self._solve_adjugates(problem)
        sets = primary_sets(problem.n_actuators, problem.task_dim)
        mode = ADJUGATE_SIGNED if self.keep_sign else ADJUGATE_PRINTED
        # as printed, an exactly singular set still adds its adj(Γ_Sᵀ)w (of rank 1, not 0): it goes with the poor ones
        floor = kernel_floor(problem.task_dim) if self.keep_sign else -1.0
        sums = kernels.mu_average_sets(problem.gamma, problem.wrench, sets, 1.0, ADJUGATE_SET_RCOND, floor, mode)
        torques = _finished_sums(problem, sets, sums, mode, 1.0)  # (it settles the dets of the poor sets)
        signs = np.sign(sums.dets).astype(np.int8) if self.keep_sign else np.ones(sums.dets.shape, dtype=np.int8)
        return SolveOutput(
            torques=torques,
            per_instance={"det_signs": signs},
            meta={"primary_sets": primary_set_labels(problem.n_actuators, problem.task_dim)},
        )

    def _solve_adjugates(self, problem: ForceProblem) -> SolveOutput:
        scale = _instance_scale(problem.gamma)
        gamma = problem.gamma / scale[:, None, None]
        numerators, dets = self._numerators(gamma, problem.wrench)
        exact = exactly_singular(hadamard_ratios(submatrices(gamma), dets), problem.task_dim)
        dets = np.where(exact, 0.0, dets)
        signs = np.sign(dets) if self.keep_sign else np.ones_like(dets)
        summed = scatter_to_actuators(signs[..., None] * numerators, problem.n_actuators).sum(axis=1)
        torques = summed / np.abs(dets).sum(axis=1)[:, None] / scale[:, None]
        return SolveOutput(
            torques=torques,
            per_instance={"det_signs": signs.astype(np.int8)},
            meta={"primary_sets": primary_set_labels(problem.n_actuators, problem.task_dim)},
        )

    def _numerators(self, gamma: Array, wrench: Array) -> tuple[Array, Array]:
        """adj(Γ_Sᵀ) w and det Γ_S of every set: closed-form adjugates for d ≤ 3, LU solves with the SVD adjugate
        only for the poorly conditioned sets beyond (:func:`scaled_basic_solutions_by_solve`)."""
        if gamma.shape[-1] <= 3:
            return scaled_basic_solutions(gamma, wrench)
        return scaled_basic_solutions_by_solve(gamma, wrench, ADJUGATE_SET_RCOND)


class PrintedEquation15(AdjugateAverage):
    """Eq. (15) exactly as printed: τ = Σ_S adj(Γ_S) w / Σ_S μ_S. Wrong on purpose.

    Registered as ``eq15-as-printed`` so that the benchmark can show its
    equilibrium residual. Two slips separate it from eq. (14):

    1. The sign. μ_S u_S = |det Γ_S| adj(Γ_Sᵀ) w / det Γ_S
       = sign(det Γ_S) adj(Γ_Sᵀ) w. Dropping sign(det Γ_S) flips every set with
       a negative determinant. Since Σ_S det Γ_S · u_S then replaces
       Σ_S μ_S u_S, Γᵀτ = w · Σ det Γ_S / Σ |det Γ_S|: equilibrium fails
       whenever the dets have mixed signs (or are all negative), and holds
       only, by accident, when no det is negative.
    2. The transpose. u_S solves Γ_Sᵀ u_S = w (eq. 9), so the adjugate is that
       of Γ_Sᵀ. By default (``transpose=True``) this class keeps the
       transpose, so that only the sign slip is shown; ``transpose=False``
       takes the typography literally, adj(Γ_S) w, which is wrong even when
       all signs agree (unless every Γ_S is symmetric).
    """

    capabilities = Capabilities(
        guarantees=Guarantees(deterministic=True, unique_solution=True, complete=True),
        performance=Performance(closed_form=True, cost="batch"),
        family="weighted average",
        paper_equation="15 (as printed)",
    )

    keep_sign = False

    def __init__(self, *, transpose: bool = True, kernel: str = "auto", rcond: float | None = None) -> None:
        super().__init__(kernel=kernel, rcond=rcond)
        self.transpose = bool(transpose)

    def _numerators(self, gamma: Array, wrench: Array) -> tuple[Array, Array]:
        if self.transpose:
            return super()._numerators(gamma, wrench)
        if gamma.shape[-1] > 3:
            return scaled_basic_solutions_by_solve(gamma, wrench, ADJUGATE_SET_RCOND, transpose=False)
        return np.einsum("...cij,...j->...ci", adjugate(submatrices(gamma)), wrench), determinants(gamma)


class _OneInstance:
    """Γ (1, r, d), w (1, d) and d of one instance: what :func:`_finished_sums` reads of a problem."""

    __slots__ = ("gamma", "wrench", "task_dim")

    def __init__(self, gamma: Array, wrench: Array) -> None:
        self.gamma, self.wrench, self.task_dim = gamma[None], wrench[None], gamma.shape[1]


def limit_form_completion(sets: np.ndarray, power: float, set_rcond: float, n_actuators: int, task_dim: int, rcond: float) -> Any:
    """``complete(gamma, wrench)`` → (τ, normalised weights) of eq. (14), ρ = μᵖ, by the compiled path of
    ``distribute`` itself (:func:`distributors.kernels.mu_average_sets`, then :func:`_finished_sums`, which adds the
    nearly singular sets' terms in limit form from their adjugates and drops the exactly singular ones), or None where
    Γ's rank is not certified. On the real robots some sets are nearly singular at every pose (two joints of one
    finger), which sends every call of the kernel's own fast path to ``distribute``."""
    floor = kernel_floor(task_dim)
    work, torques = np.empty((task_dim, task_dim)), np.empty(n_actuators)

    def complete(gamma: Array, wrench: Array) -> tuple[Array, Array] | None:
        gamma_scale, _ = kernels.instance.unit_scale_certified(gamma, wrench, rcond, work)
        if gamma_scale == 0.0:
            return None
        one = _OneInstance(gamma, wrench)
        sums = kernels.mu_average_sets(one.gamma, one.wrench, sets, power, set_rcond, floor)
        if task_dim >= 4:  # the completion compiled (the same steps and adjugate kernel as _finished_sums)
            row = (sums.accumulated[0], sums.totals, sums.scales, sums.weights[0], sums.dets[0], sums.poor[0])
            finish_limit_form_instance(gamma, wrench, sets, power, EXACTLY_SINGULAR, row, torques)
            answer = torques
        else:
            answer = _finished_sums(one, sets, sums, MU_WEIGHTS, power)[0]  # type: ignore[arg-type]
        with np.errstate(divide="ignore", invalid="ignore"):
            return answer, sums.weights[0] / sums.totals[0]

    return complete
