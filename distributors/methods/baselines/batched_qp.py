"""The limits QP for a whole batch at once: an exact dual (semismooth Newton) method, vectorised.

min ½τᵀWτ s.t. Γᵀτ = w, lower ≤ τ ≤ upper, with W diagonal, has the dual

    min_λ q(λ) = Σᵢ ψᵢ((Γλ)ᵢ) − wᵀλ,   ψᵢ(s) = max_{lᵢ ≤ t ≤ uᵢ} (s t − ½ Wᵢ t²),

whose gradient is Γᵀτ(λ) − w with τ(λ) = clip(W⁻¹Γλ, lower, upper). Newton
steps on the free actuators, H = Γᵀ D W⁻¹ Γ (D the free set), with a
backtracking line search on q, reach the exact active set in a few steps;
τ(λ) is then the optimum (the KKT conditions hold by construction). All
instances iterate together, in a compiled kernel (``kernel="generic"``: the
same iteration in numpy). Instances that do not converge (an
infeasible box, a degenerate active set) are handed to quadprog, one by one,
and every answer is checked like any solver's (equilibrium, limits, KKT).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from distributors.backends import backend
from distributors.checks.pipeline import DEFAULT_TIME_LIMIT, Attempt, Stage, Tolerances, solve_in_stages
from distributors.checks.verification import infeasibility_certificate
from distributors.core.capabilities import Guarantees, Performance
from distributors.core.distribution import SolverReport, Status, blank_texts
from distributors.core.distributor import Capabilities, Distributor, SolveOutput
from distributors.core.problem import Array, ForceProblem
from distributors.kernels import dual_newton_compiled, screen_box_qp, validated_kernel
from distributors.methods.baselines.qp import EXACT_PARTNERS, backend_stage, diagonal_weights, kkt_check, validated_weights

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
    ``Distribution.solver.iterations`` holds its Newton steps there (and
    quadprog's iterations where quadprog answered). An instance whose dual
    diverges is ``INFEASIBLE`` when the final direction is a Farkas
    certificate (checked, see :func:`infeasibility_certificate`), and goes to
    quadprog otherwise.
    """

    capabilities = Capabilities(
        guarantees=Guarantees(
            honours_limits=True,
            solves_rank_deficient=True,
            balances_wrench=True,
            deterministic=True,
            unique_solution=True,
            complete=True,
        ),
        tolerances=Tolerances(limit_atol=1e-8),
        performance=Performance(cost="batch"),
        family="baseline",
    )

    def __init__(self, weights: Sequence[float] | None = None, *, kernel: str = "auto", rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        self.weights = validated_weights(weights)
        self.kernel = validated_kernel(kernel)

    def stages(self, n_actuators: int) -> list[Stage]:
        """The dual Newton method on the whole batch, then quadprog and daqp (called directly) for what it leaves."""
        weights = diagonal_weights(self.weights, n_actuators)
        if self.kernel == "generic":
            newton = Stage(attempt=self._dual_newton(weights), scaling="instance", optimality=kkt_check(weights))
        else:
            newton = Stage(attempt=self._dual_newton(weights), scaling="instance", judge=self._compiled_judge(weights))
        quadprog, partner = (
            backend_stage(backend(name), weights, solver_options={}, time_limit=DEFAULT_TIME_LIMIT, direct=True)
            for name in ("quadprog", EXACT_PARTNERS["quadprog"])
        )
        return [newton, quadprog, replace(partner, after_certificates=True)]

    def _dual_newton(self, weights: Array):
        def attempt(problem: ForceProblem) -> Attempt:
            size, n_actuators = problem.size, problem.n_actuators
            lower = np.full((size, n_actuators), -np.inf) if problem.lower is None else problem.lower
            upper = np.full((size, n_actuators), np.inf) if problem.upper is None else problem.upper
            if self.kernel == "generic":
                with np.errstate(invalid="ignore", over="ignore"):
                    torques, converged, iterations, multipliers = dual_newton(problem.gamma, problem.wrench, weights, lower, upper)
            else:
                torques, converged, iterations, multipliers = dual_newton_compiled(
                    problem.gamma,
                    problem.wrench,
                    weights,
                    lower,
                    upper,
                    tolerance=TOLERANCE,
                    max_iterations=MAX_ITERATIONS,
                    line_search_steps=LINE_SEARCH_STEPS,
                    diverged=DIVERGED,
                )
            report = SolverReport(
                claimed_solved=converged, solver_status=blank_texts(size), iterations=iterations, wall_time=np.full(size, np.nan)
            )
            proven = infeasibility_certificate(problem.gamma, problem.wrench, lower, upper, multipliers)
            if not proven.any():
                return Attempt(torques=torques, report=report)
            messages = blank_texts(size)
            messages[proven] = "limits cannot balance the wrench (a Farkas certificate from the diverging dual)"
            if_rejected = np.where(proven, Status.INFEASIBLE, Status.OK).astype(np.int8)
            return Attempt(torques=torques, report=report, if_rejected=if_rejected, messages=messages)

        return attempt

    def _compiled_judge(self, weights: Array):
        """The equilibrium, limit and KKT checks in compiled code (the tests hold them to the numpy checks)."""

        def judge(problem: ForceProblem, torques: Array, attempt: Attempt) -> np.ndarray:
            converged = attempt.report.claimed_solved
            return converged & screen_box_qp(
                problem.gamma,
                problem.wrench,
                -np.inf if problem.lower is None else problem.lower,
                np.inf if problem.upper is None else problem.upper,
                np.where(converged[:, None], torques, np.nan),
                weights,
                equilibrium_rtol=self.capabilities.equilibrium_rtol,
                limit_atol=self.capabilities.limit_atol,
            )

        return judge

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        tolerances = Tolerances(self.capabilities.equilibrium_rtol, self.capabilities.limit_atol)
        output, answered_by = solve_in_stages(problem, self.stages(problem.n_actuators), tolerances)
        output.per_instance["batched"] = answered_by == 0
        return output
