"""Independent checks of solver answers, from the problem data alone.

A backend's own claim ("solved") is never taken on trust: every QP and LP
answer is re-checked here for equilibrium (eq. 7) and limits, and whether a
problem with limits is feasible at all is decided by a separate LP.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from distributors.base import equilibrium_residuals, limit_violations
from distributors.problem import Array


def limit_scale(lower: Array | None, upper: Array | None) -> float:
    """max(1, largest finite |limit|): the scale of limit tolerances."""
    finite = [np.abs(b[np.isfinite(b)]) for b in (lower, upper) if b is not None]
    values = np.concatenate(finite) if finite else np.zeros(0)
    return float(max(1.0, values.max(initial=0.0)))


def check_answer(
    gamma: Array,
    wrench: Array,
    lower: Array | None,
    upper: Array | None,
    torques: Array | None,
    *,
    equilibrium_rtol: float,
    limit_atol: float,
) -> str:
    """Re-check one answer; '' when it passes, else what failed.

    Parameters
    ----------
    gamma : Array, shape (r, d)
    wrench : Array, shape (d,)
    lower, upper : Array, shape (r,), or None
    torques : Array, shape (r,), or None
    equilibrium_rtol : float
        Bound on the relative residual of eq. (7).
    limit_atol : float
        Bound on the limit violation, relative to :func:`limit_scale`.
    """
    if torques is None:
        return "no solution vector returned"
    torques = np.asarray(torques, dtype=np.float64).reshape(-1)
    if torques.shape != (gamma.shape[0],) or not np.isfinite(torques).all():
        return f"solution vector is malformed or non-finite (shape {torques.shape})"
    _, relative = equilibrium_residuals(gamma[None], wrench[None], torques[None])
    if not relative[0] <= equilibrium_rtol:
        return f"inaccurate: relative equilibrium residual {relative[0]:.3g} > {equilibrium_rtol:.3g}"
    violation = limit_violations(
        torques[None],
        None if lower is None else lower[None],
        None if upper is None else upper[None],
    )[0]
    if not violation <= limit_atol * limit_scale(lower, upper):
        return f"inaccurate: limit violation {violation:.3g}"
    return ""


def power_of_two(value: float) -> float:
    """The power of two nearest to ``value`` (1 for 0 or non-finite): scaling by it is exact in floating point."""
    if not (np.isfinite(value) and value > 0):
        return 1.0
    return float(2.0 ** np.round(np.log2(value)))


def box_feasible(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None) -> bool | None:
    """Whether some τ satisfies Γᵀτ = w and lower ≤ τ ≤ upper (HiGHS LP).

    Returns ``None`` if the LP itself ends without a verdict. The LP sees the
    data at unit scale (Γ/a, w/b, limits·a/b with a, b powers of two near
    max|Γ| and max|w|), so that HiGHS's absolute tolerances mean the same at
    every scale.
    """
    n_actuators = gamma.shape[0]
    gamma_scale = power_of_two(float(np.abs(gamma).max(initial=0.0)))
    wrench_scale = power_of_two(float(np.abs(wrench).max(initial=0.0)))
    torque_scale = wrench_scale / gamma_scale
    gamma, wrench = gamma / gamma_scale, wrench / wrench_scale
    low = np.full(n_actuators, -np.inf) if lower is None else lower / torque_scale
    high = np.full(n_actuators, np.inf) if upper is None else upper / torque_scale
    bounds = [(None if np.isinf(a) else a, None if np.isinf(b) else b) for a, b in zip(low, high)]
    result = linprog(np.zeros(n_actuators), A_eq=gamma.T, b_eq=wrench, bounds=bounds, method="highs")
    if result.status == 0:
        return True
    if result.status == 2:
        return False
    return None


def qp_optimality(
    gamma: Array,
    torques: Array,
    weights: Array,
    lower: Array | None,
    upper: Array | None,
    *,
    rtol: float = 1e-6,
) -> str:
    """The KKT conditions of min ½τᵀWτ s.t. Γᵀτ = w, lower ≤ τ ≤ upper, where they are cheap to check.

    Stationarity: ν = Wτ − Γλ must vanish on the free actuators, be ≤ 0 at an
    upper limit and ≥ 0 at a lower one (ν = ν_lower − ν_upper with both
    multipliers non-negative). λ is fitted on the free rows; the
    check applies when those rows have rank d (otherwise λ is not determined
    by them and '' is returned). Equilibrium and the limits themselves are
    :func:`check_answer`'s job.

    Parameters
    ----------
    gamma : Array, shape (r, d)
    torques : Array, shape (r,)
        A τ that already passed :func:`check_answer`.
    weights : Array, shape (r,)
        The diagonal of W.
    rtol : float
        Tolerance relative to ‖Wτ‖∞ (and to the limit scale for activity).

    Returns
    -------
    str
        '' when the conditions hold (or cannot be checked cheaply), else what fails.
    """
    n_actuators, task_dim = gamma.shape
    gradient = weights * torques
    scale = max(float(np.abs(gradient).max(initial=0.0)), np.finfo(float).tiny)
    band = rtol * limit_scale(lower, upper)
    at_upper = np.zeros(n_actuators, dtype=bool) if upper is None else np.isfinite(upper) & (torques >= upper - band)
    at_lower = np.zeros(n_actuators, dtype=bool) if lower is None else np.isfinite(lower) & (torques <= lower + band)
    free = ~(at_upper | at_lower)
    if np.linalg.matrix_rank(gamma[free]) < task_dim:
        return ""
    multipliers = np.linalg.lstsq(gamma[free], gradient[free], rcond=None)[0]
    bound_multipliers = gradient - gamma @ multipliers
    stationarity = float(np.abs(bound_multipliers[free]).max(initial=0.0)) / scale
    if stationarity > rtol:
        return f"not optimal: KKT stationarity residual {stationarity:.3g} > {rtol:.3g}"
    wrong_sign = np.concatenate([bound_multipliers[at_upper], -bound_multipliers[at_lower]]) / scale
    if wrong_sign.size and wrong_sign.max() > rtol:
        return f"not optimal: a limit multiplier has the wrong sign ({wrong_sign.max():.3g})"
    return ""
