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


def box_feasible(gamma: Array, wrench: Array, lower: Array | None, upper: Array | None) -> bool | None:
    """Whether some τ satisfies Γᵀτ = w and lower ≤ τ ≤ upper (HiGHS LP).

    Returns ``None`` if the LP itself ends without a verdict.
    """
    n_actuators = gamma.shape[0]
    low = np.full(n_actuators, -np.inf) if lower is None else lower
    high = np.full(n_actuators, np.inf) if upper is None else upper
    bounds = [(None if np.isinf(a) else a, None if np.isinf(b) else b) for a, b in zip(low, high)]
    result = linprog(np.zeros(n_actuators), A_eq=gamma.T, b_eq=wrench, bounds=bounds, method="highs")
    if result.status == 0:
        return True
    if result.status == 2:
        return False
    return None
