"""The wrenches a box of torques can balance: the zonotope Z = {Γᵀτ : l ≤ τ ≤ u}, its facets and margins.

With bounded actuators (cables in [t_min, t_max], motors in [−τ_max, τ_max])
the wrenches the actuators can supply form the zonotope Z = Σᵢ Γᵢ [lᵢ, uᵢ]
(Γᵢ the i-th row of Γ, eq. 7 of Kumar & Gardner 1990). Every facet of Z is
parallel to d − 1 independent rows, so its normal is the generalised cross
product of those rows, and the candidate normals of all C(r, d − 1) row sets
contain every facet normal (the hyperplane-shifting method of Gouttefarde &
Krut, 2010). From them:

- :func:`capacity_margin`: the signed distance from w to the boundary of Z,
  positive inside (the radius of the largest ball of wrenches around w that
  the box can still balance), negative outside;
- :func:`outside_zonotope`: a Farkas certificate that no τ in the box balances
  w (an exact feasibility verdict, batched; :func:`instance_outside_test` for one instance per call);
- :func:`wrench_closure`: whether positive tensions resist every wrench
  direction (the rows positively span R^d).

Everything is batched over a leading axis and knows only arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import combinations
from math import comb

import numpy as np
import numpy.typing as npt

from distributors.core.problem import Array
from distributors.kernels.geometry.zonotope import facet_normals_compiled, outside_compiled, outside_instance
from distributors.kernels.warmup import direct_entry

MAX_NORMALS = 20_000
"""Above C(r, d − 1) candidate normals, the enumeration is refused (the caller uses an LP instead)."""


def normal_count(n_actuators: int, task_dim: int) -> int:
    """C(r, d − 1): the candidate facet normals of :func:`facet_normals`."""
    return comb(n_actuators, task_dim - 1)


def row_sets(gamma: Array) -> npt.NDArray[np.intp]:
    """The C(r, d − 1) sets of d − 1 rows of Γ (N, r, d), one per row of the result.

    Raises
    ------
    ValueError
        More than :data:`MAX_NORMALS` sets, or d < 2.
    """
    _, n_actuators, task_dim = gamma.shape
    if task_dim < 2:
        raise ValueError(f"facet normals need d ≥ 2; got d = {task_dim}")
    if normal_count(n_actuators, task_dim) > MAX_NORMALS:
        raise ValueError(
            f"C({n_actuators}, {task_dim - 1}) = {normal_count(n_actuators, task_dim):,} facet normals exceed {MAX_NORMALS:,}"
        )
    return np.array(list(combinations(range(n_actuators), task_dim - 1)), dtype=np.intp).reshape(-1, task_dim - 1)


def facet_normals(gamma: Array) -> Array:
    """Unit candidate facet normals of Z: one per set of d − 1 rows, shape (N, C(r, d − 1), d).

    The normal of rows g₁ … g_{d−1} is orthogonal to all of them: the null
    vector of one QR factorisation (:mod:`distributors.kernels.geometry.zonotope`). Its
    sign is arbitrary (every use takes ±n). Rows whose volume
    √det(AAᵀ), the norm of their generalised cross product, is at most
    10⁻¹² max|A|^(d−1) give NaN (no facet).

    Raises
    ------
    ValueError
        More than :data:`MAX_NORMALS` candidates, or d < 2.
    """
    return facet_normals_compiled(gamma, row_sets(gamma))


def facet_normals_numpy(gamma: Array) -> Array:
    """:func:`facet_normals` by d determinants per set, with the cross product's sign: the reference of the kernel.

    The normal of rows g₁ … g_{d−1} is their generalised cross product:
    component j is (−1)ʲ times the minor with column j left out, so it is
    orthogonal to every row of the set. Sets of dependent rows give a zero
    vector, which is returned as NaN (no facet).

    Raises
    ------
    ValueError
        More than :data:`MAX_NORMALS` candidates, or d < 2.
    """
    sets = row_sets(gamma)
    task_dim = gamma.shape[2]
    rows = gamma[:, sets, :]  # (N, K, d-1, d)
    normals = np.empty(rows.shape[:2] + (task_dim,))
    for column in range(task_dim):
        kept = [c for c in range(task_dim) if c != column]
        minor = rows[..., kept]
        normals[..., column] = (-1.0) ** column * (minor[..., 0, 0] if task_dim == 2 else np.linalg.det(minor))
    length = np.linalg.norm(normals, axis=-1, keepdims=True)
    scale = np.abs(rows).max(axis=(-2, -1), keepdims=False)[..., None] ** (task_dim - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = normals / length
    degenerate = ~(length > 1e-12 * np.maximum(scale, np.finfo(float).tiny))
    unit[np.broadcast_to(degenerate, unit.shape)] = np.nan
    return unit


def support(gamma: Array, lower: Array, upper: Array, directions: Array) -> Array:
    """h_Z(n) = max over the box of nᵀΓᵀτ = Σᵢ max(lᵢ gᵢ·n, uᵢ gᵢ·n), for directions (N, K, d): shape (N, K)."""
    signal = np.einsum("nrd,nkd->nkr", gamma, directions)
    with np.errstate(invalid="ignore"):
        best = np.where(signal > 0, upper[:, None, :] * signal, np.where(signal < 0, lower[:, None, :] * signal, 0.0))
    return best.sum(axis=-1)


def capacity_margin(gamma: Array, wrench: Array, lower: Array, upper: Array, *, normals: Array | None = None) -> Array:
    """Signed distance from w to the boundary of Z = {Γᵀτ : l ≤ τ ≤ u}, per instance (N,).

    s = min over facet normals ±n of h_Z(n) − nᵀw. Where s ≥ 0, w is inside Z
    and s is its Euclidean distance to the boundary: every wrench within s of
    w can be balanced within the bounds, and one at s + ε in some direction
    cannot. Where s < 0, w is outside and −s is the largest violation of a
    facet inequality, a lower bound on its distance to Z. Wrench coordinates
    of mixed units (N and N·m) are taken as they are. NaN where rank Γ < d
    (Z is flat: no facet normal) or any input is not finite.

    Parameters
    ----------
    gamma : Array, shape (N, r, d)
    wrench : Array, shape (N, d) or (N, L, d)
        One wrench per instance, or L of them: the facets and their support
        are then found once for all L.
    lower, upper : Array, shape (N, r)
        Finite bounds.
    normals : Array, optional
        :func:`facet_normals` of ``gamma``, when the caller has them already.

    Returns
    -------
    Array, shape (N,) or (N, L)
    """
    normals = facet_normals(gamma) if normals is None else normals
    both = np.concatenate([normals, -normals], axis=1)
    wrenches = wrench if wrench.ndim == 3 else wrench[:, None, :]
    margins = support(gamma, lower, upper, both)[:, None, :] - np.einsum("nkd,nld->nlk", both, wrenches)
    margins = np.where(np.isnan(margins), np.inf, margins)
    result = margins.min(axis=2)
    result[~np.isfinite(result)] = np.nan
    return result if wrench.ndim == 3 else result[:, 0]


def outside_zonotope(gamma: Array, wrench: Array, lower: Array, upper: Array, *, rtol: float = 1e-9) -> npt.NDArray[np.bool_]:
    """Where a facet normal y proves that no l ≤ τ ≤ u balances w: h_Z(y) < yᵀw by more than round-off (Farkas).

    Any τ in the box gives yᵀw = τᵀ(Γy) ≤ h_Z(y), so a y that breaks the
    inequality is a proof; and since the normals contain every facet normal,
    each w outside Z is found. ``rtol`` sets the round-off allowance,
    relative to |yᵀw| + Σᵢ max(|lᵢ|, |uᵢ|)|gᵢ·y|.
    """
    return outside_compiled(gamma, wrench, lower, upper, row_sets(gamma), rtol)


def instance_outside_test(n_actuators: int, task_dim: int, most: int = MAX_NORMALS) -> Callable[..., bool] | None:
    """:func:`outside_zonotope` for one instance at a time, its row sets made once: ``outside(gamma (r, d), wrench
    (d,), lower (r,), upper (r,))``; None where d < 2 or C(r, d − 1) exceeds ``most`` (the caller decides otherwise).
    The caller passes the same kinds of arrays at every call (dtype, dimensions, layout: a prepared call's checked
    inputs and its own buffers), so the kernel is called through its entry point
    (:func:`~distributors.kernels.warmup.direct_entry`)."""
    if task_dim < 2 or normal_count(n_actuators, task_dim) > most:
        return None
    sets = np.ascontiguousarray(row_sets(np.zeros((1, n_actuators, task_dim))), dtype=np.int64)
    space, proven = np.zeros(n_actuators * task_dim + task_dim + 2 * n_actuators), np.zeros(1, dtype=np.bool_)

    entry: list = []  # the kernel's entry point for the caller's types, found at its first call

    def outside(gamma: Array, wrench: Array, lower: Array, upper: Array) -> bool:
        if not entry:
            entry.append(direct_entry(outside_instance, gamma, wrench, lower, upper, sets, 1e-9, space, proven))
        return entry[0](gamma, wrench, lower, upper, sets, 1e-9, space, proven)

    return outside


def outside_zonotope_numpy(gamma: Array, wrench: Array, lower: Array, upper: Array, *, rtol: float = 1e-9) -> npt.NDArray[np.bool_]:
    """:func:`outside_zonotope` in numpy, with the (N, K, r) intermediates: the reference of the kernel.

    Any τ in the box gives yᵀw = τᵀ(Γy) ≤ h_Z(y), so a y that breaks the
    inequality is a proof; and since the normals contain every facet normal,
    each w outside Z is found. ``rtol`` sets the round-off allowance,
    relative to |yᵀw| + Σᵢ max(|lᵢ|, |uᵢ|)|gᵢ·y|.
    """
    normals = facet_normals_numpy(gamma)
    both = np.concatenate([normals, -normals], axis=1)
    signal = np.abs(np.einsum("nrd,nkd->nkr", gamma, both))
    reach = (signal * np.maximum(np.abs(lower), np.abs(upper))[:, None, :]).sum(axis=-1)
    demand = np.einsum("nkd,nd->nk", both, wrench)
    gap = support(gamma, lower, upper, both) - demand
    proven = gap < -rtol * (np.abs(demand) + reach)
    return np.where(np.isnan(gap), False, proven).any(axis=1)


def wrench_closure(gamma: Array, *, rtol: float = 1e-9, normals: Array | None = None) -> npt.NDArray[np.bool_]:
    """Where the rows of Γ positively span R^d: tensions τ ≥ 0 can balance every wrench direction.

    The cone {Γᵀτ : τ ≥ 0} is all of R^d exactly when rank Γ = d and no
    candidate facet normal n has gᵢ·n ≤ 0 for every row (a facet of a smaller
    cone would be spanned by d − 1 independent rows, whose normal is among
    the candidates). ``rtol`` scales the round-off allowance by max|gᵢ|;
    ``normals`` are :func:`facet_normals` of ``gamma`` if the caller has them.
    """
    count, _, task_dim = gamma.shape
    normals = facet_normals(gamma) if normals is None else normals
    signal = np.einsum("nrd,nkd->nkr", gamma, normals)
    allowance = rtol * np.abs(gamma).max(axis=(1, 2))[:, None, None]
    valid = ~np.isnan(normals[..., 0])
    one_sided = ((signal <= allowance).all(axis=-1) | (signal >= -allowance).all(axis=-1)) & valid
    full_rank = np.linalg.matrix_rank(gamma) == task_dim if count else np.zeros(0, dtype=bool)
    return full_rank & ~one_sided.any(axis=1)
