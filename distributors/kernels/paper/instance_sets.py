"""Compiled primary-set closed forms of one instance for any d (the single-instance path, :mod:`distributors.prepared.call`).

- :func:`single_set_passes`: the switching schemes (the set of largest μ_S or r_S) and master–slave (a fixed set),
  τ = u_S of eq. (9) on the chosen set, the others idle;
- :func:`r_average_passes`: eq. (14) with ρ = r_Sᵖ, from the sets' r_S (their singular values come from LAPACK,
  as in ``distribute``).

Both certify the rank of Γ first (:func:`~distributors.kernels.instance.unit_scale_certified`), solve each set by an
LU of Γ_Sᵀ / a (a a power of two near max|Γ|, so the scaling is exact) and make the checks of ``distribute``; they
return "not answered" whenever ``distribute`` should decide instead: a set near singular, and for the switching
schemes a best set whose score another set's comes within :data:`TIE` of, where the two paths' round-off could
choose differently.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.instance import answer_checks, unit_scale_certified
from distributors.kernels.linear_algebra import back_substitute, eliminate
from distributors.kernels.paper.single_set_d2 import MASTER_SLAVE, SWITCH_MU
from distributors.kernels.warmup import EVERYTHING, Scope, read_only, warm_up

TIE = 1e-9
"""Two sets whose scores differ by less than this fraction of the larger are a tie: which one is best is then a
matter of round-off (an LU's determinant here, LAPACK's in ``distribute``), so ``distribute`` decides."""


NORMAL_SCORES = (1e-280, 1e280)
"""μ_S of the chosen set, on Γ's own scale, must lie between these: ``distribute`` computes the determinants of the
unscaled Γ_S, which at the ends of the float range underflow or overflow (all of them 0 or ∞: a tie it breaks by
order), so there it decides."""


@njit(cache=True, nogil=True, inline="always")
def _load_set(gamma, members, inverse_scale, wrench, matrix, vector):
    """matrix ← Γ_Sᵀ/a for the actuators ``members``, vector ← w."""
    task_dim = members.shape[0]
    for k in range(task_dim):
        for j in range(task_dim):
            matrix[j, k] = gamma[members[k], j] * inverse_scale
        vector[k] = wrench[k]


@njit(cache=True, nogil=True, inline="always")
def _solve_set(gamma, members, inverse_scale, wrench, matrix, vector, solution):
    """solution ← u_S of (Γ_S/a)ᵀ u = w (eq. 9) by an LU of Γ_Sᵀ/a; False where a pivot is exactly 0."""
    _load_set(gamma, members, inverse_scale, wrench, matrix, vector)
    if eliminate(matrix, vector) == 0.0:
        return False
    back_substitute(matrix, vector, solution)
    return True


@njit(cache=True, nogil=True)
def single_set_passes(gamma, wrench, sets, scores, criterion, rcond, set_rcond, lower, upper, rtol, torques, numbers):
    """u_S (eq. 9) of one chosen set into ``torques`` (r,); returns the chosen row of ``sets``, or −1 where
    ``distribute`` should decide.

    ``criterion``: ``SWITCH_MU`` computes μ_S = |det Γ_S| of every set into ``scores`` (C,) (on Γ/a, then scaled
    back by aᵈ, exact for a power of two); ``SWITCH_R`` takes the r_S the caller put there; ``MASTER_SLAVE`` solves
    ``sets[0]``, certified to have σ_min/σ_max well above ``set_rcond`` (its SINGULAR status is distribute's to give).
    ``numbers`` as in :func:`~distributors.kernels.instance.answer_checks`.
    """
    n_actuators, task_dim = gamma.shape
    matrix = np.empty((task_dim, task_dim))
    vector = np.empty(task_dim)
    solution = np.empty(task_dim)
    gamma_scale, _ = unit_scale_certified(gamma, wrench, rcond, matrix)
    if gamma_scale == 0.0:
        return -1
    inverse_scale = 1.0 / gamma_scale
    n_sets = sets.shape[0]
    best = 0
    if criterion == MASTER_SLAVE:
        rows = np.empty((task_dim, task_dim))
        for k in range(task_dim):
            for j in range(task_dim):
                rows[k, j] = gamma[sets[0, k], j]
        if unit_scale_certified(rows, wrench, set_rcond, matrix)[0] == 0.0:
            return -1
    else:
        if criterion == SWITCH_MU:
            for c in range(n_sets):
                _load_set(gamma, sets[c], inverse_scale, wrench, matrix, vector)
                scores[c] = abs(eliminate(matrix, vector))
        for c in range(n_sets):
            if not np.isfinite(scores[c]):
                return -1
            if scores[c] > scores[best]:  # the first of equal maxima, as np.argmax
                best = c
        for c in range(n_sets):
            if c != best and scores[c] >= scores[best] * (1.0 - TIE):
                return -1
    if not _solve_set(gamma, sets[best], inverse_scale, wrench, matrix, vector, solution):
        return -1
    answer = np.zeros(n_actuators)
    for k in range(task_dim):
        answer[sets[best, k]] = solution[k]
    answer_checks(gamma, wrench, lower, upper, answer, inverse_scale, torques, numbers)
    if not (numbers[0] == 1.0 and numbers[2] <= rtol):
        return -1
    if criterion == SWITCH_MU:
        scores[best] *= gamma_scale**task_dim
        if not NORMAL_SCORES[0] < scores[best] < NORMAL_SCORES[1]:
            return -1
    return best


@njit(cache=True, nogil=True)
def r_average_passes(gamma, wrench, sets, rconds, power, set_rcond, rcond, lower, upper, rtol, torques, weights, numbers):
    """Eq. (14) with ρ_S = r_Sᵖ, from the sets' ``rconds`` (C,), into ``torques`` (r,) and the normalised ``weights``
    (C,); False where ``distribute`` should decide: the rank not certified, a set with r_S ≤ ``set_rcond`` (whose
    term ``distribute`` takes in limit form, or drops as exactly singular), a check that fails."""
    n_actuators, task_dim = gamma.shape
    matrix = np.empty((task_dim, task_dim))
    vector = np.empty(task_dim)
    solution = np.empty(task_dim)
    gamma_scale, _ = unit_scale_certified(gamma, wrench, rcond, matrix)
    if gamma_scale == 0.0:
        return False
    inverse_scale = 1.0 / gamma_scale
    answer = np.zeros(n_actuators)
    total = 0.0
    for c in range(sets.shape[0]):
        ratio = rconds[c]
        if not ratio > set_rcond:
            return False
        rho = ratio if power == 1.0 else ratio**power
        weights[c] = rho
        total += rho
        if not _solve_set(gamma, sets[c], inverse_scale, wrench, matrix, vector, solution):
            return False
        for k in range(task_dim):
            answer[sets[c, k]] += rho * solution[k]
    for i in range(n_actuators):
        answer[i] /= total
    for c in range(sets.shape[0]):
        weights[c] /= total
    answer_checks(gamma, wrench, lower, upper, answer, inverse_scale, torques, numbers)
    return numbers[0] == 1.0 and numbers[2] <= rtol


@warm_up
def _compile_instance_sets(scope: Scope = EVERYTHING) -> None:
    if not scope.prepared_calls:  # these are the prepared call's alone
        return
    gamma = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    wrench = np.array([1.0, 2.0, 3.0])
    lower, upper = read_only(np.full(4, -5.0), np.full(4, 5.0))
    numbers = np.empty(6)
    sets = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], dtype=np.int64)
    scores = np.ones(4)
    for criterion in (SWITCH_MU, MASTER_SLAVE):
        single_set_passes(gamma, wrench, sets, scores, criterion, 1e-15, 1e-15, lower, upper, 1e-9, np.empty(4), numbers)
    r_average_passes(gamma, wrench, sets, scores, 1.0, 1e-8, 1e-15, lower, upper, 1e-9, np.empty(4), np.empty(4), numbers)
