"""The limits QP for a whole batch at once: an exact dual (semismooth Newton) method, vectorised.

min ½τᵀWτ s.t. Γᵀτ = w, lower ≤ τ ≤ upper, with W diagonal, has the dual

    min_λ q(λ) = Σᵢ ψᵢ((Γλ)ᵢ) − wᵀλ,   ψᵢ(s) = max_{lᵢ ≤ t ≤ uᵢ} (s t − ½ Wᵢ t²),

whose gradient is Γᵀτ(λ) − w with τ(λ) = clip(W⁻¹Γλ, lower, upper). Newton
steps on the free actuators, H = Γᵀ D W⁻¹ Γ (D the free set), with a
backtracking line search on q, reach the exact active set in a few steps;
τ(λ) is then the optimum (the KKT conditions hold by construction). All
instances iterate together in numpy. Instances that do not converge (an
infeasible box, a degenerate active set) are handed to quadprog, one by one,
and every answer is checked like any solver's (equilibrium, limits, KKT).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from distributors.base import Capabilities, Distributor, SolveOutput
from distributors.distribution import Status, blank_texts
from distributors.kernels import dual_newton_compiled, screen_box_qp, validated_kernel
from distributors.problem import Array, ForceProblem
from distributors.qp import QuadraticProgram, _diagonal_weights, _scales, _validated_weights
from distributors.verification import check_answers, infeasibility_certificate, qp_optimality_batch

MAX_ITERATIONS = 30
TOLERANCE = 1e-13
"""Converged when ‖Γᵀτ − w‖∞ ≤ TOLERANCE · (‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼτᵢ|), at unit scale."""
LINE_SEARCH_STEPS = 30
DIVERGED = 1e10
"""|λ| beyond this (at unit scale) means the dual is unbounded: the box is infeasible, and quadprog decides."""


def _clip(values: Array, lower: Array, upper: Array) -> Array:
    return np.minimum(np.maximum(values, lower), upper)


def _dual(gamma: Array, wrench: Array, inverse: Array, weights: Array, lower: Array, upper: Array, multipliers: Array):
    """q(λ), τ(λ) and the free mask, per instance."""
    signal = np.einsum("nrd,nd->nr", gamma, multipliers)
    torques = _clip(signal * inverse, lower, upper)
    value = (signal * torques - 0.5 * weights * torques**2).sum(axis=1) - (wrench * multipliers).sum(axis=1)
    free = (signal * inverse > lower) & (signal * inverse < upper)
    return value, torques, free


def dual_newton(
    gamma: Array, wrench: Array, weights: Array, lower: Array, upper: Array, *, tolerance: float = TOLERANCE
) -> tuple[Array, np.ndarray, np.ndarray, Array]:
    """Run the batched dual Newton method on unit-scale data.

    Returns
    -------
    torques : Array, shape (N, r)
    converged : ndarray of bool, shape (N,)
    iterations : ndarray of int, shape (N,)
    multipliers : Array, shape (N, d)
        The final λ (for an infeasible box, a direction along which q falls).
    """
    count, n_actuators, task_dim = gamma.shape
    inverse = 1.0 / weights
    normal = np.einsum("nri,nrj->nij", gamma * inverse[None, :, None], gamma)
    identity = np.eye(task_dim)
    # a tiny ridge keeps nearly singular instances from stopping the batch; they just do not converge
    ridge = 1e-14 * np.maximum(np.trace(normal, axis1=1, axis2=2), 1e-300)
    multipliers = np.linalg.solve(normal + ridge[:, None, None] * identity, wrench[..., None])[..., 0]
    value, torques, free = _dual(gamma, wrench, inverse, weights, lower, upper, multipliers)
    converged = np.zeros(count, dtype=bool)
    given_up = np.zeros(count, dtype=bool)
    iterations = np.zeros(count, dtype=np.int64)
    active = np.arange(count)
    for _ in range(MAX_ITERATIONS + 1):
        g, t = gamma[active], torques[active]
        gradient = np.einsum("nrd,nr->nd", g, t) - wrench[active]
        scale = np.abs(wrench[active]).max(axis=1) + np.einsum("nrd,nr->nd", np.abs(g), np.abs(t)).max(axis=1)
        done = np.abs(gradient).max(axis=1) <= tolerance * np.maximum(scale, 1e-300)
        converged[active[done]] = True
        diverged = ~done & ~(np.abs(multipliers[active]).max(axis=1) < DIVERGED)
        given_up[active[diverged]] = True
        keep = ~done & ~diverged
        active, gradient = active[keep], gradient[keep]
        if active.size == 0 or _ == MAX_ITERATIONS:
            break
        iterations[active] += 1
        masked = gamma[active] * (free[active] * inverse)[..., None]
        hessian = np.einsum("nri,nrj->nij", masked, gamma[active])
        # Levenberg–Marquardt damping: gradient-like steps where the free rows do not span, Newton steps near the end
        full = np.trace(normal[active], axis1=1, axis2=2)
        damping = full * (1e-12 + 1e-3 * np.minimum(1.0, np.abs(gradient).max(axis=1)))
        hessian = hessian + damping[:, None, None] * identity
        step = -np.linalg.solve(hessian, gradient[..., None])[..., 0]
        slope = (gradient * step).sum(axis=1)
        alpha = np.ones(active.size)
        accepted = np.zeros(active.size, dtype=bool)
        best = multipliers[active].copy()
        for _search in range(LINE_SEARCH_STEPS):
            pending = np.flatnonzero(~accepted)
            if pending.size == 0:
                break
            rows = active[pending]
            trial = multipliers[rows] + alpha[pending, None] * step[pending]
            trial_value, _, _ = _dual(gamma[rows], wrench[rows], inverse, weights, lower[rows], upper[rows], trial)
            ok = trial_value <= value[rows] + 1e-4 * alpha[pending] * slope[pending] + 1e-15 * np.abs(value[rows])
            best[pending[ok]] = trial[ok]
            accepted[pending[ok]] = True
            alpha[pending[~ok]] *= 0.5
        moved = active[accepted]
        multipliers[moved] = best[accepted]
        value[moved], torques[moved], free[moved] = _dual(
            gamma[moved], wrench[moved], inverse, weights, lower[moved], upper[moved], multipliers[moved]
        )
        given_up[active[~accepted]] = True  # no descent: leave it to the fallback
        active = active[accepted]
    return torques, converged, iterations, multipliers


class BatchedQuadraticProgram(Distributor):
    """The limits QP of :class:`QuadraticProgram`, solved for the whole batch by the dual Newton method.

    Registered as ``qp-batched``. Same problem, same answers (the minimiser is
    unique), same checks; instances the batched method does not settle go to
    quadprog.

    Parameters
    ----------
    weights : sequence of float, optional
        Positive diagonal of W. Default: all ones.
    kernel : {'auto', 'compiled', 'generic'}
        'auto' and 'compiled': the dual Newton method in compiled code, one
        instance after another (:func:`distributors.kernels.dual_newton_compiled`);
        'generic': the numpy reference, :func:`dual_newton`, which moves the
        whole batch one step at a time. The two take the same steps; the tests
        hold them to each other.
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).

    Notes
    -----
    ``info['batched']`` marks the instances the batched method solved;
    ``info['iterations']`` holds its Newton steps. An instance whose dual
    diverges is ``INFEASIBLE`` when the final direction is a Farkas
    certificate (checked, see :func:`infeasibility_certificate`), and goes to
    quadprog otherwise.
    """

    capabilities = Capabilities(honours_limits=True, closed_form=False, equilibrium_rtol=1e-9, limit_atol=1e-8)

    def __init__(self, weights: Sequence[float] | None = None, *, kernel: str = "auto", rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        self.weights = _validated_weights(weights)
        self.kernel = validated_kernel(kernel)

    def _checked_in_numpy(self, problem: ForceProblem, torques: Array, converged: np.ndarray, weights: Array) -> np.ndarray:
        """Whether each answer passes :func:`check_answers` and the KKT check (the numpy reference)."""
        problems = check_answers(
            problem.gamma,
            problem.wrench,
            problem.lower,
            problem.upper,
            torques,
            converged,
            equilibrium_rtol=self.capabilities.equilibrium_rtol,
            limit_atol=self.capabilities.limit_atol,
        )
        good = converged & (problems == "")
        if good.any():
            index = np.flatnonzero(good)
            verdicts = qp_optimality_batch(
                problem.gamma[index],
                torques[index],
                weights,
                None if problem.lower is None else problem.lower[index],
                None if problem.upper is None else problem.upper[index],
            )
            good[index[verdicts != ""]] = False
        return good

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        size, n_actuators = problem.size, problem.n_actuators
        weights = _diagonal_weights(self.weights, n_actuators)
        gamma_scale, wrench_scale = _scales(problem, "instance")
        torque_scale = wrench_scale / gamma_scale
        lower = np.full((size, n_actuators), -np.inf) if problem.lower is None else problem.lower / torque_scale[:, None]
        upper = np.full((size, n_actuators), np.inf) if problem.upper is None else problem.upper / torque_scale[:, None]
        unit_gamma, unit_wrench = problem.gamma / gamma_scale[:, None, None], problem.wrench / wrench_scale[:, None]
        if self.kernel == "generic":
            with np.errstate(invalid="ignore", over="ignore"):
                scaled, converged, iterations, multipliers = dual_newton(unit_gamma, unit_wrench, weights, lower, upper)
        else:
            scaled, converged, iterations, multipliers = dual_newton_compiled(
                unit_gamma,
                unit_wrench,
                weights,
                lower,
                upper,
                tolerance=TOLERANCE,
                max_iterations=MAX_ITERATIONS,
                line_search_steps=LINE_SEARCH_STEPS,
                diverged=DIVERGED,
            )
        torques = scaled * torque_scale[:, None]
        if self.kernel == "generic":
            good = converged & self._checked_in_numpy(problem, torques, converged, weights)
        else:  # the same checks, compiled (tests hold the two to each other)
            good = converged & screen_box_qp(
                problem.gamma,
                problem.wrench,
                -np.inf if problem.lower is None else problem.lower,
                np.inf if problem.upper is None else problem.upper,
                np.where(converged[:, None], torques, np.nan),
                weights,
                equilibrium_rtol=self.capabilities.equilibrium_rtol,
                limit_atol=self.capabilities.limit_atol,
            )
        status = np.full(size, Status.OK, dtype=np.int8)
        messages = blank_texts(size)
        claimed = good.copy()
        proven = ~good & infeasibility_certificate(unit_gamma, unit_wrench, lower, upper, multipliers)
        status[proven] = Status.INFEASIBLE
        messages[proven] = "limits cannot balance the wrench (a Farkas certificate from the diverging dual)"
        rest = np.flatnonzero(~good & ~proven)
        if rest.size:
            fallback = QuadraticProgram("quadprog", weights=self.weights, rcond=self.rcond)._solve(problem.subset(rest))
            torques[rest] = fallback.torques
            status[rest] = fallback.status
            messages[rest] = fallback.messages
            claimed[rest] = fallback.per_instance["claimed_solved"]
        torques[status != Status.OK] = np.nan
        return SolveOutput(
            torques=torques,
            status=status,
            messages=messages,
            per_instance={"batched": good, "iterations": iterations, "claimed_solved": claimed},
        )
