"""Compiled helpers of the contact methods' prepared calls (:mod:`distributors.methods.contact.prepared`): one instance.

What the numpy code of :mod:`distributors.geometry.cones` and :mod:`distributors.methods.contact.socp` does for a
batch, done in one pass for one instance's K contacts, into buffers the caller keeps:

- :func:`contact_frames`: each contact's axis and tangents, as :meth:`FrictionCones.tangents
  <distributors.geometry.cones.FrictionCones.tangents>` makes them (t₁ = n × x̂, or n × ŷ where n is near x̂);
- :func:`fill_conic`: Clarabel's A, b of the exact-cone SOCP at unit scale, in the rows of
  :func:`~distributors.methods.contact.socp.conic_data`;
- :func:`fill_pyramid`: daqp's general rows (Γᵀ, then each contact's inscribed pyramid as in
  :func:`~distributors.geometry.cones.pyramid_rows`) and their bounds at unit scale;
- :func:`cone_excess`: the largest cone violation of an answer and the size of its contact forces, as
  :func:`~distributors.geometry.cones.cone_violations` and :func:`~distributors.geometry.cones.cone_scale` give them;
- :func:`conic_inputs`, :func:`pyramid_inputs` and :func:`contact_answer_passes`: the steps of one call fused, one
  compiled call before the solver and one after (each compiled call costs about a microsecond and a half to enter,
  the size of the arithmetic itself).

The tests hold each to its numpy reference.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from distributors.kernels.instance import answer_checks, unit_scale_certified
from distributors.kernels.warmup import EVERYTHING, Scope, warm_up


@njit(cache=True, nogil=True)
def contact_frames(normals, axes):
    """``axes[k] = (n_k, t₁, t₂)`` for unit normals (K, 3): t₁ = n × x̂ (n × ŷ where |n_x| ≥ 0.9), normalised, t₂ = n × t₁."""
    for k in range(normals.shape[0]):
        n0, n1, n2 = normals[k, 0], normals[k, 1], normals[k, 2]
        if abs(n0) < 0.9:  # n × x̂ = (0, n₂, −n₁)
            a0, a1, a2 = 0.0, n2, -n1
        else:  # n × ŷ = (−n₂, 0, n₀)
            a0, a1, a2 = -n2, 0.0, n0
        length = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        a0, a1, a2 = a0 / length, a1 / length, a2 / length
        axes[k, 0, 0], axes[k, 0, 1], axes[k, 0, 2] = n0, n1, n2
        axes[k, 1, 0], axes[k, 1, 1], axes[k, 1, 2] = a0, a1, a2
        axes[k, 2, 0], axes[k, 2, 1], axes[k, 2, 2] = n1 * a2 - n2 * a1, n2 * a0 - n0 * a2, n0 * a1 - n1 * a0


@njit(cache=True, nogil=True)
def contacts_finite(maps, normals, offsets):
    """Whether every number of the contacts' maps, normals and offsets is finite (``FrictionCones.usable``)."""
    for value in maps.ravel():
        if not np.isfinite(value):
            return False
    for value in normals.ravel():
        if not np.isfinite(value):
            return False
    for value in offsets.ravel():
        if not np.isfinite(value):
            return False
    return True


@njit(cache=True, nogil=True)
def pyramid_kkt(x, lam, matrix, high, low, task_dim, kkt_rtol, infinity):
    """The KKT conditions of min ½xᵀx s.t. low ≤ (x, A x) ≤ high at daqp's x, with its multipliers λ (bounds first):
    x + λ_b + Aᵀλ_g = 0 to ``kkt_rtol``·‖x‖∞, λ > 0 only where the upper side is active, λ < 0 only where a finite
    lower side is (activity within ``kkt_rtol``·max(1, |side|)); the d equality rows after the bounds are free.
    Sufficient for optimality of this convex QP."""
    n_actuators = x.shape[0]
    general = matrix.shape[0]
    if lam.shape[0] != n_actuators + general:
        return False
    scale = 1e-300
    for i in range(n_actuators):
        if not (np.isfinite(x[i]) and np.isfinite(lam[i])):
            return False
        scale = max(scale, abs(x[i]))
    tolerance = kkt_rtol * scale
    for i in range(n_actuators):
        total = x[i] + lam[i]
        for row in range(general):
            total += matrix[row, i] * lam[n_actuators + row]
        if not abs(total) <= tolerance:
            return False
    for row in range(n_actuators + general):
        multiplier = lam[row]
        if not np.isfinite(multiplier):
            return False
        if n_actuators <= row < n_actuators + task_dim or abs(multiplier) <= tolerance:
            continue  # an equality row, or no push
        if row < n_actuators:
            value = x[row]
        else:
            value = 0.0
            for i in range(n_actuators):
                value += matrix[row - n_actuators, i] * x[i]
        if multiplier > 0.0 and not value >= high[row] - kkt_rtol * max(1.0, abs(high[row])):
            return False
        if multiplier < 0.0 and not (low[row] > -infinity and value <= low[row] + kkt_rtol * max(1.0, abs(low[row]))):
            return False
    return True


@njit(cache=True, nogil=True)
def _in_torques(axes, maps, k, axis, actuator):
    """(axis of contact k)·A_k[:, actuator]."""
    return (
        axes[k, axis, 0] * maps[k, 0, actuator] + axes[k, axis, 1] * maps[k, 1, actuator] + axes[k, axis, 2] * maps[k, 2, actuator]
    )


@njit(cache=True, nogil=True)
def _in_offsets(axes, offsets, k, axis):
    return axes[k, axis, 0] * offsets[k, 0] + axes[k, axis, 1] * offsets[k, 1] + axes[k, axis, 2] * offsets[k, 2]


@njit(cache=True, nogil=True)
def fill_conic(
    gamma, wrench, gamma_scale, wrench_scale, upper_index, upper, lower_index, lower,
    maps, normals, offsets, friction, min_normal, axes, normal_start, soc_start, matrix, right,
):  # fmt: skip
    """A, b of min ½xᵀx s.t. A x + s = b, s ∈ K at unit scale (x = τ·a/b), in the rows of ``conic_data``.

    Rows 0 … d−1: (Γ/a)ᵀ, w/b. Then the finite upper and lower limits (their ±1 entries were written once by the
    caller; only b is written here: ±limit·a/b), then from ``normal_start`` each contact's −n·A ≤ n·b' − f_min·a/b,
    and from ``soc_start`` each contact's cone rows −(μ n·A, t₁·A, t₂·A) with b = (μ n·b', t₁·b', t₂·b'), where
    b' = b_k·a/b. The rows between the normal rows and the cones (soft fingers' torsion) are left to the caller.
    """
    n_actuators, task_dim = gamma.shape
    ratio = gamma_scale / wrench_scale
    for j in range(task_dim):
        for i in range(n_actuators):
            matrix[j, i] = gamma[i, j] / gamma_scale
        right[j] = wrench[j] / wrench_scale
    row = task_dim
    for i in upper_index:
        right[row] = upper[i] * ratio
        row += 1
    for i in lower_index:
        right[row] = -lower[i] * ratio
        row += 1
    contact_frames(normals, axes)
    for k in range(maps.shape[0]):
        for i in range(n_actuators):
            normal = _in_torques(axes, maps, k, 0, i)
            matrix[normal_start + k, i] = -normal
            matrix[soc_start + 3 * k, i] = -friction[k] * normal
            matrix[soc_start + 3 * k + 1, i] = -_in_torques(axes, maps, k, 1, i)
            matrix[soc_start + 3 * k + 2, i] = -_in_torques(axes, maps, k, 2, i)
        pressed = _in_offsets(axes, offsets, k, 0) * ratio
        right[normal_start + k] = pressed - min_normal[k] * ratio
        right[soc_start + 3 * k] = friction[k] * pressed
        right[soc_start + 3 * k + 1] = _in_offsets(axes, offsets, k, 1) * ratio
        right[soc_start + 3 * k + 2] = _in_offsets(axes, offsets, k, 2) * ratio


@njit(cache=True, nogil=True)
def fill_pyramid(
    gamma, wrench, gamma_scale, wrench_scale, upper, lower, maps, normals, offsets, friction, min_normal,
    facets, axes, matrix, high, low, infinity,
):  # fmt: skip
    """daqp's data of min ½xᵀx at unit scale: simple bounds min/max(±limit·a/b, ±``infinity``) (rows 0 … r−1), then
    the general rows: (Γ/a)ᵀ x = w/b (d rows) and each contact's ``facets`` side facets and its floor,
    (d_j − μ cos(π/m) n)·(A x + b') ≤ 0 and −n·(A x + b') ≤ −f_min·a/b, as in ``pyramid_rows`` (b' = b_k·a/b).
    The lower bounds of the pyramid rows (−``infinity``) are the caller's, written once."""
    n_actuators, task_dim = gamma.shape
    ratio = gamma_scale / wrench_scale
    for i in range(n_actuators):
        high[i] = min(upper[i] * ratio, infinity)
        low[i] = max(lower[i] * ratio, -infinity)
    for j in range(task_dim):
        for i in range(n_actuators):
            matrix[j, i] = gamma[i, j] / gamma_scale
        high[n_actuators + j] = low[n_actuators + j] = wrench[j] / wrench_scale
    contact_frames(normals, axes)
    inscribed = math.cos(math.pi / facets)
    row = task_dim
    for k in range(maps.shape[0]):
        normal_offset = _in_offsets(axes, offsets, k, 0) * ratio
        first_offset = _in_offsets(axes, offsets, k, 1) * ratio
        second_offset = _in_offsets(axes, offsets, k, 2) * ratio
        for facet in range(facets):
            angle = 2.0 * math.pi * (facet + 0.5) / facets
            c, s, m = math.cos(angle), math.sin(angle), friction[k] * inscribed
            for i in range(n_actuators):
                matrix[row, i] = (
                    c * _in_torques(axes, maps, k, 1, i)
                    + s * _in_torques(axes, maps, k, 2, i)
                    - m * _in_torques(axes, maps, k, 0, i)
                )
            high[n_actuators + row] = -(c * first_offset + s * second_offset - m * normal_offset)
            row += 1
        for i in range(n_actuators):
            matrix[row, i] = -_in_torques(axes, maps, k, 0, i)
        high[n_actuators + row] = normal_offset - min_normal[k] * ratio
        row += 1


@njit(cache=True, nogil=True)
def cone_excess(maps, normals, offsets, friction, min_normal, torques):
    """(violation, scale) of τ at point contacts: max over k of ‖f_t‖ − μ f_n and f_min − f_n (0 inside), and the
    largest |f| component (at least max f_min), with f_k = A_k τ + b_k; NaN violation for a non-finite τ."""
    n_actuators = torques.shape[0]
    for i in range(n_actuators):
        if not np.isfinite(torques[i]):
            return np.nan, np.nan
    violation, scale = 0.0, 0.0
    for k in range(maps.shape[0]):
        force = np.empty(3)
        for axis in range(3):
            total = offsets[k, axis]
            for i in range(n_actuators):
                total += maps[k, axis, i] * torques[i]
            force[axis] = total
            scale = max(scale, abs(total))
        normal = force[0] * normals[k, 0] + force[1] * normals[k, 1] + force[2] * normals[k, 2]
        t0, t1, t2 = force[0] - normal * normals[k, 0], force[1] - normal * normals[k, 1], force[2] - normal * normals[k, 2]
        tangential = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        violation = max(violation, tangential - friction[k] * normal, min_normal[k] - normal)
        scale = max(scale, min_normal[k])
    return violation, scale


@njit(cache=True, nogil=True)
def ceiling_excess(maps, normals, offsets, min_normal, max_normal, torques):
    """(excess, scale) of τ against the largest normal forces: max over the contacts with a finite f_max of
    n·f − f_max (−∞ where none is finite), and the scale of :func:`cone_excess` (the largest |f| component, at least
    max f_min), with f_k = A_k τ + b_k."""
    n_actuators = torques.shape[0]
    excess, scale = -np.inf, 0.0
    for k in range(maps.shape[0]):
        normal = 0.0
        for axis in range(3):
            total = offsets[k, axis]
            for i in range(n_actuators):
                total += maps[k, axis, i] * torques[i]
            normal += total * normals[k, axis]
            scale = max(scale, abs(total))
        scale = max(scale, min_normal[k])
        if np.isfinite(max_normal[k]):
            excess = max(excess, normal - max_normal[k])
    return excess, scale


@njit(cache=True, nogil=True)
def conic_ceilings(matrix, right, normal_start, ceiling_start, normals, offsets, max_normal, ratio):
    """The rows n·A x ≤ (f_max − n·b)·a/b of the conic data (each the negated floor row at ``normal_start`` + k), or
    0 ≤ 1 where f_max is infinite or the floor row is zero (always met)."""
    n_actuators = matrix.shape[1]
    for k in range(max_normal.shape[0]):
        floor, row = normal_start + k, ceiling_start + k
        active = False
        if np.isfinite(max_normal[k]):
            for i in range(n_actuators):
                if matrix[floor, i] != 0.0:
                    active = True
                    break
        if active:
            pressed = normals[k, 0] * offsets[k, 0] + normals[k, 1] * offsets[k, 1] + normals[k, 2] * offsets[k, 2]
            for i in range(n_actuators):
                matrix[row, i] = -matrix[floor, i]
            right[row] = (max_normal[k] - pressed) * ratio
        else:
            for i in range(n_actuators):
                matrix[row, i] = 0.0
            right[row] = 1.0


@njit(cache=True, nogil=True)
def pyramid_ceilings(matrix, high, low, n_actuators, first_floor, stride, min_normal, max_normal, ratio, infinity):
    """The lower bound (n·b − f_max)·a/b of each contact's floor row −n·A x ≤ (n·b − f_min)·a/b (row ``first_floor`` +
    ``stride``·k of the general rows), which is n·f ≤ f_max; −``infinity`` where f_max is infinite or the row is zero.
    True where any bound was set."""
    any_set = False
    for k in range(max_normal.shape[0]):
        row = first_floor + stride * k
        active = False
        if np.isfinite(max_normal[k]):
            for i in range(matrix.shape[1]):
                if matrix[row, i] != 0.0:
                    active = True
                    break
        if active:
            low[n_actuators + row] = high[n_actuators + row] + (min_normal[k] - max_normal[k]) * ratio
            any_set = True
        else:
            low[n_actuators + row] = -infinity
    return any_set


@njit(cache=True, nogil=True)
def _certified_scales(gamma, wrench, rcond, work, maps, normals, offsets):
    """(a, b) of :func:`~distributors.kernels.instance.unit_scale_certified`, or (0, 0) where it fails or a contact's
    numbers are not finite."""
    gamma_scale, wrench_scale = unit_scale_certified(gamma, wrench, rcond, work)
    if gamma_scale == 0.0 or not contacts_finite(maps, normals, offsets):
        return 0.0, 0.0
    return gamma_scale, wrench_scale


@njit(cache=True, nogil=True)
def conic_inputs(
    gamma, wrench, rcond, work, upper_index, upper, lower_index, lower, maps, normals, offsets, friction, min_normal,
    axes, normal_start, soc_start, matrix, right, scales,
):  # fmt: skip
    """The unit scale with the rank certificate (:func:`~distributors.kernels.instance.unit_scale_certified`), the
    finite test of the contacts, then :func:`fill_conic`; ``scales`` ← (a, b). False where an instance is not
    certified (``distribute`` decides it)."""
    gamma_scale, wrench_scale = _certified_scales(gamma, wrench, rcond, work, maps, normals, offsets)
    if gamma_scale == 0.0:
        return False
    fill_conic(gamma, wrench, gamma_scale, wrench_scale, upper_index, upper, lower_index, lower, maps, normals, offsets,
               friction, min_normal, axes, normal_start, soc_start, matrix, right)  # fmt: skip
    scales[0], scales[1] = gamma_scale, wrench_scale
    return True


@njit(cache=True, nogil=True)
def pyramid_inputs(
    gamma, wrench, rcond, work, upper, lower, maps, normals, offsets, friction, min_normal, facets, axes,
    matrix, high, low, infinity, scales,
):  # fmt: skip
    """As :func:`conic_inputs`, with :func:`fill_pyramid`."""
    gamma_scale, wrench_scale = _certified_scales(gamma, wrench, rcond, work, maps, normals, offsets)
    if gamma_scale == 0.0:
        return False
    fill_pyramid(gamma, wrench, gamma_scale, wrench_scale, upper, lower, maps, normals, offsets, friction, min_normal,
                 facets, axes, matrix, high, low, infinity)  # fmt: skip
    scales[0], scales[1] = gamma_scale, wrench_scale
    return True


@njit(cache=True, nogil=True)
def contact_answer_passes(
    gamma, wrench, lower, upper, answer, torque_scale, torques, numbers, maps, normals, offsets, friction, min_normal,
    equilibrium_rtol, limit_atol, cone_rtol,
):  # fmt: skip
    """τ = answer·``torque_scale`` and every check ``distribute`` makes of it: finite, the relative equilibrium
    residual and limit violation (:func:`~distributors.kernels.instance.answer_checks`, into ``numbers[:5]``) and the
    exact cones at point contacts (:func:`cone_excess`: the violation into ``numbers[5]``, within ``cone_rtol`` of the
    contact forces' size)."""
    answer_checks(gamma, wrench, lower, upper, answer, torque_scale, torques, numbers)
    if not (numbers[0] == 1.0 and numbers[2] <= equilibrium_rtol and numbers[4] <= limit_atol):
        return False
    violation, scale = cone_excess(maps, normals, offsets, friction, min_normal, torques)
    numbers[5] = max(violation, 0.0)
    return violation <= cone_rtol * max(scale, 1e-300)


@njit(cache=True, nogil=True)
def pyramid_answer_passes(
    gamma, wrench, x, lam, matrix, high, low, kkt_rtol, infinity, lower, upper, torque_scale, torques, numbers,
    maps, normals, offsets, friction, min_normal, equilibrium_rtol, limit_atol, cone_rtol,
):  # fmt: skip
    """:func:`pyramid_kkt` of daqp's x, then :func:`contact_answer_passes` of τ = x·``torque_scale``: one call."""
    if not pyramid_kkt(x, lam, matrix, high, low, gamma.shape[1], kkt_rtol, infinity):
        return False
    return contact_answer_passes(gamma, wrench, lower, upper, x, torque_scale, torques, numbers, maps, normals, offsets,
                                 friction, min_normal, equilibrium_rtol, limit_atol, cone_rtol)  # fmt: skip


@warm_up
def _compile_contact(scope: Scope = EVERYTHING) -> None:
    """The signatures of the prepared contact calls: writeable Γ, w, (K, 3, r) maps, (K, 3) normals and offsets."""
    if not scope.prepared_calls:
        return
    n_actuators, task_dim, count = 3, 2, 1
    gamma, wrench = np.vstack((np.eye(task_dim), np.ones((1, task_dim)))), np.ones(task_dim)
    limits, index = np.full(n_actuators, 5.0), np.arange(n_actuators)
    maps, normals, offsets = np.ones((count, 3, n_actuators)), np.array([[0.0, 0.0, 1.0]]), np.zeros((count, 3))
    friction, least, axes = np.full(count, 0.5), np.zeros(count), np.empty((count, 3, 3))
    rows = task_dim + 2 * n_actuators + count + 3 * count
    fill_conic(
        gamma,
        wrench,
        1.0,
        1.0,
        index,
        limits,
        index,
        -limits,
        maps,
        normals,
        offsets,
        friction,
        least,
        axes,
        task_dim + 2 * n_actuators,
        task_dim + 2 * n_actuators + count,
        np.zeros((rows, n_actuators)),
        np.zeros(rows),
    )
    general = task_dim + 5 * count
    fill_pyramid(
        gamma,
        wrench,
        1.0,
        1.0,
        limits,
        -limits,
        maps,
        normals,
        offsets,
        friction,
        least,
        4,
        axes,
        np.zeros((general, n_actuators)),
        np.zeros(n_actuators + general),
        np.zeros(n_actuators + general),
        1e30,
    )
    cone_excess(maps, normals, offsets, friction, least, np.ones(n_actuators))
    most = np.full(count, np.inf)
    ceiling_excess(maps, normals, offsets, least, most, np.ones(n_actuators))
    conic_ceilings(np.zeros((rows + count, n_actuators)), np.zeros(rows + count), task_dim + 2 * n_actuators, rows, normals,
                   offsets, most, 1.0)  # fmt: skip
    pyramid_ceilings(np.zeros((general, n_actuators)), np.zeros(n_actuators + general), np.zeros(n_actuators + general),
                     n_actuators, task_dim + 4, 5, least, most, 1.0, 1e30)  # fmt: skip
    contacts_finite(maps, normals, offsets)
    work, scales = np.empty((task_dim, task_dim)), np.empty(2)
    conic_inputs(gamma, wrench, 1e-12, work, index, limits, index, -limits, maps, normals, offsets, friction, least, axes,
                 task_dim + 2 * n_actuators, task_dim + 2 * n_actuators + count, np.zeros((rows, n_actuators)),
                 np.zeros(rows), scales)  # fmt: skip
    pyramid_inputs(gamma, wrench, 1e-12, work, limits, -limits, maps, normals, offsets, friction, least, 4, axes,
                   np.zeros((general, n_actuators)), np.zeros(n_actuators + general), np.zeros(n_actuators + general),
                   1e30, scales)  # fmt: skip
    contact_answer_passes(gamma, wrench, -limits, limits, np.ones(n_actuators), 1.0, np.empty(n_actuators), np.empty(6),
                          maps, normals, offsets, friction, least, 1e-7, 1e-7, 1e-6)  # fmt: skip
    matrix = np.zeros((general, n_actuators))
    sides = np.ones(n_actuators + general)
    pyramid_answer_passes(gamma, wrench, np.ones(n_actuators), np.zeros(n_actuators + general), matrix, sides, -sides,
                          1e-6, 1e30, -limits, limits, 1.0, np.empty(n_actuators), np.empty(6), maps, normals, offsets,
                          friction, least, 1e-7, 1e-7, 1e-6)  # fmt: skip
    pyramid_kkt(np.ones(n_actuators), np.zeros(n_actuators + general), matrix, np.ones(n_actuators + general),
                -np.ones(n_actuators + general), task_dim, 1e-6, 1e30)  # fmt: skip
