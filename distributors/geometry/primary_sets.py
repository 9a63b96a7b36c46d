"""Primary actuator sets: enumeration, basic solutions and their indices.

Section III of Kumar & Gardner (1990). Any d of the r actuators form a
*primary set* S; its rows of Γ form the square matrix Γ_S (eq. 9) and, when
Γ_S is nonsingular, the basic solution u_S solves Γ_Sᵀ u_S = w with the other
r − d torques zero. Each set is scored by

- μ_S = sqrt(det(Γ_S Γ_Sᵀ)) = |det Γ_S|, the force-ellipsoid volume (eq. 10, 11);
- r_S = 1 / cond(Γ_S), the isotropy of that ellipsoid (eq. 10).

All functions are batch-first: Γ has shape (..., r, d) and results carry the
same leading dimensions followed by the set axis of length C = C(r, d), in
the lexicographic order of :func:`primary_sets`.
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from distributors.core.problem import Array
from distributors.kernels.geometry.singular_values import set_singular_values


@lru_cache(maxsize=64)
def _primary_sets_cached(n_actuators: int, task_dim: int) -> npt.NDArray[np.intp]:
    combos = np.array(list(itertools.combinations(range(n_actuators), task_dim)), dtype=np.intp)
    combos.setflags(write=False)
    return combos


def primary_sets(n_actuators: int, task_dim: int) -> npt.NDArray[np.intp]:
    """All C(r, d) primary actuator sets, 0-based, in lexicographic order.

    Returns
    -------
    ndarray of int, shape (C, d)
        Row k lists the actuators of set k; read-only.
    """
    if not 1 <= task_dim <= n_actuators:
        raise ValueError(f"need 1 <= d <= r; got r = {n_actuators}, d = {task_dim}")
    return _primary_sets_cached(n_actuators, task_dim)


def set_temporaries_bytes(n_actuators: int, task_dim: int, copies: float) -> int:
    """Bytes per instance of ``copies`` arrays holding a d × (d + 1) block (Γ_S and a column) for each of the C(r, d) sets.

    What a method that enumerates the primary sets declares as its
    :meth:`~distributors.core.distributor.Distributor.working_bytes`.
    """
    from math import comb

    return int(copies * comb(n_actuators, task_dim) * task_dim * (task_dim + 1) * 8)


@lru_cache(maxsize=64)
def _labels_cached(n_actuators: int, task_dim: int) -> tuple[str, ...]:
    return tuple(",".join(str(i + 1) for i in combo) for combo in primary_sets(n_actuators, task_dim))


def primary_set_labels(n_actuators: int, task_dim: int) -> list[str]:
    """Labels of the primary sets in the paper's 1-based numbering, e.g. '1,3' (a new list of shared strings: a
    batch solved in slices, one list per slice, does not hold C(r, d) new strings per slice)."""
    return list(_labels_cached(n_actuators, task_dim))


def submatrices(gamma: Array) -> Array:
    """Γ_S for every primary set S (eq. 9).

    Parameters
    ----------
    gamma : Array, shape (..., r, d)

    Returns
    -------
    Array, shape (..., C, d, d)
        Row k of Γ_S is row S[k] of Γ.
    """
    n_actuators, task_dim = gamma.shape[-2:]
    return gamma[..., primary_sets(n_actuators, task_dim), :]


def adjugate(matrices: Array) -> Array:
    """The adjugate adj(A) of each square matrix, with adj(A) A = det(A) I.

    Closed forms for d ≤ 3; beyond, the singular value decomposition
    A = U Σ Vᵀ gives adj(A) = det(U) det(V) · V diag(∏_{j≠i} σ_j) Uᵀ, which
    is exact for singular A as well (no division).

    Parameters
    ----------
    matrices : Array, shape (..., d, d)

    Returns
    -------
    Array, shape (..., d, d)
    """
    task_dim = matrices.shape[-1]
    if matrices.shape[-2] != task_dim:
        raise ValueError(f"adjugate needs square matrices; got shape {matrices.shape}")
    if task_dim == 1:
        return np.ones_like(matrices)
    if task_dim == 2:
        result = np.empty_like(matrices)
        result[..., 0, 0] = matrices[..., 1, 1]
        result[..., 0, 1] = -matrices[..., 0, 1]
        result[..., 1, 0] = -matrices[..., 1, 0]
        result[..., 1, 1] = matrices[..., 0, 0]
        return result
    if task_dim == 3:
        rows = [matrices[..., i, :] for i in range(3)]
        columns = [np.cross(rows[1], rows[2]), np.cross(rows[2], rows[0]), np.cross(rows[0], rows[1])]
        return np.stack(columns, axis=-1)
    return adjugate_by_svd(matrices)


def adjugate_by_svd(matrices: Array) -> Array:
    """The adjugate through the SVD, for any d (see :func:`adjugate`)."""
    u, sigma, vt = np.linalg.svd(matrices)
    task_dim = matrices.shape[-1]
    others = np.empty_like(sigma)
    for i in range(task_dim):
        others[..., i] = np.prod(np.delete(sigma, i, axis=-1), axis=-1)
    sign = np.linalg.det(u) * np.linalg.det(vt)
    return sign[..., None, None] * np.einsum("...ji,...j,...kj->...ik", vt, others, u)


def determinants(gamma: Array) -> Array:
    """det Γ_S for every primary set, shape (..., C). Its sign matters for eq. (15)."""
    return square_determinants(submatrices(gamma))


def square_determinants(matrices: Array) -> Array:
    """det A of each square matrix (..., d, d): the closed form for d = 2 (exact to rounding), LU beyond."""
    with np.errstate(over="ignore", invalid="ignore"):  # ±inf or NaN at the ends of the float range: the callers judge
        if matrices.shape[-1] == 2:
            return matrices[..., 0, 0] * matrices[..., 1, 1] - matrices[..., 0, 1] * matrices[..., 1, 0]
        return np.linalg.det(matrices)


def hadamard_ratios(matrices: Array, dets: Array) -> Array:
    """|det A| / ∏ᵢ‖rowᵢ A‖ of each square matrix (..., d, d) with its determinant ``dets`` (...): scale-free, 1 for
    orthogonal rows, 0 for dependent ones (and for a zero row)."""
    row_norms = np.prod(np.linalg.norm(matrices, axis=-1), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(row_norms > 0, np.abs(dets) / np.where(row_norms > 0, row_norms, 1.0), 0.0)


def manipulability(gamma: Array) -> Array:
    """μ_S = sqrt(det(Γ_S Γ_Sᵀ)) = |det Γ_S| (eq. 10), shape (..., C)."""
    return np.abs(determinants(gamma))


def singular_values_of_sets(gamma: Array, *, compiled: bool = True) -> Array:
    """The singular values of every primary set's Γ_S (eq. 9), descending, shape (..., C, d).

    ``compiled``: by the compiled one-sided Jacobi method (:mod:`distributors.kernels.geometry.singular_values`, 5–16×
    faster than LAPACK for d = 3…6, as accurate, and without copying every Γ_S); else by LAPACK
    (``np.linalg.svd`` of :func:`submatrices`), the numpy reference that ``kernel='generic'`` keeps.
    """
    if not compiled:
        return np.linalg.svd(submatrices(gamma), compute_uv=False)
    gamma = np.asarray(gamma, dtype=np.float64)
    n_actuators, task_dim = gamma.shape[-2:]
    sets = primary_sets(n_actuators, task_dim)
    flat = gamma.reshape((-1, n_actuators, task_dim))
    return set_singular_values(flat, sets).reshape(gamma.shape[:-2] + sets.shape)


def reciprocal_condition(gamma: Array, *, compiled: bool = True) -> Array:
    """r_S = σ_min(Γ_S) / σ_max(Γ_S) = 1 / cond(Γ_S) (eq. 10), shape (..., C).

    0 for a singular Γ_S (including Γ_S = 0). ``compiled``: see :func:`singular_values_of_sets`.
    """
    return rcond_of_singular_values(singular_values_of_sets(gamma, compiled=compiled))


def rcond_of_singular_values(sigma: Array) -> Array:
    """σ_min / σ_max from singular values in descending order (..., d): :func:`reciprocal_condition`'s r_S, 0 where
    σ_max = 0."""
    largest = sigma[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(largest > 0, sigma[..., -1] / np.where(largest > 0, largest, 1.0), 0.0)


def ellipsoid_axes(gamma: Array) -> tuple[Array, Array]:
    """Principal semi-axes of each set's force ellipsoid (eq. 11).

    The ellipsoid {w : wᵀ(Γ_Sᵀ Γ_S)⁻¹ w = 1} is the set of wrenches that need
    ‖u_S‖ = 1. Its semi-axes are the singular values σ_k of Γ_S, along the
    right singular vectors v_k.

    Returns
    -------
    lengths : Array, shape (..., C, d)
        σ_k, descending.
    directions : Array, shape (..., C, d, d)
        ``directions[..., :, k]`` is the unit axis of length ``lengths[..., k]``.
    """
    _, sigma, vt = np.linalg.svd(submatrices(gamma))
    return sigma, np.swapaxes(vt, -1, -2)


def scaled_basic_solutions(gamma: Array, wrench: Array) -> tuple[Array, Array]:
    """adj(Γ_Sᵀ) w and det Γ_S for every primary set: u_S without the division.

    Since Γ_Sᵀ u_S = w, u_S = adj(Γ_Sᵀ) w / det Γ_S. The numerator is finite
    and continuous even where Γ_S is singular, which is what eq. (15) exploits.

    Parameters
    ----------
    gamma : Array, shape (..., r, d)
    wrench : Array, shape (..., d)

    Returns
    -------
    numerators : Array, shape (..., C, d)
        adj(Γ_Sᵀ) w = adj(Γ_S)ᵀ w, the torques of the set's d actuators
        times det Γ_S.
    dets : Array, shape (..., C)
    """
    sub = submatrices(gamma)
    adjugates = adjugate(sub)
    numerators = np.einsum("...cji,...j->...ci", adjugates, wrench)
    dets = determinants(gamma)
    return numerators, dets


def scaled_basic_solutions_by_solve(
    gamma: Array, wrench: Array, set_rcond: float, *, transpose: bool = True
) -> tuple[Array, Array]:
    """:func:`scaled_basic_solutions` for d ≥ 4 at the cost of LU: det Γ_S · u_S by a solve where Γ_S is well
    conditioned, the SVD adjugate only for the sets whose Hadamard ratio |det Γ_S| / ∏‖rows‖ is at most ``set_rcond``.

    The two agree to rounding wherever the solve is accurate (adj(A) = det(A)·A⁻¹); the adjugate keeps the numerator
    finite and continuous where it is not (eq. 15). ``transpose=False`` gives adj(Γ_S) w = det Γ_S · Γ_S⁻¹ w instead
    of adj(Γ_Sᵀ) w.

    Returns
    -------
    numerators : Array, shape (..., C, d)
    dets : Array, shape (..., C)
    """
    sub = submatrices(gamma)
    dets = square_determinants(sub)
    poor = hadamard_ratios(sub, dets) <= set_rcond
    safe = np.where(poor[..., None, None], np.eye(sub.shape[-1]), sub)
    systems = np.swapaxes(safe, -1, -2) if transpose else safe
    right = np.broadcast_to(wrench[..., None, :, None], dets.shape + (sub.shape[-1], 1))
    numerators = dets[..., None] * np.linalg.solve(systems, right)[..., 0]
    where = np.nonzero(poor)
    if where[0].size:
        adjugates = adjugate(sub[where])
        numerators[where] = np.einsum("sji,sj->si" if transpose else "sij,sj->si", adjugates, wrench[where[:-1]])
    return numerators, dets


def scatter_to_actuators(set_values: Array, n_actuators: int) -> Array:
    """Place per-set torques (..., C, d) on the r actuators: (..., C, r), zeros elsewhere."""
    count, task_dim = set_values.shape[-2:]
    combos = primary_sets(n_actuators, task_dim)
    if combos.shape[0] != count:
        raise ValueError(f"expected C = {combos.shape[0]} sets for r = {n_actuators}, d = {task_dim}; got {count}")
    placement = np.zeros((count, task_dim, n_actuators))
    placement[np.arange(count)[:, None], np.arange(task_dim)[None, :], combos] = 1.0
    return np.einsum("...cd,cdr->...cr", set_values, placement)


def basic_solutions(gamma: Array, wrench: Array) -> Array:
    """The basic solutions u_S of eq. (9) on all r actuators.

    Parameters
    ----------
    gamma : Array, shape (..., r, d)
    wrench : Array, shape (..., d)

    Returns
    -------
    Array, shape (..., C, r)
        u_S, zero outside S; NaN rows for sets whose Γ_S is exactly singular.
    """
    numerators, dets = scaled_basic_solutions(gamma, wrench)
    with np.errstate(divide="ignore", invalid="ignore"):
        solutions = numerators / dets[..., None]
    solutions[dets == 0] = np.nan
    return scatter_to_actuators(solutions, gamma.shape[-2])


def set_rconds(gamma: Array, sets: np.ndarray) -> Array | None:
    """r_S = σ_min/σ_max of every set by the compiled singular values (which scale each Γ_S by its own max|Γ_S|): the
    numbers of ``distribute``'s r weights and switching scheme. None where Γ is not finite (the instance is
    ``distribute``'s)."""
    if not np.isfinite(gamma).all():
        return None
    return rcond_of_singular_values(set_singular_values(gamma[None], sets)[0])
