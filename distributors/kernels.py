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


KERNELS = ("auto", "compiled", "generic")
"""'auto': the compiled kernel where one exists (d = 2), else the generic path; 'generic': always numpy."""


def validated_kernel(kernel: str) -> str:
    """``kernel`` if it is one of :data:`KERNELS`, else a ValueError naming it."""
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {', '.join(map(repr, KERNELS))}; got {kernel!r}")
    return kernel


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


@njit(cache=True, nogil=True)
def _min_peak_d2(gamma, wrench, torques, bound, settled):  # noqa: C901 - one pass per instance
    """min ‖τ‖∞ s.t. Γᵀτ = w for d = 2 without limits, through its dual, with a lower bound per instance.

    The LP's dual is max wᵀλ s.t. ‖Γλ‖₁ ≤ 1, so the optimal peak is
    ‖w‖ / min_s Σᵢ |Γᵢ·(ŵ + s n̂)|, ŵ = w/‖w‖, n̂ ⟂ ŵ: a weighted median over
    the breakpoints cᵢ = −(Γᵢ·ŵ)/(Γᵢ·n̂) with weights |Γᵢ·n̂|. At that λ every
    actuator with Γᵢλ ≠ 0 sits at ±t (complementary slackness) and the one at
    the median is free, so t and its τ_k solve a 2 × 2 system. ``bound`` is
    wᵀλ/‖Γλ‖₁, a lower bound on the peak of any τ that balances w (weak
    duality): the caller accepts τ only if its peak meets it. ``settled`` is
    False where this construction does not apply (ties at the median, a
    singular 2 × 2 system); those go to the LP solver.
    """
    count, n_actuators = gamma.shape[0], gamma.shape[1]
    along = np.empty(n_actuators)
    across = np.empty(n_actuators)
    breakpoint_ = np.empty(n_actuators)
    order = np.empty(n_actuators, dtype=np.int64)
    for n in range(count):
        settled[n] = False
        bound[n] = np.nan
        w0 = wrench[n, 0]
        w1 = wrench[n, 1]
        size = math.hypot(w0, w1)
        if size == 0.0:
            for i in range(n_actuators):
                torques[n, i] = 0.0
            bound[n] = 0.0
            settled[n] = True
            continue
        u0 = w0 / size
        u1 = w1 / size
        total = 0.0
        used = 0
        for i in range(n_actuators):
            along[i] = gamma[n, i, 0] * u0 + gamma[n, i, 1] * u1
            across[i] = -gamma[n, i, 0] * u1 + gamma[n, i, 1] * u0
            if across[i] != 0.0:
                breakpoint_[i] = -along[i] / across[i]
                total += abs(across[i])
                order[used] = i
                used += 1
        if total == 0.0:
            continue
        for a in range(1, used):  # insertion sort of the breakpoints (r is small)
            current = order[a]
            b = a - 1
            while b >= 0 and breakpoint_[order[b]] > breakpoint_[current]:
                order[b + 1] = order[b]
                b -= 1
            order[b + 1] = current
        cumulative = 0.0
        median = order[used - 1]
        for a in range(used):
            cumulative += abs(across[order[a]])
            if cumulative >= 0.5 * total:
                median = order[a]
                break
        s = breakpoint_[median]
        v0 = 0.0
        v1 = 0.0
        tied = False
        one_norm = 0.0
        for i in range(n_actuators):
            y = along[i] + s * across[i]
            one_norm += abs(y)
            if i == median:
                continue
            if abs(y) <= 1e-12 * (abs(along[i]) + abs(s * across[i])):
                tied = True
            sign = 1.0 if y > 0.0 else -1.0
            torques[n, i] = sign
            v0 += sign * gamma[n, i, 0]
            v1 += sign * gamma[n, i, 1]
        k0 = gamma[n, median, 0]
        k1 = gamma[n, median, 1]
        det = v0 * k1 - v1 * k0
        if tied or det == 0.0 or one_norm == 0.0:
            continue
        peak = (w0 * k1 - w1 * k0) / det
        free = (v0 * w1 - v1 * w0) / det
        for i in range(n_actuators):
            torques[n, i] = torques[n, i] * peak
        torques[n, median] = free
        bound[n] = size / one_norm
        settled[n] = True


def min_peak_d2(gamma: Array, wrench: Array) -> tuple[Array, Array, np.ndarray]:
    """The d = 2, no-limits minimum-peak τ of a flat batch, with its dual bound (see :func:`_min_peak_d2`).

    Returns
    -------
    torques : Array, shape (N, r)
        Meaningful only where ``settled``.
    bound : Array, shape (N,)
        wᵀλ/‖Γλ‖₁ ≤ the optimal peak, for the dual point λ found.
    settled : ndarray of bool, shape (N,)
    """
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    wrench = np.ascontiguousarray(wrench, dtype=np.float64)
    count, n_actuators = gamma.shape[:2]
    torques = np.empty((count, n_actuators))
    bound = np.empty(count)
    settled = np.empty(count, dtype=np.bool_)
    _min_peak_d2(gamma, wrench, torques, bound, settled)
    return torques, bound, settled


def compile_all() -> None:
    """Compile every kernel of this module now (e.g. once, before forking worker processes that then share them).

    Every kernel is cached on disk after its first compilation, so this is
    quick after the first run on a machine.
    """
    gamma = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]])
    wrench = np.array([[1.0, 2.0]])
    four = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, -1.0]]])
    for method, power in ((MU_POWER, 1.0), (MU_POWER, 2.0), (MU_POWER, 3.0), (R_WEIGHTS, 1.0), (PRINTED_EQ15, 1.0)):
        for example in (gamma, four):  # the eq. (14) kernels are specialised on r: the suite's r = 3 and 4
            closed_form_d2(example, wrench, method, power=power)
    for method in (SWITCH_MU, SWITCH_R, MASTER_SLAVE, MIN_NORM):
        closed_form_d2(gamma, wrench, method)
    min_peak_d2(gamma, wrench)


@njit(cache=True, nogil=True, inline="always")
def _support(gamma, n, lower, upper, nu0, nu1, t):
    """h(t) = Σᵢ max over τᵢ ∈ [max(lᵢ, −t), min(uᵢ, t)] of (ν·Γᵢ) τᵢ, and its slope just left of t."""
    value = 0.0
    slope = 0.0
    for i in range(gamma.shape[1]):
        y = nu0 * gamma[n, i, 0] + nu1 * gamma[n, i, 1]
        if y > 0.0:
            high = upper[n, i]
            if t < high:
                value += y * t
                slope += y
            elif t == high:
                value += y * high
                slope += y
            else:
                value += y * high
        elif y < 0.0:
            low = lower[n, i]
            if -t > low:
                value += y * (-t)
                slope -= y
            elif -t == low:
                value += y * low
                slope -= y
            else:
                value += y * low
    return value, slope


@njit(cache=True, nogil=True)
def _min_peak_limits_d2(gamma, wrench, lower, upper, torques, bound, settled):  # noqa: C901 - one pass per instance
    """min ‖τ‖∞ s.t. Γᵀτ = w, lower ≤ τ ≤ upper, for d = 2, with a lower bound per instance.

    τ is feasible at peak t iff w lies in the zonotope Z(t) = Σᵢ Γᵢ[max(lᵢ, −t), min(uᵢ, t)],
    a polygon whose edges are parallel to the Γᵢ: w ∈ Z(t) iff ν·w ≤ h_ν(t) for
    the 2r normals ν = ±Γᵢ^⟂, each h_ν concave, piecewise linear and
    non-decreasing in t. So t* is the largest over ν of the least t with
    h_ν(t) ≥ ν·w (found on the breakpoints −lᵢ, uᵢ), and w lies on the edge of
    the binding ν: every actuator sits at the end of its interval that ν
    points to, except the one parallel to the edge, which solves eq. (7).
    ``bound`` is the Lagrangian dual value at λ = ν/h'_ν(t*), a lower bound on
    the peak of any feasible τ (weak duality), at least the box bound
    maxᵢ max(lᵢ, −uᵢ, 0); the caller accepts τ only if its peak meets it.
    ``settled`` is False where the construction does not apply (the binding
    t is the box bound, two actuators parallel to the edge, no crossing).
    """
    count, n_actuators = gamma.shape[0], gamma.shape[1]
    points = np.empty(2 * n_actuators + 1)
    for n in range(count):
        settled[n] = False
        bound[n] = np.nan
        w0 = wrench[n, 0]
        w1 = wrench[n, 1]
        box = 0.0
        for i in range(n_actuators):
            box = max(box, lower[n, i], -upper[n, i])
        used = 1
        points[0] = box
        for i in range(n_actuators):
            if np.isfinite(upper[n, i]) and upper[n, i] > box:
                points[used] = upper[n, i]
                used += 1
            if np.isfinite(lower[n, i]) and -lower[n, i] > box:
                points[used] = -lower[n, i]
                used += 1
        best_t = -1.0
        best_slope = 0.0
        best_edge = -1
        best_sign = 0.0
        feasible = True
        for edge in range(n_actuators):
            for sign in (1.0, -1.0):
                nu0 = -sign * gamma[n, edge, 1]
                nu1 = sign * gamma[n, edge, 0]
                if nu0 == 0.0 and nu1 == 0.0:
                    continue
                target = nu0 * w0 + nu1 * w1
                below = -1.0  # the largest point with h < target
                below_value = 0.0
                for p in range(used):
                    value, _ = _support(gamma, n, lower, upper, nu0, nu1, points[p])
                    if value < target and points[p] > below:
                        below = points[p]
                        below_value = value
                if below < 0.0:
                    t_edge = box
                    slope = 0.0
                else:
                    above = np.inf
                    for p in range(used):
                        if points[p] > below and points[p] < above:
                            above = points[p]
                    if np.isfinite(above):
                        above_value, _ = _support(gamma, n, lower, upper, nu0, nu1, above)
                        slope = (above_value - below_value) / (above - below)
                    else:
                        _, slope = _support(gamma, n, lower, upper, nu0, nu1, below + 1.0)
                    if not slope > 0.0:
                        feasible = False
                        continue
                    t_edge = below + (target - below_value) / slope
                if t_edge > best_t:
                    best_t = t_edge
                    best_slope = slope
                    best_edge = edge
                    best_sign = sign
        if not feasible or best_edge < 0 or not best_t > box or not best_slope > 0.0:
            continue
        t = best_t
        nu0 = -best_sign * gamma[n, best_edge, 1]
        nu1 = best_sign * gamma[n, best_edge, 0]
        size = math.hypot(nu0, nu1)
        r0 = w0
        r1 = w1
        parallel = False
        for i in range(n_actuators):
            if i == best_edge:
                continue
            y = nu0 * gamma[n, i, 0] + nu1 * gamma[n, i, 1]
            if abs(y) <= 1e-12 * size * math.hypot(gamma[n, i, 0], gamma[n, i, 1]):
                parallel = True
            value = min(upper[n, i], t) if y > 0.0 else max(lower[n, i], -t)
            torques[n, i] = value
            r0 -= gamma[n, i, 0] * value
            r1 -= gamma[n, i, 1] * value
        if parallel:
            continue
        g0 = gamma[n, best_edge, 0]
        g1 = gamma[n, best_edge, 1]
        torques[n, best_edge] = (g0 * r0 + g1 * r1) / (g0 * g0 + g1 * g1)
        # the dual value at λ = ν / slope: λᵀw + min over t ≥ box of (t − h_λ(t)), checked on every breakpoint
        scale = 1.0 / best_slope
        l0 = nu0 * scale
        l1 = nu1 * scale
        far = -np.inf
        for p in range(used):
            far = max(far, points[p])
        _, far_slope = _support(gamma, n, lower, upper, l0, l1, far + 1.0)
        if far_slope > 1.0:
            continue
        least = np.inf
        for p in range(used + 1):
            at = points[p] if p < used else t
            value, _ = _support(gamma, n, lower, upper, l0, l1, at)
            least = min(least, at - value)
        bound[n] = max(l0 * w0 + l1 * w1 + least, box)
        settled[n] = True


def min_peak_limits_d2(gamma: Array, wrench: Array, lower: Array, upper: Array) -> tuple[Array, Array, np.ndarray]:
    """The d = 2 minimum-peak τ within limits of a flat batch, with its dual bound (see :func:`_min_peak_limits_d2`)."""
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    wrench = np.ascontiguousarray(wrench, dtype=np.float64)
    count, n_actuators = gamma.shape[:2]
    lower = np.ascontiguousarray(np.broadcast_to(lower, (count, n_actuators)), dtype=np.float64)
    upper = np.ascontiguousarray(np.broadcast_to(upper, (count, n_actuators)), dtype=np.float64)
    torques = np.empty((count, n_actuators))
    bound = np.empty(count)
    settled = np.empty(count, dtype=np.bool_)
    _min_peak_limits_d2(gamma, wrench, lower, upper, torques, bound, settled)
    return torques, bound, settled


@njit(cache=True, nogil=True, inline="always")
def _box_dual(gamma, wrench, n, inverse, weights, lower, upper, multipliers, signal, torques, free):
    """q(λ) of the limits QP's dual at instance n; τ(λ) = clip(W⁻¹Γλ) and the free mask into the work arrays."""
    n_actuators, task_dim = gamma.shape[1], gamma.shape[2]
    value = 0.0
    for i in range(n_actuators):
        s = 0.0
        for j in range(task_dim):
            s += gamma[n, i, j] * multipliers[j]
        signal[i] = s
        unclipped = s * inverse[i]
        t = min(max(unclipped, lower[n, i]), upper[n, i])
        torques[i] = t
        free[i] = unclipped > lower[n, i] and unclipped < upper[n, i]
        value += s * t - 0.5 * weights[i] * t * t
    for j in range(task_dim):
        value -= wrench[n, j] * multipliers[j]
    return value


@njit(cache=True, nogil=True, inline="always")
def _eliminate(matrix, vector):
    """Gaussian elimination with partial pivoting, in place (matrix → U, vector → L⁻¹Pv); returns det(matrix).

    Stops at an exactly zero pivot (the determinant is then 0).
    """
    size = vector.shape[0]
    det = 1.0
    for column in range(size):
        pivot = column
        for row in range(column + 1, size):
            if abs(matrix[row, column]) > abs(matrix[pivot, column]):
                pivot = row
        if pivot != column:
            for k in range(size):
                matrix[column, k], matrix[pivot, k] = matrix[pivot, k], matrix[column, k]
            vector[column], vector[pivot] = vector[pivot], vector[column]
            det = -det
        det *= matrix[column, column]
        if matrix[column, column] == 0.0:
            return 0.0
        for row in range(column + 1, size):
            factor = matrix[row, column] / matrix[column, column]
            for k in range(column, size):
                matrix[row, k] -= factor * matrix[column, k]
            vector[row] -= factor * vector[column]
    return det


@njit(cache=True, nogil=True, inline="always")
def _back_substitute(matrix, vector, out):
    """out = U⁻¹ vector for the upper triangle U that :func:`_eliminate` left in ``matrix``."""
    size = vector.shape[0]
    for row in range(size - 1, -1, -1):
        total = vector[row]
        for k in range(row + 1, size):
            total -= matrix[row, k] * out[k]
        out[row] = total / matrix[row, row]


@njit(cache=True, nogil=True, inline="always")
def _solve_small(matrix, vector, out):
    """out = matrix⁻¹ vector (matrix and vector are overwritten); NaN if the matrix is exactly singular."""
    if _eliminate(matrix, vector) == 0.0:
        out[:] = np.nan
        return
    _back_substitute(matrix, vector, out)


@njit(cache=True, nogil=True)
def _dual_newton_kernel(  # noqa: C901 - one instance at a time, the steps of the numpy reference in order
    gamma,
    wrench,
    weights,
    lower,
    upper,
    tolerance,
    max_iterations,
    line_search_steps,
    diverged,
    torques,
    converged,
    iterations,
    multipliers,
):
    """The dual Newton method of :func:`distributors.batched_qp.dual_newton`, per instance (see there)."""
    count, n_actuators, task_dim = gamma.shape
    inverse = 1.0 / weights
    signal = np.empty(n_actuators)
    current = np.empty(n_actuators)
    trial_torques = np.empty(n_actuators)
    free = np.empty(n_actuators, dtype=np.bool_)
    trial_free = np.empty(n_actuators, dtype=np.bool_)
    normal = np.empty((task_dim, task_dim))
    hessian = np.empty((task_dim, task_dim))
    right = np.empty(task_dim)
    gradient = np.empty(task_dim)
    step = np.empty(task_dim)
    lam = np.empty(task_dim)
    trial = np.empty(task_dim)
    for n in range(count):
        converged[n] = False
        iterations[n] = 0
        trace = 0.0
        for a in range(task_dim):
            for b in range(task_dim):
                total = 0.0
                for i in range(n_actuators):
                    total += gamma[n, i, a] * inverse[i] * gamma[n, i, b]
                normal[a, b] = total
            trace += normal[a, a]
        ridge = 1e-14 * max(trace, 1e-300)
        for a in range(task_dim):
            for b in range(task_dim):
                hessian[a, b] = normal[a, b] + (ridge if a == b else 0.0)
            right[a] = wrench[n, a]
        _solve_small(hessian, right, lam)
        value = _box_dual(gamma, wrench, n, inverse, weights, lower, upper, lam, signal, current, free)
        for it in range(max_iterations + 1):
            largest = 0.0
            scale_w = 0.0
            scale_t = 0.0
            for j in range(task_dim):
                g = -wrench[n, j]
                size = 0.0
                for i in range(n_actuators):
                    g += gamma[n, i, j] * current[i]
                    size += abs(gamma[n, i, j]) * abs(current[i])
                gradient[j] = g
                largest = max(largest, abs(g))
                scale_w = max(scale_w, abs(wrench[n, j]))
                scale_t = max(scale_t, size)
            if largest <= tolerance * max(scale_w + scale_t, 1e-300):
                converged[n] = True
                break
            biggest = 0.0
            for j in range(task_dim):
                biggest = max(biggest, abs(lam[j]))
            if not biggest < diverged or it == max_iterations:
                break
            iterations[n] += 1
            damping = trace * (1e-12 + 1e-3 * min(1.0, largest))
            for a in range(task_dim):
                for b in range(task_dim):
                    total = 0.0
                    for i in range(n_actuators):
                        if free[i]:
                            total += gamma[n, i, a] * inverse[i] * gamma[n, i, b]
                    hessian[a, b] = total + (damping if a == b else 0.0)
                right[a] = -gradient[a]
            _solve_small(hessian, right, step)
            slope = 0.0
            for j in range(task_dim):
                slope += gradient[j] * step[j]
            alpha = 1.0
            accepted = False
            for _ in range(line_search_steps):
                for j in range(task_dim):
                    trial[j] = lam[j] + alpha * step[j]
                trial_value = _box_dual(gamma, wrench, n, inverse, weights, lower, upper, trial, signal, trial_torques, trial_free)
                if trial_value <= value + 1e-4 * alpha * slope + 1e-15 * abs(value):
                    accepted = True
                    break
                alpha *= 0.5
            if not accepted:
                break  # no descent: leave it to the fallback
            for j in range(task_dim):
                lam[j] = trial[j]
            value = _box_dual(gamma, wrench, n, inverse, weights, lower, upper, lam, signal, current, free)
        for i in range(n_actuators):
            torques[n, i] = current[i]
        for j in range(task_dim):
            multipliers[n, j] = lam[j]


def dual_newton_compiled(
    gamma: Array,
    wrench: Array,
    weights: Array,
    lower: Array,
    upper: Array,
    *,
    tolerance: float,
    max_iterations: int,
    line_search_steps: int,
    diverged: float,
) -> tuple[Array, np.ndarray, np.ndarray, Array]:
    """The batched dual Newton method of :mod:`distributors.batched_qp`, one instance at a time in compiled code."""
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    count, n_actuators, task_dim = gamma.shape
    torques = np.empty((count, n_actuators))
    converged = np.empty(count, dtype=np.bool_)
    iterations = np.empty(count, dtype=np.int64)
    multipliers = np.empty((count, task_dim))
    _dual_newton_kernel(
        gamma,
        np.ascontiguousarray(wrench, dtype=np.float64),
        np.ascontiguousarray(weights, dtype=np.float64),
        np.ascontiguousarray(lower, dtype=np.float64),
        np.ascontiguousarray(upper, dtype=np.float64),
        float(tolerance),
        int(max_iterations),
        int(line_search_steps),
        float(diverged),
        torques,
        converged,
        iterations,
        multipliers,
    )
    return torques, converged, iterations, multipliers


@njit(cache=True, nogil=True)
def _screen_box_qp(  # noqa: C901 - the checks of check_answers and qp_optimality_batch, fused, per instance
    gamma, wrench, lower, upper, torques, weights, equilibrium_rtol, limit_atol, kkt_rtol, passes
):
    """Whether each answer passes every check of :func:`~distributors.verification.check_answers` and
    :func:`~distributors.verification.qp_optimality_batch`, recomputed here from (Γ, w, limits, τ) alone."""
    count, n_actuators, task_dim = gamma.shape
    at_upper = np.empty(n_actuators, dtype=np.bool_)
    at_lower = np.empty(n_actuators, dtype=np.bool_)
    normal = np.empty((task_dim, task_dim))
    work = np.empty((task_dim, task_dim))
    right = np.empty(task_dim)
    rhs = np.empty(task_dim)
    lam = np.empty(task_dim)
    tiny = np.finfo(np.float64).tiny
    for n in range(count):
        passes[n] = False
        finite = True
        for i in range(n_actuators):
            finite = finite and np.isfinite(torques[n, i])
        if not finite:
            continue
        residual = 0.0
        size_w = 0.0
        size_t = 0.0
        for j in range(task_dim):
            balanced = 0.0
            size = 0.0
            for i in range(n_actuators):
                balanced += gamma[n, i, j] * torques[n, i]
                size += abs(gamma[n, i, j]) * abs(torques[n, i])
            residual = max(residual, abs(balanced - wrench[n, j]))
            size_w = max(size_w, abs(wrench[n, j]))
            size_t = max(size_t, size)
        scale = size_w + size_t
        relative = residual / scale if scale > 0.0 else residual
        if not relative <= equilibrium_rtol:
            continue
        limit_scale = 1.0
        violation = 0.0
        for i in range(n_actuators):
            if np.isfinite(lower[n, i]):
                limit_scale = max(limit_scale, abs(lower[n, i]))
                violation = max(violation, lower[n, i] - torques[n, i])
            if np.isfinite(upper[n, i]):
                limit_scale = max(limit_scale, abs(upper[n, i]))
                violation = max(violation, torques[n, i] - upper[n, i])
        if not violation <= limit_atol * limit_scale:
            continue
        band = kkt_rtol * limit_scale
        gradient_scale = tiny
        for i in range(n_actuators):
            gradient_scale = max(gradient_scale, abs(weights[i] * torques[n, i]))
            at_upper[i] = np.isfinite(upper[n, i]) and torques[n, i] >= upper[n, i] - band
            at_lower[i] = np.isfinite(lower[n, i]) and torques[n, i] <= lower[n, i] + band
        for a in range(task_dim):
            total_right = 0.0
            for b in range(task_dim):
                total = 0.0
                for i in range(n_actuators):
                    if not (at_upper[i] or at_lower[i]):
                        total += gamma[n, i, a] * gamma[n, i, b]
                normal[a, b] = total
            for i in range(n_actuators):
                if not (at_upper[i] or at_lower[i]):
                    total_right += gamma[n, i, a] * weights[i] * torques[n, i]
            right[a] = total_right
        if task_dim == 2:
            first, off, last = normal[0, 0], normal[0, 1], normal[1, 1]
            determinant = first * last - off * off
            half_trace = 0.5 * (first + last)
            spread = math.sqrt(max(half_trace * half_trace - determinant, 0.0))
            smallest = half_trace - spread
            largest = half_trace + spread
        else:
            for a in range(task_dim):
                for b in range(task_dim):
                    work[a, b] = normal[a, b]
            eigenvalues = np.linalg.eigvalsh(work)
            smallest = eigenvalues[0]
            largest = eigenvalues[task_dim - 1]
            determinant = 1.0
        condition = largest / smallest if smallest != 0.0 else np.inf
        usable = np.isfinite(condition) and smallest > 0.0 and condition < 1e12
        if usable:
            if task_dim == 2:
                lam[0] = (normal[1, 1] * right[0] - normal[0, 1] * right[1]) / determinant
                lam[1] = (normal[0, 0] * right[1] - normal[0, 1] * right[0]) / determinant
            else:
                for a in range(task_dim):
                    for b in range(task_dim):
                        work[a, b] = normal[a, b]
                    rhs[a] = right[a]
                _solve_small(work, rhs, lam)
            stationarity = 0.0
            wrong_sign = -np.inf
            for i in range(n_actuators):
                multiplier = weights[i] * torques[n, i]
                for j in range(task_dim):
                    multiplier -= gamma[n, i, j] * lam[j]
                if at_upper[i]:
                    wrong_sign = max(wrong_sign, multiplier)
                if at_lower[i]:
                    wrong_sign = max(wrong_sign, -multiplier)
                if not (at_upper[i] or at_lower[i]):
                    stationarity = max(stationarity, abs(multiplier))
            if stationarity / gradient_scale > kkt_rtol or wrong_sign / gradient_scale > kkt_rtol:
                continue
        passes[n] = True


def screen_box_qp(
    gamma: Array,
    wrench: Array,
    lower: Array,
    upper: Array,
    torques: Array,
    weights: Array,
    *,
    equilibrium_rtol: float,
    limit_atol: float,
    kkt_rtol: float = 1e-6,
) -> np.ndarray:
    """Per instance, whether τ passes the equilibrium, limit and KKT checks (see :func:`_screen_box_qp`).

    The compiled twin of :func:`~distributors.verification.check_answers` followed by
    :func:`~distributors.verification.qp_optimality_batch`, for whole batches that are
    expected to pass; the tests hold the two to each other.
    """
    count = gamma.shape[0]
    passes = np.empty(count, dtype=np.bool_)
    _screen_box_qp(
        np.ascontiguousarray(gamma, dtype=np.float64),
        np.ascontiguousarray(wrench, dtype=np.float64),
        np.ascontiguousarray(np.broadcast_to(lower, torques.shape), dtype=np.float64),
        np.ascontiguousarray(np.broadcast_to(upper, torques.shape), dtype=np.float64),
        np.ascontiguousarray(torques, dtype=np.float64),
        np.ascontiguousarray(weights, dtype=np.float64),
        float(equilibrium_rtol),
        float(limit_atol),
        float(kkt_rtol),
        passes,
    )
    return passes


@njit(cache=True, nogil=True)
def _mu_average_any(gamma, wrench, sets, power, set_rcond, torques, weights, flagged):  # noqa: C901
    """Eq. (14) with ρ = μᵖ for any (r, d), one instance at a time: an LU of every Γ_Sᵀ gives det Γ_S and u_S.

    As in the numpy path, Γ is first divided by max|Γ| (τ scales back), and a
    set whose Hadamard ratio |det Γ_S| / ∏ₖ‖rowₖ Γ_S‖ is at most ``set_rcond``
    would lose digits in the solve; such an instance is ``flagged`` and left
    to the numpy path, which evaluates those sets in limit form.
    """
    count, n_actuators, task_dim = gamma.shape
    n_sets = sets.shape[0]
    matrix = np.empty((task_dim, task_dim))
    vector = np.empty(task_dim)
    solution = np.empty(task_dim)
    accumulated = np.empty(n_actuators)
    for n in range(count):
        flagged[n] = False
        scale = 0.0
        for i in range(n_actuators):
            for j in range(task_dim):
                scale = max(scale, abs(gamma[n, i, j]))
        if scale == 0.0:
            scale = 1.0
        for i in range(n_actuators):
            accumulated[i] = 0.0
        total = 0.0
        for c in range(n_sets):
            norms = 1.0
            for k in range(task_dim):
                row = 0.0
                for j in range(task_dim):
                    value = gamma[n, sets[c, k], j] / scale
                    matrix[j, k] = value  # Γ_Sᵀ
                    row += value * value
                norms *= math.sqrt(row)
                vector[k] = wrench[n, k]
            det = _eliminate(matrix, vector)  # an LU of Γ_Sᵀ, applied to w as it goes
            hadamard = abs(det) / norms if norms > 0.0 else 0.0
            if not hadamard > set_rcond:
                flagged[n] = True
                break
            _back_substitute(matrix, vector, solution)
            size = abs(det)
            rho = size if power == 1.0 else (size * size if power == 2.0 else size**power)
            weights[n, c] = rho
            total += rho
            for k in range(task_dim):
                accumulated[sets[c, k]] += rho * solution[k]
        if flagged[n]:
            continue
        for i in range(n_actuators):
            torques[n, i] = accumulated[i] / total / scale
        for c in range(n_sets):
            weights[n, c] /= total


def mu_average_any(
    gamma: Array, wrench: Array, sets: np.ndarray, power: float, set_rcond: float
) -> tuple[Array, Array, np.ndarray]:
    """τ and the normalised weights of eq. (14), ρ = μᵖ, any (r, d); ``flagged`` instances need the numpy path."""
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    count, n_actuators = gamma.shape[:2]
    torques = np.empty((count, n_actuators))
    weights = np.empty((count, sets.shape[0]))
    flagged = np.empty(count, dtype=np.bool_)
    _mu_average_any(
        gamma,
        np.ascontiguousarray(wrench, dtype=np.float64),
        np.ascontiguousarray(sets, dtype=np.int64),
        float(power),
        float(set_rcond),
        torques,
        weights,
        flagged,
    )
    return torques, weights, flagged
