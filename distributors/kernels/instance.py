"""Compiled helpers of the single-instance path (:mod:`distributors.prepared.call`): one Γ (r, d), one w (d,) per call.

What :meth:`~distributors.core.distributor.Distributor.distribute` does in several numpy
passes over a batch, done here in one pass over one instance:

- :func:`unit_scale_certified`: the finite test, the powers of two (a, b) of
  :func:`~distributors.checks.verification.unit_scales` and a certificate that Γ has
  full rank far above the rank threshold (a Cholesky of ΓᵀΓ/a² − δI);
- :func:`fill_daqp` and :func:`fill_quadprog`: the unit-scale data of the
  direct backends, written into buffers the caller keeps;
- :func:`answer_checks`: τ = x·b/a, its equilibrium residuals (eq. 7) and its
  limit violations, absolute and relative.

An instance these helpers cannot certify goes back to ``distribute``, which
decides it; they never decide a status themselves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from distributors.kernels.baselines.box_qp import LIMIT_SCALE_FLOOR, screen_box_qp_kernel
from distributors.kernels.baselines.min_peak import min_peak_d2_kernel, min_peak_limits_d2_kernel
from distributors.kernels.linear_algebra import cholesky_in_place
from distributors.kernels.warmup import EVERYTHING, Scope, read_only, warm_up

RANK_MARGIN = 1e-10
"""δ of the rank certificate, relative to trace(ΓᵀΓ)/a²: ΓᵀΓ/a² − δ·trace·I positive definite proves
σ_min/σ_max ≳ 1e-5/√d, far above any rank threshold ``distribute`` uses (r·eps by default)."""

DAQP_INFINITY = 1e30
"""daqp's infinite bound (as in :mod:`distributors.backends.daqp`)."""


@njit(cache=True, nogil=True)
def _power_of_two(value):
    """:func:`~distributors.checks.verification.power_of_two`, the same result (1 for 0 or non-finite, at most 2^1023)."""
    if not (np.isfinite(value) and value > 0.0):
        return 1.0
    fraction, exponent = math.frexp(value)  # value = fraction·2^exponent, fraction in [0.5, 1)
    # log₂ value = exponent + log₂ fraction rounds to exponent above fraction = 2^-½, to exponent − 1 below it;
    # within 1e-12 of 2^-½ (far wider than log₂'s rounding, at most 1.2e-13 for |log₂ value| ≤ 1075) the formula
    # itself decides, so that the result is always the formula's
    if fraction > 0.7071067811865476 + 1e-12:
        return math.ldexp(1.0, min(exponent, 1023))  # 2^1024 is no float (LARGEST_POWER)
    if fraction < 0.7071067811865476 - 1e-12:
        return math.ldexp(1.0, exponent - 1)
    return 2.0 ** min(np.round(np.log2(value)), 1023.0)


@njit(cache=True, nogil=True, inline="always")
def unit_scale_certified(gamma, wrench, rcond, work):
    """(a, b) of the unit scaling, or (0, 0) when Γ, w are not finite, Γ = 0, or the rank certificate fails.

    The certificate: the Cholesky factorisation of G = ΓᵀΓ/a² − δI, δ =
    ``RANK_MARGIN``·trace, succeeds with positive pivots. Rounding in G and
    in the factorisation is below d·eps·trace, far below δ, so success proves
    λ_min(ΓᵀΓ/a²) > 0 with σ_min/σ_max well above ``rcond`` (checked too).
    ``work`` is a (d, d) buffer.
    """
    n_actuators, task_dim = gamma.shape
    largest = 0.0
    for i in range(n_actuators):
        for j in range(task_dim):
            value = gamma[i, j]
            if not np.isfinite(value):
                return 0.0, 0.0
            largest = max(largest, abs(value))
    loads = 0.0
    for j in range(task_dim):
        if not np.isfinite(wrench[j]):
            return 0.0, 0.0
        loads = max(loads, abs(wrench[j]))
    if largest == 0.0:
        return 0.0, 0.0
    gamma_scale = _power_of_two(largest)
    inverse_scale = 1.0 / gamma_scale  # a power of two: x·(1/a) is x/a exactly, and a multiplication is cheaper
    for j in range(task_dim):
        for k in range(j + 1):
            work[j, k] = 0.0
    for i in range(n_actuators):  # each entry summed over i in order, the entries side by side (no chain of additions)
        for j in range(task_dim):
            scaled = gamma[i, j] * inverse_scale
            for k in range(j + 1):
                work[j, k] += scaled * (gamma[i, k] * inverse_scale)
    trace = 0.0
    for j in range(task_dim):
        trace += work[j, j]
    margin = max(RANK_MARGIN, 100.0 * rcond * rcond) * trace
    if not cholesky_in_place(work, task_dim, margin):  # the lower triangle of G − δI
        return 0.0, 0.0
    return gamma_scale, _power_of_two(loads)


@njit(cache=True, nogil=True, inline="always")
def fill_daqp(gamma, wrench, lower, upper, gamma_scale, wrench_scale, transposed, high, low):
    """daqp's A = (Γ/a)ᵀ (d, r) and its bounds [min(u·a/b, ∞), w/b], [max(l·a/b, −∞), w/b] (length r + d)."""
    n_actuators, task_dim = gamma.shape
    torque_scale = wrench_scale / gamma_scale
    inverse_scale = 1.0 / gamma_scale  # finite where the scales are certified: x·(1/a) is x/a exactly (a power of two)
    for i in range(n_actuators):
        for j in range(task_dim):
            transposed[j, i] = gamma[i, j] * inverse_scale
        high[i] = min(upper[i] / torque_scale, DAQP_INFINITY)
        low[i] = max(lower[i] / torque_scale, -DAQP_INFINITY)
    for j in range(task_dim):
        high[n_actuators + j] = low[n_actuators + j] = wrench[j] / wrench_scale


@njit(cache=True, nogil=True)
def fill_quadprog(gamma, wrench, lower, upper, lower_index, upper_index, gamma_scale, wrench_scale, constraints, rhs):
    """quadprog's C = [Γ/a, …] (its first d columns; the limit block stays) and b = [w/b, l·a/b, −u·a/b]."""
    n_actuators, task_dim = gamma.shape
    torque_scale = wrench_scale / gamma_scale
    for i in range(n_actuators):
        for j in range(task_dim):
            constraints[i, j] = gamma[i, j] / gamma_scale
    for j in range(task_dim):
        rhs[j] = wrench[j] / wrench_scale
    offset = task_dim
    for i in lower_index:
        rhs[offset] = lower[i] / torque_scale
        offset += 1
    for i in upper_index:
        rhs[offset] = -(upper[i] / torque_scale)
        offset += 1


@njit(cache=True, nogil=True, inline="always")
def answer_checks(gamma, wrench, lower, upper, answer, torque_scale, torques, numbers):
    """τ = answer·``torque_scale`` into ``torques``; ``numbers`` ← (finite, residual, relative, violation, relative violation).

    The residuals are those of :func:`~distributors.checks.residuals.equilibrium_residuals`
    (‖Γᵀτ − w‖∞ and its ratio to ‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼτᵢ|), the violations those of
    :func:`~distributors.checks.residuals.limit_violations` and
    :func:`~distributors.checks.verification.relative_limit_violations` (each bound over max(|bound|, ‖τ‖∞)).
    """
    n_actuators, task_dim = gamma.shape
    finite = True
    violation = 0.0
    relative_violation = 0.0
    size = LIMIT_SCALE_FLOOR
    for i in range(n_actuators):
        t = answer[i] * torque_scale
        torques[i] = t
        finite = finite and np.isfinite(t)
        if np.isfinite(t):
            size = max(size, abs(t))
    for i in range(n_actuators):
        t = torques[i]
        if np.isfinite(lower[i]):
            violation = max(violation, lower[i] - t)
            relative_violation = max(relative_violation, (lower[i] - t) / max(size, abs(lower[i])))
        if np.isfinite(upper[i]):
            violation = max(violation, t - upper[i])
            relative_violation = max(relative_violation, (t - upper[i]) / max(size, abs(upper[i])))
    residual = 0.0
    size_w = 0.0
    size_t = 0.0
    for j in range(task_dim):
        balanced = 0.0
        size = 0.0
        for i in range(n_actuators):
            balanced += gamma[i, j] * torques[i]
            size += abs(gamma[i, j] * torques[i])
        residual = max(residual, abs(balanced - wrench[j]))
        size_w = max(size_w, abs(wrench[j]))
        size_t = max(size_t, size)
    scale = size_w + size_t
    numbers[0] = 1.0 if finite else 0.0
    numbers[1] = residual
    numbers[2] = residual / scale if scale > 0.0 else residual
    numbers[3] = violation
    numbers[4] = relative_violation


RCOND, EQUILIBRIUM_RTOL, LIMIT_ATOL, KKT_RTOL, GAMMA_SCALE, TORQUE_SCALE, NUMBERS = range(7)
"""Where a QP workspace (:func:`qp_layout`) keeps its scalars; ``NUMBERS`` starts the six of :func:`answer_checks`."""

CONVENTION, LOWER_COUNT, UPPER_COUNT = range(3)
"""Where a QP workspace's integer array keeps the multiplier convention and the counts of finite limits (their
indices follow: the lower ones, then the upper ones)."""


@njit(cache=True, nogil=True)
def qp_layout(n_actuators, task_dim):
    """Offsets in a QP workspace's float array: lower, upper, weights, τ, (Γ/a)ᵀ, daqp's upper and lower bounds, the
    Cholesky work (d, d), and its length. One array, so that each compiled call takes a few arguments."""
    lower = NUMBERS + 6
    upper = lower + n_actuators
    weights = upper + n_actuators
    torques = weights + n_actuators
    transposed = torques + n_actuators
    high = transposed + task_dim * n_actuators
    low = high + n_actuators + task_dim
    work = low + n_actuators + task_dim
    return lower, upper, weights, torques, transposed, high, low, work, work + task_dim * task_dim


@njit(cache=True, nogil=True)
def _workspace_scales(gamma, wrench, data):
    """:func:`unit_scale_certified` with the rank threshold and the Cholesky work of the workspace ``data``."""
    task_dim = gamma.shape[1]
    work = qp_layout(gamma.shape[0], task_dim)[7]
    return unit_scale_certified(gamma, wrench, data[RCOND], data[work : work + task_dim * task_dim].reshape((task_dim, task_dim)))


@njit(cache=True, nogil=True)
def daqp_inputs(gamma, wrench, data):
    """:func:`unit_scale_certified`, then :func:`fill_daqp` into the workspace ``data``: a (b/a kept there), or 0
    when not certified."""
    n_actuators, task_dim = gamma.shape
    lower, upper, _, _, transposed, high, low, work, _ = qp_layout(n_actuators, task_dim)
    gamma_scale, wrench_scale = _workspace_scales(gamma, wrench, data)
    if gamma_scale == 0.0:
        return 0.0
    fill_daqp(
        gamma,
        wrench,
        data[lower:upper],
        data[upper : upper + n_actuators],
        gamma_scale,
        wrench_scale,
        data[transposed:high].reshape((task_dim, n_actuators)),
        data[high:low],
        data[low:work],
    )
    data[GAMMA_SCALE], data[TORQUE_SCALE] = gamma_scale, wrench_scale / gamma_scale
    return gamma_scale


@njit(cache=True, nogil=True)
def quadprog_inputs(gamma, wrench, data, index, constraints, rhs):
    """:func:`unit_scale_certified`, then :func:`fill_quadprog`: a (b/a kept in ``data``), or 0 when not certified."""
    n_actuators = gamma.shape[0]
    lower, upper, _, _, _, _, _, _, _ = qp_layout(n_actuators, gamma.shape[1])
    gamma_scale, wrench_scale = _workspace_scales(gamma, wrench, data)
    if gamma_scale == 0.0:
        return 0.0
    lower_end = UPPER_COUNT + 1 + index[LOWER_COUNT]
    fill_quadprog(
        gamma,
        wrench,
        data[lower:upper],
        data[upper : upper + n_actuators],
        index[UPPER_COUNT + 1 : lower_end],
        index[lower_end : lower_end + index[UPPER_COUNT]],
        gamma_scale,
        wrench_scale,
        constraints,
        rhs,
    )
    data[GAMMA_SCALE], data[TORQUE_SCALE] = gamma_scale, wrench_scale / gamma_scale
    return gamma_scale


DAQP_MULTIPLIERS, QUADPROG_MULTIPLIERS = 0, 1
"""How a backend reports its multipliers: daqp's λ (r bounds, then d rows; Hx + λ_b + Aᵀλ_e = 0) or quadprog's
(d equalities, then the finite lower and upper limits, all ≥ 0; Gx = Cλ)."""


@njit(cache=True, nogil=True, inline="always")
def qp_multipliers_pass(
    gamma, lower, upper, answer, multipliers, convention, lower_index, upper_index, gamma_scale, torque_scale, weights, kkt_rtol
):
    """The KKT conditions of min ½xᵀWx s.t. (Γ/a)ᵀx = w/b, l·a/b ≤ x ≤ u·a/b at the backend's answer x (unit scale),
    with the backend's own multipliers.

    In the convention Wx = (Γ/a)λ + ν (ν the bound multipliers, λ the
    equality ones), stationarity must hold to ``kkt_rtol``·‖Wx‖∞, and ν may
    only push a variable off a bound it is at (ν > 0 at a lower one, ν < 0 at
    an upper one; activity within ``kkt_rtol``·max(1, |bound|)). Sufficient for
    optimality of this convex QP; the pipeline fits λ from the free rows
    instead, and the two agree where both apply.
    """
    n_actuators, task_dim = gamma.shape
    if convention == DAQP_MULTIPLIERS:  # −λ read in place: nothing allocated
        bounds, equalities = multipliers[:n_actuators], multipliers[n_actuators : n_actuators + task_dim]
        return _kkt_holds(gamma, lower, upper, answer, bounds, equalities, -1.0, gamma_scale, torque_scale, weights, kkt_rtol)
    bound_multipliers = np.zeros(n_actuators)
    equality = np.empty(task_dim)
    for j in range(task_dim):
        equality[j] = multipliers[j]
    offset = task_dim
    for i in lower_index:
        bound_multipliers[i] += multipliers[offset]
        offset += 1
    for i in upper_index:
        bound_multipliers[i] -= multipliers[offset]
        offset += 1
    return _kkt_holds(gamma, lower, upper, answer, bound_multipliers, equality, 1.0, gamma_scale, torque_scale, weights, kkt_rtol)


@njit(cache=True, nogil=True, inline="always")
def _kkt_holds(gamma, lower, upper, answer, bounds, equalities, sign, gamma_scale, torque_scale, weights, kkt_rtol):
    """The conditions of :func:`qp_multipliers_pass` with ν = sign·``bounds`` and λ = sign·``equalities``."""
    n_actuators, task_dim = gamma.shape
    scale = 1e-300
    for i in range(n_actuators):
        scale = max(scale, abs(weights[i] * answer[i]))
    for i in range(n_actuators):
        bound = sign * bounds[i]
        fitted = bound
        for j in range(task_dim):
            fitted += gamma[i, j] / gamma_scale * (sign * equalities[j])
        if not abs(weights[i] * answer[i] - fitted) <= kkt_rtol * scale:
            return False
        low, high = lower[i] / torque_scale, upper[i] / torque_scale
        at_lower = np.isfinite(low) and answer[i] <= low + kkt_rtol * max(1.0, abs(low))
        at_upper = np.isfinite(high) and answer[i] >= high - kkt_rtol * max(1.0, abs(high))
        if bound > kkt_rtol * scale and not at_lower:
            return False
        if bound < -kkt_rtol * scale and not at_upper:
            return False
    return True


@njit(cache=True, nogil=True)
def qp_answer_passes(gamma, wrench, answer, multipliers, data, index):
    """τ = answer·b/a into the workspace, :func:`answer_checks` into its numbers, and whether τ passes every check of
    the solve pipeline: finite, the equilibrium and limit tolerances, and the KKT conditions, with the backend's
    ``multipliers`` (:func:`qp_multipliers_pass`) or, when it gives none (an empty array), by the compiled screen of
    :mod:`distributors.kernels.baselines.box_qp`, which the tests hold to the numpy checks."""
    n_actuators, task_dim = gamma.shape
    lower, upper, weights, torques, _, _, _, _, _ = qp_layout(n_actuators, task_dim)
    lower_limits, upper_limits = data[lower:upper], data[upper:weights]
    torque_row, numbers = data[torques : torques + n_actuators], data[NUMBERS : NUMBERS + 6]
    answer_checks(gamma, wrench, lower_limits, upper_limits, answer, data[TORQUE_SCALE], torque_row, numbers)
    if not (numbers[0] == 1.0 and numbers[2] <= data[EQUILIBRIUM_RTOL] and numbers[4] <= data[LIMIT_ATOL]):
        return False
    if multipliers.size:
        lower_end = UPPER_COUNT + 1 + index[LOWER_COUNT]
        return qp_multipliers_pass(
            gamma,
            lower_limits,
            upper_limits,
            answer,
            multipliers,
            index[CONVENTION],
            index[UPPER_COUNT + 1 : lower_end],
            index[lower_end : lower_end + index[UPPER_COUNT]],
            data[GAMMA_SCALE],
            data[TORQUE_SCALE],
            data[weights:torques],
            data[KKT_RTOL],
        )
    passes = np.empty(1, dtype=np.bool_)
    screen_box_qp_kernel(
        gamma.reshape((1, n_actuators, task_dim)),
        wrench.reshape((1, task_dim)),
        lower_limits.reshape((1, n_actuators)),
        upper_limits.reshape((1, n_actuators)),
        torque_row.reshape((1, n_actuators)),
        data[weights:torques],
        data[EQUILIBRIUM_RTOL],
        data[LIMIT_ATOL],
        data[KKT_RTOL],
        passes,
    )
    return passes[0]


@njit(cache=True, nogil=True)
def peak_layout(n_actuators):
    """Offsets in a d = 2 minimum-peak workspace (after rcond, the duality tolerance and the six numbers): lower,
    upper, τ, the (2, 2) Cholesky work, and its length."""
    lower = NUMBERS + 6
    return lower, lower + n_actuators, lower + 2 * n_actuators, lower + 3 * n_actuators, lower + 3 * n_actuators + 4


@njit(cache=True, nogil=True)
def min_peak_d2_passes(gamma, wrench, data, unlimited):
    """The d = 2 minimum-peak LP of one instance with every check of its pipeline stage: the finite test and the rank
    certificate, the dual kernel (:mod:`distributors.kernels.baselines.min_peak`), the equilibrium and limit checks (1e-9) and
    the certificate peak ≤ bound·(1 + duality tolerance). ``data`` is the workspace of :func:`peak_layout` (rcond in
    slot 0, the tolerance in slot 1); τ and the numbers of :func:`answer_checks` go there, the peak in the last one."""
    n_actuators = gamma.shape[0]
    lower, upper, torques, work, _ = peak_layout(n_actuators)
    gamma_scale, _ = unit_scale_certified(gamma, wrench, data[RCOND], data[work : work + 4].reshape((2, 2)))
    if gamma_scale == 0.0:
        return False
    bound = np.empty(1)
    settled = np.empty(1, dtype=np.bool_)
    rows = data[torques : torques + n_actuators].reshape((1, n_actuators))
    gamma_rows, wrench_rows = gamma.reshape((1, n_actuators, 2)), wrench.reshape((1, 2))
    if unlimited:
        min_peak_d2_kernel(gamma_rows, wrench_rows, rows, bound, settled)
    else:
        lower_rows, upper_rows = data[lower:upper].reshape((1, n_actuators)), data[upper:torques].reshape((1, n_actuators))
        min_peak_limits_d2_kernel(gamma_rows, wrench_rows, lower_rows, upper_rows, rows, bound, settled)
    if not settled[0]:
        return False
    numbers = data[NUMBERS : NUMBERS + 6]
    answer_checks(gamma, wrench, data[lower:upper], data[upper:torques], rows[0], 1.0, rows[0], numbers)
    if not (numbers[0] == 1.0 and numbers[2] <= 1e-9 and numbers[4] <= 1e-9):
        return False
    peak = 0.0
    for i in range(n_actuators):
        peak = max(peak, abs(rows[0, i]))
    numbers[5] = peak
    return peak <= bound[0] * (1.0 + data[EQUILIBRIUM_RTOL])


@njit(cache=True, nogil=True)
def box_certificate_holds(transposed, direction, wrench, high, low, infinity, margin):
    """Whether y = ``direction`` proves that no τ with low ≤ τ ≤ high has Aτ = w (A = ``transposed``, (d, r)):
    wᵀy − Σᵢ max(lowᵢ (Aᵀy)ᵢ, highᵢ (Aᵀy)ᵢ) > ``margin`` times the sizes of the two sides (a Farkas certificate; a
    bound at ±``infinity`` that the maximum needs means no bound, hence no proof)."""
    task_dim, n_actuators = transposed.shape
    along = 0.0
    size = 0.0
    for j in range(task_dim):
        if not np.isfinite(direction[j]):
            return False
        along += wrench[j] * direction[j]
        size += abs(wrench[j] * direction[j])
    largest = 0.0
    for i in range(n_actuators):
        push = 0.0
        for j in range(task_dim):
            push += transposed[j, i] * direction[j]
        if push == 0.0:
            continue
        side = high[i] if push > 0.0 else low[i]
        if abs(side) >= infinity:
            return False
        largest += push * side
        size += abs(push * side)
    return along - largest > margin * max(size, 1e-300)


@njit(cache=True, nogil=True)
def closed_form_checks(torques, status, relative, lower, upper, rtol):
    """The checks ``distribute`` makes of a d = 2 kernel's answer (τ (1, r)): −1 unless the status is OK, τ is finite and
    the relative residual is at most ``rtol``; else the limit violation (``limit_violations``)."""
    if status[0] != 0 or not relative[0] <= rtol:
        return -1.0
    violation = 0.0
    for i in range(torques.shape[1]):
        t = torques[0, i]
        if not np.isfinite(t):
            return -1.0
        violation = max(violation, lower[i] - t, t - upper[i])
    return violation


@warm_up
def _compile_instance(scope: Scope = EVERYTHING) -> None:
    """The signatures the single-instance path uses: writeable Γ, w; read-only (r,) limits; writeable (1, r) rows.
    Nothing without prepared calls: the batch kernels that call these helpers compile them with themselves."""
    if not scope.prepared_calls:
        return
    for task_dim in (2, 3):
        n_actuators = task_dim + 1
        gamma = np.vstack((np.eye(task_dim), np.ones((1, task_dim))))
        wrench = np.arange(1.0, task_dim + 1.0)
        lower, upper = read_only(np.full(n_actuators, -5.0), np.full(n_actuators, 5.0))
        rows = np.empty((1, n_actuators))
        data = np.zeros(qp_layout(n_actuators, task_dim)[-1])
        index = np.array([DAQP_MULTIPLIERS, n_actuators, n_actuators, *range(n_actuators), *range(n_actuators)])
        constraints, rhs = np.zeros((n_actuators, task_dim + 2 * n_actuators)), np.empty(task_dim + 2 * n_actuators)
        daqp_inputs(gamma, wrench, data)
        quadprog_inputs(gamma, wrench, data, index, constraints, rhs)
        for multipliers in (np.zeros(n_actuators + task_dim), np.zeros(0)):
            qp_answer_passes(gamma, wrench, np.ones(n_actuators), multipliers, data, index)
        closed_form_checks(rows, np.zeros(1, dtype=np.int8), np.zeros(1), lower, upper, 1e-9)
        box_certificate_holds(np.ascontiguousarray(gamma.T), wrench, wrench, np.full(n_actuators, 5.0),
                              np.full(n_actuators, -5.0), DAQP_INFINITY, 1e-9)  # fmt: skip
        if task_dim == 2:
            peak_data = np.zeros(peak_layout(n_actuators)[-1])
            for unlimited in (True, False):
                min_peak_d2_passes(gamma, wrench, peak_data, unlimited)
