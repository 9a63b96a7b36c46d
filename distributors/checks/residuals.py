"""The two checks every answer gets, computed from the problem data: the equilibrium residual (eq. 7) and the limit
violation."""

from __future__ import annotations

import numpy as np

from distributors.core.problem import Array
from distributors.core.rows import row_any, row_max


def equilibrium_residuals(gamma: Array, wrench: Array, torques: Array) -> tuple[Array, Array]:
    """Absolute and relative equilibrium residuals of eq. (7).

    Parameters
    ----------
    gamma : Array, shape (N, r, d)
    wrench : Array, shape (N, d)
    torques : Array, shape (N, r)

    Returns
    -------
    residual : Array, shape (N,)
        ‖Γᵀτ − w‖∞.
    relative_residual : Array, shape (N,)
        residual / (‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼ τᵢ|); 0 when that scale is 0.
    """
    with np.errstate(invalid="ignore", over="ignore"):
        balanced = np.einsum("nrd,nr->nd", gamma, torques)
        residual = row_max(np.abs(balanced - wrench), initial=0.0)
        scale = row_max(np.abs(wrench), initial=0.0) + row_max(np.einsum("nrd,nr->nd", np.abs(gamma), np.abs(torques)), initial=0.0)
        relative = np.where(scale > 0, residual / np.where(scale > 0, scale, 1.0), residual)
    unanswered = row_any(np.isnan(torques))
    residual[unanswered] = np.nan
    relative[unanswered] = np.nan
    return residual, relative


def limit_violations(torques: Array, lower: Array | None, upper: Array | None) -> Array:
    """Largest amount, per instance, by which τ (N, r) leaves [lower, upper]."""
    violation = np.zeros(torques.shape[0])
    with np.errstate(invalid="ignore"):
        if lower is not None:
            violation = np.maximum(violation, row_max(np.nan_to_num(lower - torques, nan=0.0), initial=0.0))
        if upper is not None:
            violation = np.maximum(violation, row_max(np.nan_to_num(torques - upper, nan=0.0), initial=0.0))
    violation[row_any(np.isnan(torques))] = np.nan
    return violation
