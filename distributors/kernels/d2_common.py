"""What the compiled d = 2 closed forms share: the finite and rank test, the residuals, the messages.

Each kernel reads Γ (N, r, 2) and w (N, 2) once and writes τ (N, r), a status
and the equilibrium residuals, doing in one pass what the generic numpy path
does in several: the finite check, the rank test, the solution and the
residual. They exist beside the generic (any r, d) implementations, which stay
the reference; the tests check that the two agree.

For d = 2 everything is closed form. For the primary set S = {i, j}, with
Γ_S's rows (a, b) = (Γᵢ, Γⱼ):

- det Γ_S = a₀b₁ − a₁b₀, and u_S = (w₀b₁ − w₁b₀, a₀w₁ − a₁w₀)/det Γ_S (eq. 9);
- ρ_S u_S = sign(det Γ_S)·|det Γ_S|^(p−1)·(numerator) for ρ = μᵖ, so no
  division by a vanishing determinant ever happens (eqs. 14, 15);
- r_S = σ_min/σ_max = |det Γ_S|/σ_max², σ_max² = (F + √(F² − 4 det²))/2,
  F = ‖Γ_S‖²_F (eq. 10);
- det(ΓᵀΓ) = Σ_S det Γ_S² (Cauchy–Binet), so the rank test σ_min > rcond·σ_max
  reads det(ΓᵀΓ) > rcond²·λ_max², λ_max the largest eigenvalue of ΓᵀΓ;
- min-norm: τ = Γ(ΓᵀΓ)⁻¹w with that determinant.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from distributors.distribution import Status, blank_texts
from distributors.problem import Array, ForceProblem

_OK, _SINGULAR, _INVALID = int(Status.OK), int(Status.SINGULAR), int(Status.INVALID)

CompiledResult = tuple[Array, np.ndarray, Array, Array, np.ndarray]
"""τ, status, residual, relative residual and messages of every instance, as :meth:`Distributor.distribute` gives them."""


@njit(cache=True, nogil=True, inline="always")
def _check(gamma, wrench, n, rcond, n_actuators):
    """Finite and rank test of instance n: the status code, det(ΓᵀΓ), the Gram entries, and the factor 1/s.

    The test is made on Γ/s, with s the power of two nearest max|Γ| (exact), so
    that it is scale-free across the whole float range; det(ΓᵀΓ) and the Gram
    entries returned are those of Γ/s (times 1/s⁴ and 1/s² of Γ's).
    ``n_actuators`` is r, passed in so that a kernel specialised on r hands it down as a constant.
    """
    finite = np.isfinite(wrench[n, 0]) and np.isfinite(wrench[n, 1])
    size = 0.0
    for i in range(n_actuators):
        finite = finite and np.isfinite(gamma[n, i, 0]) and np.isfinite(gamma[n, i, 1])
        size = max(size, abs(gamma[n, i, 0]), abs(gamma[n, i, 1]))
    if not finite:
        return _INVALID, 0.0, 0.0, 0.0, 0.0, 1.0
    inverse = math.ldexp(1.0, -math.frexp(size)[1]) if size > 0.0 and size < np.inf else 1.0
    g00 = 0.0
    g01 = 0.0
    g11 = 0.0
    for i in range(n_actuators):
        a0 = gamma[n, i, 0] * inverse
        a1 = gamma[n, i, 1] * inverse
        g00 += a0 * a0
        g01 += a0 * a1
        g11 += a1 * a1
    gram_det = 0.0
    for i in range(n_actuators):
        for j in range(i + 1, n_actuators):
            det = (gamma[n, i, 0] * inverse) * (gamma[n, j, 1] * inverse) - (gamma[n, i, 1] * inverse) * (gamma[n, j, 0] * inverse)
            gram_det += det * det
    largest = 0.5 * (g00 + g11 + np.sqrt((g00 - g11) * (g00 - g11) + 4.0 * g01 * g01))
    if not (largest > 0.0 and gram_det > rcond * rcond * largest * largest):
        return _SINGULAR, gram_det, g00, g01, g11, inverse
    return _OK, gram_det, g00, g01, g11, inverse


@njit(cache=True, nogil=True, inline="always")
def _finish(gamma, wrench, n, torques, status, residual, relative, code, n_actuators):
    """Write the status; NaN τ unless OK; the residuals of eq. (7) (``n_actuators`` as in :func:`_check`)."""
    status[n] = code
    if code != _OK:
        for i in range(n_actuators):
            torques[n, i] = np.nan
        residual[n] = np.nan
        relative[n] = np.nan
        return
    balanced0 = 0.0
    balanced1 = 0.0
    size0 = 0.0
    size1 = 0.0
    for i in range(n_actuators):
        t = torques[n, i]
        balanced0 += gamma[n, i, 0] * t
        balanced1 += gamma[n, i, 1] * t
        size0 += abs(gamma[n, i, 0] * t)
        size1 += abs(gamma[n, i, 1] * t)
    worst = max(abs(balanced0 - wrench[n, 0]), abs(balanced1 - wrench[n, 1]))
    scale = max(abs(wrench[n, 0]), abs(wrench[n, 1])) + max(size0, size1)
    residual[n] = worst
    relative[n] = worst / scale if scale > 0.0 else worst


@njit(cache=True, nogil=True, inline="always")
def _r_and_sigma(a0, a1, b0, b1, det):
    frobenius = a0 * a0 + a1 * a1 + b0 * b0 + b1 * b1
    squared = 0.5 * (frobenius + np.sqrt(max(frobenius * frobenius - 4.0 * det * det, 0.0)))
    return (abs(det) / squared if squared > 0.0 else 0.0), squared


def default_rcond(n_actuators: int, rcond: float | None) -> float:
    """The rank threshold of the generic path, max(r, 2)·eps, unless one is given."""
    return float(max(n_actuators, 2) * np.finfo(np.float64).eps if rcond is None else rcond)


def outputs(gamma: Array) -> tuple[Array, np.ndarray, Array, Array]:
    """Empty τ (N, r), status (N,), residual and relative residual (N,) for a kernel to fill."""
    count, n_actuators = gamma.shape[:2]
    return np.empty((count, n_actuators)), np.empty(count, dtype=np.int8), np.empty(count), np.empty(count)


def with_messages(
    problem: ForceProblem,
    torques: Array,
    status: np.ndarray,
    residual: Array,
    relative: Array,
    singular_sets: dict[int, str] | None = None,
) -> CompiledResult:
    """The kernel's outputs with the messages :meth:`Distributor.distribute` gives.

    Instances that :func:`~distributors.problem.prepare_problem` found invalid
    (non-finite Γ, w or limits) are INVALID here too. ``singular_sets`` maps an
    instance to the label (1-based, e.g. '1,3') of the primary set whose
    singularity made it SINGULAR; the others are SINGULAR for the whole Γ.
    """
    invalid = ~problem.valid
    status[invalid] = _INVALID
    torques[invalid] = np.nan
    residual[invalid] = relative[invalid] = np.nan
    messages = blank_texts(problem.size)
    messages[status == _INVALID] = "non-finite entry in gamma, wrench or limits"
    messages[status == _SINGULAR] = "rank of gamma is below d"
    for k, label in (singular_sets or {}).items():
        if status[k] == _SINGULAR:
            messages[k] = f"primary set {label} is singular"
    return torques, status, residual, relative, messages
