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

import numpy as np
from numba import njit

from distributors.base import equilibrium_residuals
from distributors.distribution import Status, blank_texts
from distributors.problem import Array, ForceProblem, rank_threshold

_OK, _SINGULAR, _INVALID = int(Status.OK), int(Status.SINGULAR), int(Status.INVALID)

_RESCALE = 5
"""A status that never leaves this package: the instance is out of the safe range, solve it again on Γ/s."""

SAFE_LOW, SAFE_HIGH = 2.0**-200, 2.0**200
"""max|Γ| outside this range means products of four entries of Γ would underflow or overflow."""

CompiledResult = tuple[Array, np.ndarray, Array, Array, np.ndarray]
"""τ, status, residual, relative residual and messages of every instance, as :meth:`Distributor.distribute` gives them."""


@njit(cache=True, nogil=True, inline="always")
def _check(gamma, wrench, n, rcond, n_actuators):
    """Finite and rank test of instance n: the status code, and det(ΓᵀΓ) and the Gram entries.

    ``n_actuators`` is r, passed in so that a kernel specialised on r hands it down as a constant.
    """
    finite = np.isfinite(wrench[n, 0]) and np.isfinite(wrench[n, 1])
    g00 = 0.0
    g01 = 0.0
    g11 = 0.0
    size = 0.0
    for i in range(n_actuators):
        a0 = gamma[n, i, 0]
        a1 = gamma[n, i, 1]
        finite = finite and np.isfinite(a0) and np.isfinite(a1)
        size = max(size, abs(a0), abs(a1))
        g00 += a0 * a0
        g01 += a0 * a1
        g11 += a1 * a1
    if not finite:
        return _INVALID, 0.0, g00, g01, g11
    if size > 0.0 and not (SAFE_LOW < size < SAFE_HIGH):
        return _RESCALE, 0.0, g00, g01, g11
    gram_det = 0.0
    for i in range(n_actuators):
        for j in range(i + 1, n_actuators):
            det = gamma[n, i, 0] * gamma[n, j, 1] - gamma[n, i, 1] * gamma[n, j, 0]
            gram_det += det * det
    largest = 0.5 * (g00 + g11 + np.sqrt((g00 - g11) * (g00 - g11) + 4.0 * g01 * g01))
    if not (largest > 0.0 and gram_det > rcond * rcond * largest * largest):
        return _SINGULAR, gram_det, g00, g01, g11
    return _OK, gram_det, g00, g01, g11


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
    """The rank threshold of the generic path for d = 2 (:func:`~distributors.problem.rank_threshold`)."""
    return rank_threshold(n_actuators, 2, rcond)


def at_unit_scale(gamma: Array, wrench: Array, first: tuple, run) -> tuple:
    """The outputs ``first`` of a d = 2 kernel (τ, status, residual, relative, ...), with the instances it flagged
    as out of range (max|Γ| outside [SAFE_LOW, SAFE_HIGH]) computed again by ``run`` on Γ/s.

    s is the power of two near max|Γ|, so Γ/s is exact and τ(Γ) = τ(Γ/s)/s
    (eq. 7 is homogeneous), unless τ(Γ/s)/s leaves the float range: the
    residuals are recomputed from the τ returned and the original data.
    The usual range pays one comparison per instance.
    """
    flagged = np.flatnonzero(first[1] == _RESCALE)
    if flagged.size == 0:
        return first
    size = np.abs(gamma[flagged]).reshape(flagged.size, -1).max(axis=1)
    scale = np.ldexp(1.0, -np.frexp(size)[1])
    again = run(np.ascontiguousarray(gamma[flagged] * scale[:, None, None]), np.ascontiguousarray(wrench[flagged]))
    again[0][:] = again[0] * scale[:, None]
    # τ·s may underflow (or overflow) where Γ/s is fine: the residuals are those of the τ returned, recomputed
    with np.errstate(all="ignore"):
        again[2][:], again[3][:] = equilibrium_residuals(gamma[flagged], wrench[flagged], again[0])
    for full, part in zip(first, again):
        full[flagged] = part
    first[1][first[1] == _RESCALE] = _SINGULAR  # not reached: Γ/s is in range
    return first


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
    if not problem.valid.all():
        invalid = ~problem.valid
        status[invalid] = _INVALID
        torques[invalid] = np.nan
        residual[invalid] = relative[invalid] = np.nan
    messages = blank_texts(problem.size)
    not_ok = np.flatnonzero(status != _OK)  # one pass over the statuses; the rest only where they are not OK
    if not_ok.size:
        codes = status[not_ok]
        messages[not_ok[codes == _INVALID]] = "non-finite entry in gamma, wrench or limits"
        messages[not_ok[codes == _SINGULAR]] = "rank of gamma is below d"
    for k, label in (singular_sets or {}).items():
        if status[k] == _SINGULAR:
            messages[k] = f"primary set {label} is singular"
    return torques, status, residual, relative, messages
