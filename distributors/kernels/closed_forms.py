"""Compiled kernels (numba) for the closed forms with d = 2: one pass per instance, fused.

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
from typing import Any

import numpy as np
from numba import njit

from distributors.distribution import Status, blank_texts
from distributors.kernels.warmup import read_only, warm_up
from distributors.problem import Array, ForceProblem

MU_POWER, R_WEIGHTS, SWITCH_MU, SWITCH_R, MASTER_SLAVE, MIN_NORM, PRINTED_EQ15 = range(7)
"""Method codes of :func:`closed_form_d2`."""

_OK, _SINGULAR, _INVALID = int(Status.OK), int(Status.SINGULAR), int(Status.INVALID)


@njit(cache=True, nogil=True, inline="always")
def _check(gamma, wrench, n, rcond, n_actuators):
    """Finite and rank test of instance n: the status code, and det(ΓᵀΓ) and the Gram entries.

    ``n_actuators`` is r, passed in so that a kernel specialised on r hands it down as a constant.
    """
    finite = np.isfinite(wrench[n, 0]) and np.isfinite(wrench[n, 1])
    g00 = 0.0
    g01 = 0.0
    g11 = 0.0
    for i in range(n_actuators):
        a0 = gamma[n, i, 0]
        a1 = gamma[n, i, 1]
        finite = finite and np.isfinite(a0) and np.isfinite(a1)
        g00 += a0 * a0
        g01 += a0 * a1
        g11 += a1 * a1
    if not finite:
        return _INVALID, 0.0, g00, g01, g11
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


MU_ONE, MU_TWO, MU_ANY = 0, 1, 2
"""Exponent cases of ρ = μᵖ: p = 1 and p = 2 need no power function."""


def _make_average(actuators: int, method: int, exponent: int):  # noqa: C901 - one kernel per (r, method, exponent)
    """Eq. (14) with ρ = μᵖ (``MU_POWER``) or r (``R_WEIGHTS``), or eq. (15) as printed (``PRINTED_EQ15``), for r = ``actuators``.

    The three arguments are closure constants that numba freezes, so the
    compiled kernel has fixed loop bounds (unrolled: about twice as fast as
    with r known only at run time) and only its own branch; numba caches each
    (r, method, exponent) on disk under its own key. One loop over the pairs
    computes each det Γ_S once, for the weights and for det(ΓᵀΓ) of the rank
    test; a non-finite input makes ``probe`` NaN.
    """
    ACTUATORS, METHOD, EXPONENT = actuators, method, exponent  # noqa: N806 - constants of the compiled kernel

    @njit(cache=True, nogil=True)
    def kernel(gamma, wrench, power, rcond, torques, status, residual, relative):
        count, n_actuators = gamma.shape[0], ACTUATORS
        accumulated = np.empty(n_actuators)
        for n in range(count):
            w0 = wrench[n, 0]
            w1 = wrench[n, 1]
            probe = w0 * 0.0 + w1 * 0.0
            g00 = 0.0
            g01 = 0.0
            g11 = 0.0
            for i in range(n_actuators):
                a0 = gamma[n, i, 0]
                a1 = gamma[n, i, 1]
                probe += a0 * 0.0 + a1 * 0.0
                g00 += a0 * a0
                g01 += a0 * a1
                g11 += a1 * a1
                accumulated[i] = 0.0
            total = 0.0
            gram_det = 0.0
            for i in range(n_actuators):
                a0 = gamma[n, i, 0]
                a1 = gamma[n, i, 1]
                for j in range(i + 1, n_actuators):
                    b0 = gamma[n, j, 0]
                    b1 = gamma[n, j, 1]
                    det = a0 * b1 - a1 * b0
                    gram_det += det * det
                    if METHOD == MU_POWER:
                        if EXPONENT == MU_ONE:
                            factor = np.float64(det > 0.0) - np.float64(det < 0.0)
                            total += abs(det)
                        elif EXPONENT == MU_TWO:
                            factor = det
                            total += det * det
                        else:
                            factor = math.copysign(abs(det) ** (power - 1.0), det) if det != 0.0 else 0.0
                            total += abs(det) ** power
                    elif METHOD == R_WEIGHTS:
                        weight, squared = _r_and_sigma(a0, a1, b0, b1, det)
                        factor = math.copysign(1.0 / squared, det) if squared > 0.0 and det != 0.0 else 0.0
                        total += weight
                    else:
                        factor = 1.0
                        total += abs(det)
                    accumulated[i] += factor * (w0 * b1 - w1 * b0)
                    accumulated[j] += factor * (a0 * w1 - a1 * w0)
            largest = 0.5 * (g00 + g11 + math.sqrt((g00 - g11) * (g00 - g11) + 4.0 * g01 * g01))
            if probe != 0.0:
                code = _INVALID
            elif not (largest > 0.0 and gram_det > rcond * rcond * largest * largest):
                code = _SINGULAR
            else:
                code = _OK
                inverse = 1.0 / total
                for i in range(n_actuators):
                    torques[n, i] = accumulated[i] * inverse
            _finish(gamma, wrench, n, torques, status, residual, relative, code, n_actuators)

    return kernel


_AVERAGES: dict[tuple[int, int, int], Any] = {}


def _average_d2(gamma, wrench, method, power, rcond, torques, status, residual, relative):
    """Run the kernel of (r, method, exponent of ρ = μᵖ: 1, 2 or any p), compiling it on first use."""
    exponent = (MU_ONE if power == 1.0 else MU_TWO if power == 2.0 else MU_ANY) if method == MU_POWER else MU_ONE
    key = (gamma.shape[1], method, exponent)
    if key not in _AVERAGES:
        _AVERAGES[key] = _make_average(*key)
    _AVERAGES[key](gamma, wrench, power, rcond, torques, status, residual, relative)


def _make_single_set(actuators: int):
    """The kernel of :func:`closed_form_d2` for one primary set per instance, specialised on r (see :func:`_make_average`)."""
    ACTUATORS = actuators  # noqa: N806 - a constant of the compiled kernel

    @njit(cache=True, nogil=True)
    def kernel(gamma, wrench, method, rcond, first, second, set_rcond, torques, status, residual, relative, chosen):
        """One primary set per instance: the best by μ (SWITCH_MU) or r (SWITCH_R), or a fixed one (MASTER_SLAVE)."""
        count, n_actuators = gamma.shape[0], ACTUATORS
        for n in range(count):
            code, _, _, _, _ = _check(gamma, wrench, n, rcond, n_actuators)
            chosen[n] = -1
            if code == _OK:
                best_i = first
                best_j = second
                if method != MASTER_SLAVE:
                    best = -1.0
                    for i in range(n_actuators):
                        a0 = gamma[n, i, 0]
                        a1 = gamma[n, i, 1]
                        for j in range(i + 1, n_actuators):
                            b0 = gamma[n, j, 0]
                            b1 = gamma[n, j, 1]
                            det = a0 * b1 - a1 * b0
                            score = abs(det) if method == SWITCH_MU else _r_and_sigma(a0, a1, b0, b1, det)[0]
                            if score > best:
                                best = score
                                best_i = i
                                best_j = j
                a0 = gamma[n, best_i, 0]
                a1 = gamma[n, best_i, 1]
                b0 = gamma[n, best_j, 0]
                b1 = gamma[n, best_j, 1]
                det = a0 * b1 - a1 * b0
                chosen[n] = best_i * n_actuators + best_j
                if det == 0.0 or (method == MASTER_SLAVE and _r_and_sigma(a0, a1, b0, b1, det)[0] <= set_rcond):
                    code = _SINGULAR
                else:
                    for i in range(n_actuators):
                        torques[n, i] = 0.0
                    torques[n, best_i] = (wrench[n, 0] * b1 - wrench[n, 1] * b0) / det
                    torques[n, best_j] = (a0 * wrench[n, 1] - a1 * wrench[n, 0]) / det
            _finish(gamma, wrench, n, torques, status, residual, relative, code, n_actuators)

    return kernel


def _make_min_norm(actuators: int):
    """The minimum-norm kernel, specialised on r (see :func:`_make_average`)."""
    ACTUATORS = actuators  # noqa: N806 - a constant of the compiled kernel

    @njit(cache=True, nogil=True)
    def kernel(gamma, wrench, rcond, torques, status, residual, relative):
        """τ = Γ(ΓᵀΓ)⁻¹w, det(ΓᵀΓ) by Cauchy–Binet."""
        count, n_actuators = gamma.shape[0], ACTUATORS
        for n in range(count):
            code, gram_det, g00, g01, g11 = _check(gamma, wrench, n, rcond, n_actuators)
            if code == _OK:
                y0 = (g11 * wrench[n, 0] - g01 * wrench[n, 1]) / gram_det
                y1 = (g00 * wrench[n, 1] - g01 * wrench[n, 0]) / gram_det
                for i in range(n_actuators):
                    torques[n, i] = gamma[n, i, 0] * y0 + gamma[n, i, 1] * y1
            _finish(gamma, wrench, n, torques, status, residual, relative, code, n_actuators)

    return kernel


_SINGLE_SETS: dict[int, Any] = {}
_MIN_NORMS: dict[int, Any] = {}


def _single_set_d2(gamma, wrench, method, rcond, first, second, set_rcond, torques, status, residual, relative, chosen):
    """One primary set per instance: the best by μ (SWITCH_MU) or r (SWITCH_R), or a fixed one (MASTER_SLAVE)."""
    actuators = gamma.shape[1]
    if actuators not in _SINGLE_SETS:
        _SINGLE_SETS[actuators] = _make_single_set(actuators)
    _SINGLE_SETS[actuators](gamma, wrench, method, rcond, first, second, set_rcond, torques, status, residual, relative, chosen)


def _min_norm_d2(gamma, wrench, rcond, torques, status, residual, relative):
    """τ = Γ(ΓᵀΓ)⁻¹w, det(ΓᵀΓ) by Cauchy–Binet."""
    actuators = gamma.shape[1]
    if actuators not in _MIN_NORMS:
        _MIN_NORMS[actuators] = _make_min_norm(actuators)
    _MIN_NORMS[actuators](gamma, wrench, rcond, torques, status, residual, relative)



def run_compiled(
    problem: ForceProblem, method: int, kernel: str, **options: Any
) -> tuple[Array, np.ndarray, Array, Array, np.ndarray] | None:
    """The compiled path of a closed form for a flat problem, with the messages :meth:`Distributor.distribute` gives.

    Returns None when the generic path must be used (``kernel='generic'`` or
    d ≠ 2). Instances that :func:`~distributors.problem.prepare_problem`
    found invalid (non-finite Γ, w or limits) are INVALID here too.
    """
    if kernel == "generic" or problem.task_dim != 2:
        return None
    torques, status, residual, relative, chosen = closed_form_d2(problem.gamma, problem.wrench, method, **options)
    invalid = ~problem.valid
    status[invalid] = _INVALID
    torques[invalid] = np.nan
    residual[invalid] = relative[invalid] = np.nan
    messages = blank_texts(problem.size)
    messages[status == _INVALID] = "non-finite entry in gamma, wrench or limits"
    singular = status == _SINGULAR
    set_singular = singular & (chosen >= 0)
    messages[singular & ~set_singular] = "rank of gamma is below d"
    if set_singular.any():
        n_actuators = problem.n_actuators
        fixed = options.get("primary") if method == MASTER_SLAVE else None
        for k in np.flatnonzero(set_singular):
            members = fixed if fixed is not None else (chosen[k] // n_actuators, chosen[k] % n_actuators)
            messages[k] = f"primary set {','.join(str(i + 1) for i in members)} is singular"
    return torques, status, residual, relative, messages


def closed_form_d2(
    gamma: Array,
    wrench: Array,
    method: int,
    *,
    power: float = 1.0,
    rcond: float | None = None,
    primary: tuple[int, int] = (0, 1),
    set_rcond: float | None = None,
) -> tuple[Array, np.ndarray, Array, Array, np.ndarray]:
    """Run one d = 2 closed form over a flat batch.

    Parameters
    ----------
    gamma : Array, shape (N, r, 2)
    wrench : Array, shape (N, 2)
    method : int
        One of the method codes of this module.
    power : float
        p of ρ = μᵖ (``MU_POWER``).
    rcond : float, optional
        Rank threshold (default max(r, 2)·eps, as the generic path).
    primary : (int, int)
        The fixed set of ``MASTER_SLAVE`` (0-based).
    set_rcond : float, optional
        ``MASTER_SLAVE``: the set is singular when r_S ≤ set_rcond (default 2·eps).

    Returns
    -------
    torques : Array, shape (N, r)
    status : ndarray of int8, shape (N,)
    residual, relative_residual : Array, shape (N,)
    chosen : ndarray of int64, shape (N,)
        The set used by the switching methods, as i·r + j (−1 otherwise).
    """
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    wrench = np.ascontiguousarray(wrench, dtype=np.float64)
    count, n_actuators = gamma.shape[:2]
    if rcond is None:
        rcond = max(n_actuators, 2) * np.finfo(np.float64).eps
    torques = np.empty((count, n_actuators))
    status = np.empty(count, dtype=np.int8)
    residual = np.empty(count)
    relative = np.empty(count)
    chosen = np.empty(count, dtype=np.int64)
    chosen.fill(-1)
    if method in (MU_POWER, R_WEIGHTS, PRINTED_EQ15):
        _average_d2(gamma, wrench, method, float(power), float(rcond), torques, status, residual, relative)
    elif method in (SWITCH_MU, SWITCH_R, MASTER_SLAVE):
        first, second = sorted(primary)
        threshold = 2 * np.finfo(np.float64).eps if set_rcond is None else set_rcond
        _single_set_d2(
            gamma, wrench, method, float(rcond), first, second, float(threshold), torques, status, residual, relative, chosen
        )
    elif method == MIN_NORM:
        _min_norm_d2(gamma, wrench, float(rcond), torques, status, residual, relative)
    else:
        raise ValueError(f"unknown method code {method!r}")
    return torques, status, residual, relative, chosen


@warm_up
def _compile_closed_forms() -> None:
    three = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]])
    four = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, -1.0]]])
    wrench = np.array([[1.0, 2.0]])
    for example in (three, four):  # the kernels are specialised on r: the suite's r = 3 and 4
        for gamma, load in ((example, wrench), read_only(example, wrench)):
            for method, power in ((MU_POWER, 1.0), (MU_POWER, 2.0), (MU_POWER, 3.0), (R_WEIGHTS, 1.0), (PRINTED_EQ15, 1.0)):
                closed_form_d2(gamma, load, method, power=power)
            for method in (SWITCH_MU, SWITCH_R, MASTER_SLAVE, MIN_NORM):
                closed_form_d2(gamma, load, method)
