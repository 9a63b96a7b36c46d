"""Compiled kernels of the limits QP: the dual Newton method, and the fused equilibrium, limit and KKT checks."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from distributors.core.types import Array
from distributors.kernels.linear_algebra import solve_small
from distributors.kernels.warmup import kernel_inputs, read_only, warm_up

TINY = float(np.finfo(np.float64).tiny)
"""The smallest positive normal float: the floor of the KKT check's gradient scale."""
LIMIT_SCALE_FLOOR = TINY
"""The least scale of a bound's tolerance (:data:`distributors.checks.verification.LIMIT_SCALE_FLOOR`)."""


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
def _initial_multipliers(gamma, wrench, n, inverse, normal, hessian, right, lam):
    """λ₀ = (ΓᵀW⁻¹Γ + ridge)⁻¹ w of instance n into ``lam``; returns trace(ΓᵀW⁻¹Γ) (``normal`` holds it)."""
    n_actuators, task_dim = gamma.shape[1], gamma.shape[2]
    trace = 0.0
    for a in range(task_dim):
        for b in range(task_dim):
            total = 0.0
            for i in range(n_actuators):
                total += gamma[n, i, a] * inverse[i] * gamma[n, i, b]
            normal[a, b] = total
        trace += normal[a, a]
    # a tiny ridge keeps nearly singular instances from stopping the batch; they just do not converge
    ridge = 1e-14 * max(trace, 1e-300)
    for a in range(task_dim):
        for b in range(task_dim):
            hessian[a, b] = normal[a, b] + (ridge if a == b else 0.0)
        right[a] = wrench[n, a]
    solve_small(hessian, right, lam)
    return trace


@njit(cache=True, nogil=True, inline="always")
def _dual_gradient(gamma, wrench, n, current, gradient):
    """Γᵀτ − w of instance n into ``gradient``; returns its ∞-norm and the scale ‖w‖∞ + maxⱼ Σᵢ |Γᵢⱼτᵢ|."""
    n_actuators, task_dim = gamma.shape[1], gamma.shape[2]
    largest = 0.0
    scale_w = 0.0
    scale_t = 0.0
    for j in range(task_dim):
        component = -wrench[n, j]
        size = 0.0
        for i in range(n_actuators):
            component += gamma[n, i, j] * current[i]
            size += abs(gamma[n, i, j]) * abs(current[i])
        gradient[j] = component
        largest = max(largest, abs(component))
        scale_w = max(scale_w, abs(wrench[n, j]))
        scale_t = max(scale_t, size)
    return largest, scale_w + scale_t


@njit(cache=True, nogil=True, inline="always")
def _newton_step(gamma, n, inverse, free, gradient, damping, hessian, right, step):
    """The damped Newton step −(Γ_Fᵀ W⁻¹ Γ_F + damping·I)⁻¹ gradient on the free actuators F, into ``step``."""
    n_actuators, task_dim = gamma.shape[1], gamma.shape[2]
    for a in range(task_dim):
        for b in range(task_dim):
            total = 0.0
            for i in range(n_actuators):
                if free[i]:
                    total += gamma[n, i, a] * inverse[i] * gamma[n, i, b]
            hessian[a, b] = total + (damping if a == b else 0.0)
        right[a] = -gradient[a]
    solve_small(hessian, right, step)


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
    """The dual Newton method of :func:`distributors.methods.baselines.batched_qp.dual_newton`, per instance (see there)."""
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
        trace = _initial_multipliers(gamma, wrench, n, inverse, normal, hessian, right, lam)
        value = _box_dual(gamma, wrench, n, inverse, weights, lower, upper, lam, signal, current, free)
        for it in range(max_iterations + 1):
            largest, scale = _dual_gradient(gamma, wrench, n, current, gradient)
            if largest <= tolerance * max(scale, 1e-300):
                converged[n] = True
                break
            biggest = 0.0
            for j in range(task_dim):
                biggest = max(biggest, abs(lam[j]))
            if not biggest < diverged or it == max_iterations:
                break
            iterations[n] += 1
            _newton_step(gamma, n, inverse, free, gradient, trace * (1e-12 + 1e-3 * min(1.0, largest)), hessian, right, step)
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
    """The batched dual Newton method of :mod:`~distributors.methods.baselines.batched_qp`, one instance at a time, compiled."""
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


@njit(cache=True, nogil=True, inline="always")
def _symmetric_2x2(first, off, last):
    """The smallest and largest eigenvalue and the determinant of [[first, off], [off, last]], in closed form."""
    determinant = first * last - off * off
    half_trace = 0.5 * (first + last)
    spread = math.sqrt(max(half_trace * half_trace - determinant, 0.0))
    return half_trace - spread, half_trace + spread, determinant


@njit(cache=True, nogil=True)
def _extreme_eigenvalues(normal, work):
    """The smallest and largest eigenvalue of the symmetric ``normal`` (d > 2; ``work`` is scratch), and 1."""
    task_dim = normal.shape[0]
    for a in range(task_dim):
        for b in range(task_dim):
            work[a, b] = normal[a, b]
    eigenvalues = np.linalg.eigvalsh(work)
    return eigenvalues[0], eigenvalues[task_dim - 1], 1.0


@njit(cache=True, nogil=True)
def _solve_copy(matrix, vector, work, rhs, out):
    """out = matrix⁻¹ vector, leaving ``matrix`` and ``vector`` as they are (``work`` and ``rhs`` are scratch)."""
    size = vector.shape[0]
    for a in range(size):
        for b in range(size):
            work[a, b] = matrix[a, b]
        rhs[a] = vector[a]
    solve_small(work, rhs, out)


@njit(cache=True, nogil=True, inline="always")
def _free_normal_equations(gamma_n, weights, torques_n, at_upper, at_lower, normal, right):
    """Γ_Fᵀ Γ_F into ``normal`` and Γ_Fᵀ(Wτ)_F into ``right``, over the actuators F at neither limit (one instance)."""
    n_actuators, task_dim = gamma_n.shape
    for a in range(task_dim):
        total_right = 0.0
        for b in range(task_dim):
            total = 0.0
            for i in range(n_actuators):
                if not (at_upper[i] or at_lower[i]):
                    total += gamma_n[i, a] * gamma_n[i, b]
            normal[a, b] = total
        for i in range(n_actuators):
            if not (at_upper[i] or at_lower[i]):
                total_right += gamma_n[i, a] * weights[i] * torques_n[i]
        right[a] = total_right


@njit(cache=True, nogil=True, inline="always")
def _bound_multipliers(gamma_n, weights, torques_n, at_upper, at_lower, lam):
    """ν = Wτ − Γλ: its largest |ν| on the free actuators, and its largest wrong-signed value at a limit (one instance)."""
    n_actuators, task_dim = gamma_n.shape
    stationarity = 0.0
    wrong_sign = -np.inf
    for i in range(n_actuators):
        multiplier = weights[i] * torques_n[i]
        for j in range(task_dim):
            multiplier -= gamma_n[i, j] * lam[j]
        if at_upper[i] and not at_lower[i]:  # at both limits it is locked: either sign
            wrong_sign = max(wrong_sign, multiplier)
        if at_lower[i] and not at_upper[i]:
            wrong_sign = max(wrong_sign, -multiplier)
        if not (at_upper[i] or at_lower[i]):
            stationarity = max(stationarity, abs(multiplier))
    return stationarity, wrong_sign


@njit(cache=True, nogil=True, inline="always")
def _finite_system(matrix, vector):
    """Whether every entry of ``matrix`` (d, d) and ``vector`` (d,) is finite, without a temporary array."""
    total = 0.0
    for a in range(vector.shape[0]):
        total += vector[a] * 0.0
        for b in range(vector.shape[0]):
            total += matrix[a, b] * 0.0
    return total == 0.0


@njit(cache=True, nogil=True)
def screen_box_qp_kernel(gamma, wrench, lower, upper, torques, weights, equilibrium_rtol, limit_atol, kkt_rtol, passes):
    """Whether each answer passes every check of :func:`~distributors.checks.verification.check_answers` and
    :func:`~distributors.checks.verification.qp_optimality_batch`, recomputed here from (Γ, w, limits, τ) alone."""
    count, n_actuators, task_dim = gamma.shape
    at_upper = np.empty(n_actuators, dtype=np.bool_)
    at_lower = np.empty(n_actuators, dtype=np.bool_)
    normal = np.empty((task_dim, task_dim))
    work = np.empty((task_dim, task_dim))
    right = np.empty(task_dim)
    rhs = np.empty(task_dim)
    lam = np.empty(task_dim)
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
        violation = 0.0  # each bound's, relative to max(|bound|, ‖τ‖∞) (verification.bound_scales)
        gradient_scale = TINY
        size = LIMIT_SCALE_FLOOR
        for i in range(n_actuators):
            size = max(size, abs(torques[n, i]))
        for i in range(n_actuators):
            at_lower[i] = at_upper[i] = False
            if np.isfinite(lower[n, i]):
                lower_scale = max(1.0, abs(lower[n, i]))
                violation = max(violation, (lower[n, i] - torques[n, i]) / max(size, abs(lower[n, i])))
                at_lower[i] = torques[n, i] <= lower[n, i] + kkt_rtol * lower_scale
            if np.isfinite(upper[n, i]):
                upper_scale = max(1.0, abs(upper[n, i]))
                violation = max(violation, (torques[n, i] - upper[n, i]) / max(size, abs(upper[n, i])))
                at_upper[i] = torques[n, i] >= upper[n, i] - kkt_rtol * upper_scale
            gradient_scale = max(gradient_scale, abs(weights[i] * torques[n, i]))
        if not violation <= limit_atol:
            continue
        _free_normal_equations(gamma[n], weights, torques[n], at_upper, at_lower, normal, right)
        if not _finite_system(normal, right):
            continue  # out of float range: not screened here (the numpy check, at unit scale, decides)
        if task_dim == 2:
            smallest, largest, determinant = _symmetric_2x2(normal[0, 0], normal[0, 1], normal[1, 1])
        else:
            smallest, largest, determinant = _extreme_eigenvalues(normal, work)
        condition = largest / smallest if smallest != 0.0 else np.inf
        usable = np.isfinite(condition) and smallest > 0.0 and condition < 1e12
        if usable:
            if task_dim == 2:
                lam[0] = (normal[1, 1] * right[0] - normal[0, 1] * right[1]) / determinant
                lam[1] = (normal[0, 0] * right[1] - normal[0, 1] * right[0]) / determinant
            else:
                _solve_copy(normal, right, work, rhs, lam)
            stationarity, wrong_sign = _bound_multipliers(gamma[n], weights, torques[n], at_upper, at_lower, lam)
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
    """Per instance, whether τ passes the equilibrium, limit and KKT checks (see :func:`screen_box_qp_kernel`).

    The compiled twin of :func:`~distributors.checks.verification.check_answers` followed by
    :func:`~distributors.checks.verification.qp_optimality_batch`, for whole batches that are
    expected to pass; the tests hold the two to each other.
    """
    count = gamma.shape[0]
    passes = np.empty(count, dtype=np.bool_)
    # Γ, w and the limits read-only and C-contiguous whatever they were (a whole batch's views, a sub-batch's copies,
    # limits filled in): one signature
    screen_box_qp_kernel(
        *kernel_inputs(gamma, wrench, np.broadcast_to(lower, torques.shape), np.broadcast_to(upper, torques.shape)),
        np.ascontiguousarray(torques, dtype=np.float64),
        np.ascontiguousarray(weights, dtype=np.float64),
        float(equilibrium_rtol),
        float(limit_atol),
        float(kkt_rtol),
        passes,
    )
    return passes


@warm_up
def _compile_box_qp() -> None:
    for task_dim in (2, 3):  # d > 2 takes the eigenvalue and solve helpers of the KKT check
        gamma = np.vstack((np.eye(task_dim), np.ones((1, task_dim))))[None]
        wrench = np.arange(1.0, task_dim + 1.0)[None]
        n_actuators = task_dim + 1
        weights = np.ones(n_actuators)
        lower, upper = np.full((1, n_actuators), -5.0), np.full((1, n_actuators), 5.0)
        torques, _, _, _ = dual_newton_compiled(
            gamma, wrench, weights, lower, upper, tolerance=1e-13, max_iterations=30, line_search_steps=30, diverged=1e10
        )
        # with limits and without (±inf filled in); the screen makes every input read-only and contiguous
        for data in ((gamma, wrench), read_only(gamma, wrench)):
            for bounds in ((lower, upper), (-np.inf, np.inf)):
                screen_box_qp(*data, *bounds, torques, weights, equilibrium_rtol=1e-9, limit_atol=1e-8)
