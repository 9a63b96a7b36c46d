"""Compiled eq. (14) with ρ = μᵖ (or r_Sᵖ, from given r_S) for any (r, d): an LU of every Γ_Sᵀ, instance by instance.

The batch sums serve ``distribute``; :func:`mu_average_passes` is one instance with its checks, for the prepared call.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from distributors.core.types import Array
from distributors.kernels.instance import answer_checks, unit_scale_certified
from distributors.kernels.linear_algebra import back_substitute, eliminate
from distributors.kernels.paper.adjugate import adjugate_transpose_times_kernel
from distributors.kernels.warmup import EVERYTHING, Scope, kernel_inputs, read_only, warm_up

MU_WEIGHTS, ADJUGATE_SIGNED, ADJUGATE_PRINTED = 0, 1, 2
"""What :func:`_mu_average_any` sums: ρ_S u_S with ``weights`` = ρ_S/Σρ (eq. 14); sign(det)·adj(Γ_Sᵀ)w = |det| u_S
(eq. 15 with the sign kept) or adj(Γ_Sᵀ)w = det·u_S (eq. 15 as printed), both over Σ μ_S, with ``weights`` =
det Γ_S/Σ μ_S (their signs are the sets' det signs)."""


@njit(cache=True, nogil=True, inline="always")
def _open_instance(gamma, n, accumulated, scales, scaled, row_norms):
    """Instance n's Γ / s into ``scaled`` with s = max|Γ| (1 for Γ = 0) into ``scales``, its rows' norms, and its
    row of ``accumulated`` set to 0."""
    n_actuators, task_dim = scaled.shape
    scale = 0.0
    for i in range(n_actuators):
        accumulated[n, i] = 0.0
        for j in range(task_dim):
            scale = max(scale, abs(gamma[n, i, j]))
    if scale == 0.0:
        scale = 1.0
    scales[n] = scale
    for i in range(n_actuators):
        row = 0.0
        for j in range(task_dim):
            value = gamma[n, i, j] / scale
            scaled[i, j] = value
            row += value * value
        row_norms[i] = math.sqrt(row)


@njit(cache=True, nogil=True)
def _mu_average_sets(  # noqa: C901
    gamma, wrench, sets, power, set_rcond, exact_floor, mode, accumulated, totals, scales, weights, dets, poor
):
    """The sums of eq. (14) with ρ = μᵖ, or of eq. (15) (``mode``), for any (r, d), one instance at a time, over
    the sets an LU solves to full accuracy.

    Γ is first divided by s = max|Γ| (τ scales back: ``scales``). An LU of every Γ_Sᵀ gives det Γ_S (``dets``) and
    u_S. With the Hadamard ratio h = |det Γ_S| / ∏ₖ‖rowₖ Γ_S‖ (scale-free) a set is

    - exactly singular where h ≤ ``exact_floor``: it contributes nothing (``dets`` and ``weights`` 0);
    - ``poor`` where h ≤ ``set_rcond``: its ρ_S is in ``totals`` and ``weights``, but its term, which the solve would
      get wrong, is left to the caller (in limit form, from the set's adjugate);
    - else its term ρ_S u_S (or sign·|det|·u_S, det·u_S) is added to ``accumulated`` (N, r).

    ``weights`` holds ρ_S (``MU_WEIGHTS``) or det Γ_S, not normalised; ``totals`` Σ ρ_S (Σ μ_S for eq. 15).
    """
    count, n_actuators, task_dim = gamma.shape
    n_sets = sets.shape[0]
    matrix = np.empty((task_dim, task_dim))
    vector = np.empty(task_dim)
    solution = np.empty(task_dim)
    scaled = np.empty((n_actuators, task_dim))  # Γ / s, and each row's norm: once per instance, not once per set
    row_norms = np.empty(n_actuators)
    for n in range(count):
        _open_instance(gamma, n, accumulated, scales, scaled, row_norms)
        total = 0.0
        for c in range(n_sets):
            norms = 1.0
            for k in range(task_dim):
                actuator = sets[c, k]
                for j in range(task_dim):
                    matrix[j, k] = scaled[actuator, j]  # Γ_Sᵀ
                norms *= row_norms[actuator]
                vector[k] = wrench[n, k]
            det = eliminate(matrix, vector)  # an LU of Γ_Sᵀ, applied to w as it goes
            hadamard = abs(det) / norms if norms > 0.0 else 0.0
            poor[n, c] = False
            if hadamard <= exact_floor:  # (a NaN ratio is poor, not exact)
                dets[n, c] = 0.0
                weights[n, c] = 0.0
                continue
            dets[n, c] = det
            size = abs(det)
            rho = size if power == 1.0 else (size * size if power == 2.0 else size**power)
            weights[n, c] = rho if mode == MU_WEIGHTS else det
            total += rho
            if not hadamard > set_rcond:
                poor[n, c] = True
                continue
            back_substitute(matrix, vector, solution)
            factor = det if mode == ADJUGATE_PRINTED else rho
            for k in range(task_dim):
                accumulated[n, sets[c, k]] += factor * solution[k]
        totals[n] = total


@njit(cache=True, nogil=True)
def _r_average_sets(gamma, wrench, sets, rconds, power, set_rcond, exact_floor, accumulated, totals, scales, weights, poor):
    """The sums of eq. (14) with ρ = r_Sᵖ for any (r, d), from the sets' r_S = σ_min/σ_max (``rconds``, N × C;
    scale-free), one instance at a time: like :func:`_mu_average_sets`, but a set is classified by its r_S before
    any LU, so that only the sets an LU solves well are factorised.

    A set is exactly singular where r_S ≤ ``exact_floor`` (``weights`` 0, out of ``totals``), ``poor`` where
    r_S ≤ ``set_rcond`` (its ρ_S in ``totals`` and ``weights``, its term left to the caller, in limit form), and
    else its term ρ_S u_S is added to ``accumulated`` (N, r), in units of Γ / max|Γ|.
    """
    count, n_actuators, task_dim = gamma.shape
    n_sets = sets.shape[0]
    matrix = np.empty((task_dim, task_dim))
    vector = np.empty(task_dim)
    solution = np.empty(task_dim)
    scaled = np.empty((n_actuators, task_dim))
    row_norms = np.empty(n_actuators)
    for n in range(count):
        _open_instance(gamma, n, accumulated, scales, scaled, row_norms)
        total = 0.0
        for c in range(n_sets):
            ratio = rconds[n, c]
            poor[n, c] = False
            if ratio <= exact_floor:
                weights[n, c] = 0.0
                continue
            rho = ratio if power == 1.0 else (ratio * ratio if power == 2.0 else ratio**power)
            weights[n, c] = rho
            total += rho
            if not ratio > set_rcond:  # (a NaN ratio is poor)
                poor[n, c] = True
                continue
            for k in range(task_dim):
                actuator = sets[c, k]
                for j in range(task_dim):
                    matrix[j, k] = scaled[actuator, j]  # Γ_Sᵀ
                vector[k] = wrench[n, k]
            eliminate(matrix, vector)
            back_substitute(matrix, vector, solution)
            for k in range(task_dim):
                accumulated[n, sets[c, k]] += rho * solution[k]
        totals[n] = total


@njit(cache=True, nogil=True)
def _mu_average_any(gamma, wrench, sets, power, set_rcond, mode, torques, weights, flagged):
    """τ (N, r) and the normalised weights of :func:`_mu_average_sets`, where no set is poor or exactly singular;
    an instance with such a set is ``flagged`` (the single-instance path hands it to ``distribute``)."""
    count, n_actuators, _ = gamma.shape
    n_sets = sets.shape[0]
    totals = np.empty(count)
    scales = np.empty(count)
    dets = np.empty((count, n_sets))
    poor = np.empty((count, n_sets), dtype=np.bool_)
    _mu_average_sets(gamma, wrench, sets, power, set_rcond, -1.0, mode, torques, totals, scales, weights, dets, poor)
    for n in range(count):
        flagged[n] = False
        for c in range(n_sets):
            if poor[n, c]:
                flagged[n] = True
        if flagged[n]:
            continue
        for i in range(n_actuators):
            torques[n, i] = torques[n, i] / totals[n] / scales[n]
        for c in range(n_sets):
            weights[n, c] /= totals[n]


def mu_average_any(
    gamma: Array, wrench: Array, sets: np.ndarray, power: float, set_rcond: float, mode: int = MU_WEIGHTS
) -> tuple[Array, Array, np.ndarray]:
    """τ and the normalised weights of eq. (14), ρ = μᵖ (or of eq. 15, ``mode``), any (r, d); ``flagged`` instances
    need the numpy path."""
    gamma, wrench = kernel_inputs(gamma, wrench)
    count, n_actuators = gamma.shape[:2]
    torques = np.empty((count, n_actuators))
    weights = np.empty((count, sets.shape[0]))
    flagged = np.empty(count, dtype=np.bool_)
    _mu_average_any(
        gamma,
        wrench,
        np.ascontiguousarray(sets, dtype=np.int64),
        float(power),
        float(set_rcond),
        int(mode),
        torques,
        weights,
        flagged,
    )
    return torques, weights, flagged


class SetSums(NamedTuple):
    """What :func:`mu_average_sets` returns (see :func:`_mu_average_sets`)."""

    accumulated: Array  # (N, r), in units of Γ / max|Γ|
    totals: Array  # (N,)
    scales: Array  # (N,) max|Γ|
    weights: Array  # (N, C) ρ_S, or det Γ_S for eq. (15)
    dets: Array  # (N, C), 0 for the exactly singular sets
    poor: np.ndarray  # (N, C) bool: the sets whose terms are not in ``accumulated``

    @classmethod
    def empty(cls, count: int, n_actuators: int, n_sets: int, *, with_dets: bool = True) -> SetSums:
        """Empty sums of ``count`` instances for a kernel to fill (``dets`` (0, 0) when the kernel computes none)."""
        return cls(
            np.empty((count, n_actuators)),
            np.empty(count),
            np.empty(count),
            np.empty((count, n_sets)),
            np.empty((count, n_sets) if with_dets else (0, 0)),
            np.empty((count, n_sets), dtype=np.bool_),
        )


def mu_average_sets(
    gamma: Array, wrench: Array, sets: np.ndarray, power: float, set_rcond: float, exact_floor: float, mode: int = MU_WEIGHTS
) -> SetSums:
    """The sums of eq. (14) with ρ = μᵖ (or of eq. 15, ``mode``) over the sets an LU solves well, any (r, d)."""
    gamma, wrench = kernel_inputs(gamma, wrench)
    sums = SetSums.empty(*gamma.shape[:2], sets.shape[0])
    members = np.ascontiguousarray(sets, dtype=np.int64)
    _mu_average_sets(gamma, wrench, members, float(power), float(set_rcond), float(exact_floor), int(mode), *sums)
    return sums


def r_average_sets(
    gamma: Array, wrench: Array, sets: np.ndarray, rconds: Array, power: float, set_rcond: float, exact_floor: float
) -> SetSums:
    """The sums of eq. (14) with ρ = r_Sᵖ over the sets an LU solves well, any (r, d), from the sets' r_S (N, C)
    (see :func:`_r_average_sets`); ``dets`` is not computed (empty)."""
    gamma, wrench = kernel_inputs(gamma, wrench)
    sums = SetSums.empty(*gamma.shape[:2], sets.shape[0], with_dets=False)
    members = np.ascontiguousarray(sets, dtype=np.int64)
    ratios = np.ascontiguousarray(rconds, dtype=np.float64)
    accumulated, totals, scales, weights, _, poor = sums
    numbers = float(power), float(set_rcond), float(exact_floor)
    _r_average_sets(gamma, wrench, members, ratios, *numbers, accumulated, totals, scales, weights, poor)
    return sums


@njit(cache=True, nogil=True)
def mu_average_passes(gamma, wrench, sets, power, set_rcond, mode, rcond, lower, upper, rtol, torques, weights, numbers):
    """Eq. (14), ρ = μᵖ, or eq. (15) (``mode``, as in :func:`_mu_average_sets`), of one
    instance into ``torques`` (1, r) and ``weights`` (1, C); False where ``distribute`` should decide (the rank not
    certified, a set in limit form, a check that fails)."""
    n_actuators, task_dim = gamma.shape
    work = np.empty((task_dim, task_dim))
    gamma_scale, _ = unit_scale_certified(gamma, wrench, rcond, work)
    if gamma_scale == 0.0:
        return False
    flagged = np.empty(1, dtype=np.bool_)
    _mu_average_any(
        gamma.reshape((1, n_actuators, task_dim)),
        wrench.reshape((1, task_dim)),
        sets,
        power,
        set_rcond,
        mode,
        torques,
        weights,
        flagged,
    )
    if flagged[0]:
        return False
    answer_checks(gamma, wrench, lower, upper, torques[0], 1.0, torques[0], numbers)
    return numbers[0] == 1.0 and numbers[2] <= rtol


@njit(cache=True, nogil=True)
def finish_limit_form_instance(gamma, wrench, sets, power, exact_floor, sums_row, torques):
    """The limit-form completion of eq. (14), ρ = μᵖ, for one instance at d ≥ 4, as ``_finished_sums`` does it in
    numpy for a batch: each poor set's Γ_S / max|Γ|, det Γ_S by LU, its Hadamard ratio; an exactly singular one
    (ratio ≤ ``exact_floor``) leaves the total, the others add sign(det)|det|ᵖ⁻¹ adj(Γ_Sᵀ)w (the pivoted-QR
    adjugate of :mod:`distributors.kernels.paper.adjugate`). ``sums_row`` = (accumulated (r,), total (1,), scale
    (1,), weights (C,), dets (C,), poor (C,)) of :class:`SetSums` at this instance, completed in place; τ into
    ``torques``."""
    accumulated, total, scale, weights, dets, poor = sums_row
    task_dim = gamma.shape[1]
    sub, vector, numerator = np.empty((1, task_dim, task_dim)), np.empty((1, task_dim)), np.empty((1, task_dim))
    for j in range(task_dim):
        vector[0, j] = wrench[j]
    for c in range(sets.shape[0]):
        if not poor[c]:
            continue
        rows = 1.0
        for i in range(task_dim):
            norm = 0.0
            for j in range(task_dim):
                value = gamma[sets[c, i], j] / scale[0]
                sub[0, i, j] = value
                norm += value * value
            rows *= math.sqrt(norm)
        det = np.linalg.det(sub[0])
        ratio = abs(det) / rows if rows > 0.0 else 0.0
        if ratio <= exact_floor:  # exactly singular: no term, and its ρ leaves the total
            total[0] -= weights[c]
            weights[c] = 0.0
            dets[c] = 0.0
            continue
        dets[c] = det
        coefficient = math.copysign(abs(det) ** (power - 1.0), det)
        adjugate_transpose_times_kernel(sub, vector, numerator)
        for i in range(task_dim):
            accumulated[sets[c, i]] += coefficient * numerator[0, i]
    for i in range(accumulated.shape[0]):
        torques[i] = accumulated[i] / total[0] / scale[0]


@warm_up
def _compile_mu_any(scope: Scope = EVERYTHING) -> None:
    gamma = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]])
    wrench = np.array([[1.0, 2.0, 3.0]])
    sets = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], dtype=np.int64)
    for example, load, members in ((gamma, wrench, sets), (*read_only(gamma, wrench), sets), (gamma, wrench, *read_only(sets))):
        for power in (1.0, 2.0, 3.0):
            mu_average_any(example, load, members, power, 1e-8)
        for mode in (ADJUGATE_SIGNED, ADJUGATE_PRINTED):
            mu_average_any(example, load, members, 1.0, 1e-8, mode)
        for mode in (MU_WEIGHTS, ADJUGATE_SIGNED, ADJUGATE_PRINTED):
            for power in (1.0, 2.0, 3.0) if mode == MU_WEIGHTS else (1.0,):
                mu_average_sets(example, load, members, power, 1e-8, 1e-15, mode)
        for power in (1.0, 2.0, 3.0):
            r_average_sets(example, load, members, np.full((1, 4), 0.5), power, 1e-8, 1e-15)
    if not scope.prepared_calls:
        return
    wide = np.vstack([np.eye(4), np.ones((1, 4))])
    members = np.array([[0, 1, 2, 3], [0, 1, 2, 4]], dtype=np.int64)
    row = (np.zeros(5), np.ones(1), np.ones(1), np.ones(2), np.ones(2), np.ones(2, dtype=np.bool_))
    finish_limit_form_instance(wide, np.ones(4), members, 1.0, 1e-15, row, np.empty(5))
    lower, upper = read_only(np.full(4, -5.0), np.full(4, 5.0))
    mu_average_passes(
        gamma[0], wrench[0], sets, 1.0, 1e-8, 0, 1e-15, lower, upper, 1e-9, np.empty((1, 4)), np.empty((1, 4)), np.empty(6)
    )
