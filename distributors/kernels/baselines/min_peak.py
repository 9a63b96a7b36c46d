"""Compiled minimum-peak kernels for d = 2: min ‖τ‖∞ s.t. Γᵀτ = w (and limits), each answer with its dual bound."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from distributors.core.types import Array
from distributors.kernels.warmup import warm_up


@njit(cache=True, nogil=True, inline="always")
def _sort_by(order, keys, used):
    """Sort ``order[:used]`` by ``keys[order]``, in place, by insertion (r is small)."""
    for a in range(1, used):
        current = order[a]
        b = a - 1
        while b >= 0 and keys[order[b]] > keys[current]:
            order[b + 1] = order[b]
            b -= 1
        order[b + 1] = current


@njit(cache=True, nogil=True)
def min_peak_d2_kernel(gamma, wrench, torques, bound, settled):  # noqa: C901 - one pass per instance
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
        _sort_by(order, breakpoint_, used)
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
    """The d = 2, no-limits minimum-peak τ of a flat batch, with its dual bound (see :func:`min_peak_d2_kernel`).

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
    min_peak_d2_kernel(gamma, wrench, torques, bound, settled)
    return torques, bound, settled


@njit(cache=True, nogil=True, inline="always")
def _support(g, lows, highs, nu0, nu1, t):
    """h(t) = Σᵢ max over τᵢ ∈ [max(lᵢ, −t), min(uᵢ, t)] of (ν·Γᵢ) τᵢ, and its slope just left of t.

    For one instance: Γ (r, 2) and its limits (r,).
    """
    value = 0.0
    slope = 0.0
    for i in range(g.shape[0]):
        y = nu0 * g[i, 0] + nu1 * g[i, 1]
        if y > 0.0:
            high = highs[i]
            if t < high:
                value += y * t
                slope += y
            elif t == high:
                value += y * high
                slope += y
            else:
                value += y * high
        elif y < 0.0:
            low = lows[i]
            if -t > low:
                value += y * (-t)
                slope -= y
            elif -t == low:
                value += y * low
                slope -= y
            else:
                value += y * low
    return value, slope


@njit(cache=True, nogil=True, inline="always")
def _binding_edge(g, low, high, w0, w1, points, used, box):
    """Over the 2r edge normals ν = ±Γᵢ^⟂: the largest least t with h_ν(t) ≥ ν·w, its slope, edge and sign.

    One instance: Γ (r, 2) and its limits (r,). ``feasible`` is False when some
    h_ν stops rising below ν·w (w lies outside every Z(t)).
    """
    n_actuators = g.shape[0]
    best_t = -1.0
    best_slope = 0.0
    best_edge = -1
    best_sign = 0.0
    feasible = True
    for edge in range(n_actuators):
        for sign in (1.0, -1.0):
            nu0 = -sign * g[edge, 1]
            nu1 = sign * g[edge, 0]
            if nu0 == 0.0 and nu1 == 0.0:
                continue
            target = nu0 * w0 + nu1 * w1
            below = -1.0  # the largest point with h < target
            below_value = 0.0
            for p in range(used):
                value, _ = _support(g, low, high, nu0, nu1, points[p])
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
                    above_value, _ = _support(g, low, high, nu0, nu1, above)
                    slope = (above_value - below_value) / (above - below)
                else:
                    _, slope = _support(g, low, high, nu0, nu1, below + 1.0)
                if not slope > 0.0:
                    feasible = False
                    continue
                t_edge = below + (target - below_value) / slope
            if t_edge > best_t:
                best_t = t_edge
                best_slope = slope
                best_edge = edge
                best_sign = sign
    return feasible, best_t, best_slope, best_edge, best_sign


@njit(cache=True, nogil=True, inline="always")
def _dual_bound(g, low, high, nu0, nu1, slope, points, used, t, w0, w1, box):
    """The Lagrangian dual value at λ = ν / slope: λᵀw + min over t ≥ box of (t − h_λ(t)), on every breakpoint.

    NaN where λ is not dual feasible (h_λ rises faster than t beyond the last breakpoint).
    """
    scale = 1.0 / slope
    l0 = nu0 * scale
    l1 = nu1 * scale
    far = -np.inf
    for p in range(used):
        far = max(far, points[p])
    _, far_slope = _support(g, low, high, l0, l1, far + 1.0)
    least = np.nan if far_slope > 1.0 else np.inf
    for p in range(used + 1 if far_slope <= 1.0 else 0):
        at = points[p] if p < used else t
        value, _ = _support(g, low, high, l0, l1, at)
        least = min(least, at - value)
    return np.nan if np.isnan(least) else max(l0 * w0 + l1 * w1 + least, box)


@njit(cache=True, nogil=True)
def min_peak_limits_d2_kernel(gamma, wrench, lower, upper, torques, bound, settled):  # noqa: C901 - one pass per instance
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
        feasible, best_t, best_slope, best_edge, best_sign = _binding_edge(gamma[n], lower[n], upper[n], w0, w1, points, used, box)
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
        dual_value = _dual_bound(gamma[n], lower[n], upper[n], nu0, nu1, best_slope, points, used, t, w0, w1, box)
        if np.isnan(dual_value):
            continue
        bound[n] = dual_value
        settled[n] = True


def min_peak_limits_d2(gamma: Array, wrench: Array, lower: Array, upper: Array) -> tuple[Array, Array, np.ndarray]:
    """The d = 2 minimum-peak τ within limits of a flat batch, with its dual bound (see :func:`min_peak_limits_d2_kernel`)."""
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    wrench = np.ascontiguousarray(wrench, dtype=np.float64)
    count, n_actuators = gamma.shape[:2]
    lower = np.ascontiguousarray(np.broadcast_to(lower, (count, n_actuators)), dtype=np.float64)
    upper = np.ascontiguousarray(np.broadcast_to(upper, (count, n_actuators)), dtype=np.float64)
    torques = np.empty((count, n_actuators))
    bound = np.empty(count)
    settled = np.empty(count, dtype=np.bool_)
    min_peak_limits_d2_kernel(gamma, wrench, lower, upper, torques, bound, settled)
    return torques, bound, settled


@warm_up
def _compile_min_peak() -> None:
    gamma = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]])
    wrench = np.array([[1.0, 2.0]])
    min_peak_d2(gamma, wrench)
    min_peak_limits_d2(gamma, wrench, np.full((1, 3), -5.0), np.full((1, 3), 5.0))
