"""The μ-weighted averages in the force formulation, finite at kinematic singularities.

Kumar & Gardner (1990) write the statics through Γ (eq. 7, Γᵀτ = w), and Γ is
unbounded where a chain's Jacobian is singular (a kinematic singularity, cases
A and F of Table I). The same statics, written with the contact forces f of
the chains, stay finite there::

    τ = A f          the actuated joints' torques (rows of ⁱJᵀ, eq. 1)
    P f = 0          the passive joints carry no torque
    G f = w          the chains' forces balance the load (Σᵢ fᵢ = w)

For the planar chains A and P are the rows of blockdiag(¹Jᵀ, ²Jᵀ, …) and
G = [I I …]. Where the joint map K = [A; P] is invertible, f = K⁻¹(τ, 0) and
Γᵀ = G K⁻¹[:, :r], so the two formulations are the same problem.

A primary set S (eq. 8) keeps the actuators in S and idles the others, so its
basic solution solves the square system M_S f_S = (0, 0, w) with
M_S = [A_S̄; P; G], and u_S = A f_S. Multiplying M_S by K⁻ᵀ on the right
gives [E_S̄; E_P; Γᵀ], whose determinant is ± det Γ_S, so

    det M_S = ± det Γ_S · det K.

Every μ_S = |det Γ_S| carries the same factor 1/|det K|, which cancels from
the weights of eq. (14) with ρ = μ^p. The average is therefore

    τ = Σ_S |det M_S|^p u_S / Σ_S |det M_S|^p,

which needs no Γ and is finite where det K = 0 as long as some M_S is
nonsingular. Near the singularity every term is continuous in the
configuration, so this value is the limit of the μ-weighted torques from
either side (the tests check it against Γ evaluated ever closer). The one
exception is p = 1 with some M_S singular at the point itself: that set's
term sign(det M_S) A adj(M_S) b does not vanish as det M_S → 0, so τ jumps
there, as it does at a static singularity (``info['one_sided_jump']``). The r
weights (1/cond Γ_S) have no such factor and are not available here; with
p = 2 the average is the minimum-norm τ wherever Γ is finite (Cauchy–Binet),
so this also gives the limit of ``min-norm``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from distributors.checks.residuals import equilibrium_residuals, limit_violations
from distributors.core.distribution import Distribution, Status, blank_texts
from distributors.core.errors import InvalidProblemError
from distributors.core.problem import Array
from distributors.geometry.primary_sets import adjugate, primary_sets

SET_RCOND = 1e-12
"""A system M_S whose |det| is at most this times Hadamard's bound (the product of its row norms) counts as singular."""


def _as_batch(value: ArrayLike, name: str, ndim: int) -> Array:
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == ndim - 1:
        array = array[None]
    if array.ndim != ndim:
        raise InvalidProblemError(f"{name} must have {ndim - 1} or {ndim} dimensions (a batch first); got shape {array.shape}")
    return array


def _checked(
    torque_map: ArrayLike, passive_map: ArrayLike | None, grasp_map: ArrayLike, wrench: ArrayLike
) -> tuple[Array, Array, Array, Array]:
    actuated = _as_batch(torque_map, "torque_map", 3)
    grasp = _as_batch(grasp_map, "grasp_map", 3)
    count, n_actuators, n_forces = actuated.shape
    passive = np.zeros((count, 0, n_forces)) if passive_map is None else _as_batch(passive_map, "passive_map", 3)
    load = _as_batch(wrench, "wrench", 2)
    task_dim = grasp.shape[1]
    shapes = f"torque_map {actuated.shape}, passive_map {passive.shape}, grasp_map {grasp.shape}, wrench {load.shape}"
    if passive.shape[2] != n_forces or grasp.shape[2] != n_forces or load.shape[1] != task_dim:
        raise InvalidProblemError(f"the maps must share the force dimension m and the wrench must have d entries; got {shapes}")
    if n_actuators + passive.shape[1] != n_forces:
        raise InvalidProblemError(f"the actuated and passive rows must number m (one per joint); got {shapes}")
    if not 1 <= task_dim <= n_actuators:
        raise InvalidProblemError(f"need 1 <= d <= r; got {shapes}")
    batch = {actuated.shape[0], passive.shape[0], grasp.shape[0], load.shape[0]} - {1}
    if len(batch) > 1:
        raise InvalidProblemError(f"the batch sizes do not broadcast; got {shapes}")
    size = max(batch, default=1)
    return tuple(np.broadcast_to(a, (size,) + a.shape[1:]) for a in (actuated, passive, grasp, load))


def set_systems(torque_map: Array, passive_map: Array, grasp_map: Array) -> Array:
    """M_S = [A_S̄; P; G] for every primary set S, shape (N, C, m, m), in the order of :func:`primary_sets`."""
    count, n_actuators, n_forces = torque_map.shape
    task_dim = grasp_map.shape[1]
    sets = primary_sets(n_actuators, task_dim)
    idle = np.array([[i for i in range(n_actuators) if i not in row] for row in sets], dtype=np.intp).reshape(len(sets), -1)
    fixed = np.concatenate([passive_map, grasp_map], axis=1)  # (N, p + d, m)
    systems = np.empty((count, len(sets), n_forces, n_forces))
    systems[:, :, : idle.shape[1]] = torque_map[:, idle]
    systems[:, :, idle.shape[1] :] = fixed[:, None]
    return systems


def _averaged_forces(actuated: Array, passive: Array, grasp: Array, load: Array, power: float) -> tuple[Array, Array, Array, Array]:
    """Σ_S ρ_S f_S / Σ_S ρ_S (NaN where every M_S is singular), the normalised ρ_S, det M_S and the one-sided jump bound."""
    count, _, n_forces = actuated.shape
    finite = np.isfinite(actuated).all(axis=(1, 2)) & np.isfinite(passive).all(axis=(1, 2)) & np.isfinite(grasp).all(axis=(1, 2))
    systems = set_systems(*(np.where(finite[:, None, None], a, 0.0) for a in (actuated, passive, grasp)))
    determinant = np.linalg.det(systems)  # (N, C)
    hadamard = np.prod(np.linalg.norm(systems, axis=3), axis=2)
    usable = np.abs(determinant) > SET_RCOND * hadamard
    right = np.zeros((count, n_forces))
    right[:, n_forces - load.shape[1] :] = load
    numerators = np.einsum("ncij,nj->nci", adjugate(systems), right)  # adj(M_S) b = det M_S · f_S
    # ρ_S f_S = |det|^p · adj(M_S) b / det = sign(det) |det|^(p−1) adj(M_S) b: no division by det M_S.
    factor = np.where(usable, np.sign(determinant) * np.abs(determinant) ** (power - 1.0), 0.0)
    weights = np.where(usable, np.abs(determinant) ** power, 0.0)
    total = np.where(finite, weights.sum(axis=1), 0.0)
    # With p = 1 a set whose M_S is singular here contributes sign(det) A adj(M_S) b on either side and nothing at
    # the point (as eq. 14 does at a static singularity): τ jumps there by up to twice this.
    skipped = np.abs(np.einsum("nrm,ncm->ncr", actuated, numerators)).max(axis=2)
    skipped_size = np.where(usable, 0.0, skipped).sum(axis=1) if power == 1.0 else np.zeros(count)
    with np.errstate(invalid="ignore", divide="ignore"):
        forces = np.where(total[:, None] > 0, (factor[..., None] * numerators).sum(axis=1) / total[:, None], np.nan)
        normalised = weights / total[:, None]
        jump = np.where(total > 0, skipped_size / total, np.nan)
    return forces, normalised, determinant, jump


def force_form_average(
    torque_map: ArrayLike,
    passive_map: ArrayLike | None,
    grasp_map: ArrayLike,
    wrench: ArrayLike,
    *,
    power: float = 1.0,
    lower: ArrayLike | None = None,
    upper: ArrayLike | None = None,
) -> Distribution:
    """Eq. (14) with ρ_S = μ_S^p, evaluated in the force formulation (finite at kinematic singularities).

    Parameters
    ----------
    torque_map : array_like, shape (N, r, m) or (r, m)
        A: the actuated joints' torques τ = A f.
    passive_map : array_like, shape (N, p, m), or None
        P: the passive joints' torques, which must vanish (None: no passive joint).
    grasp_map : array_like, shape (N, d, m) or (d, m)
        G: the wrench the chains' forces exert on the object, G f = w.
    wrench : array_like, shape (N, d) or (d,)
    power : float
        p ≥ 1: 1 for ``mu`` (and ``mu-adjugate``), 2 for ``mu2`` and ``min-norm``.
    lower, upper : array_like, optional
        Limits, used only to report :attr:`Distribution.limit_violation`.

    Returns
    -------
    Distribution
        ``torques`` (N, r); ``status`` OK, SINGULAR where every M_S is
        singular, INVALID where an entry is not finite. ``residual`` is
        ‖G f − w‖∞ + ‖P f‖∞ for the averaged forces f, recomputed here;
        ``info['forces']`` (N, m) holds f and ``info['weights']`` (N, C) the
        normalised weights, ``info['one_sided_jump']`` (N,) a bound on how far
        the one-sided limits may lie from τ: 0 unless p = 1 and some M_S is
        singular at the point (then τ jumps there, and τ is the value with
        that set left out, as eq. 14 leaves it out at a static singularity).
    """
    if not np.isfinite(power) or power < 1:
        raise InvalidProblemError(f"power must be a finite number >= 1; got {power!r}")
    actuated, passive, grasp, load = _checked(torque_map, passive_map, grasp_map, wrench)
    count, n_actuators, n_forces = actuated.shape
    finite = np.isfinite(actuated).all(axis=(1, 2)) & np.isfinite(passive).all(axis=(1, 2))
    finite &= np.isfinite(grasp).all(axis=(1, 2)) & np.isfinite(load).all(axis=1)
    forces, weights, determinant, jump = _averaged_forces(actuated, passive, grasp, np.where(finite[:, None], load, 0.0), power)
    solved = finite & np.isfinite(forces).all(axis=1)
    forces[~solved] = np.nan
    torques = np.einsum("nrm,nm->nr", actuated, forces)
    residual, relative = equilibrium_residuals(np.swapaxes(grasp, 1, 2), load, forces)
    passive_residual = np.abs(np.einsum("npm,nm->np", passive, forces)).max(axis=1, initial=0.0)
    status = np.where(solved, Status.OK, np.where(finite, Status.SINGULAR, Status.INVALID)).astype(np.int8)
    messages = blank_texts(count)
    messages[finite & ~solved] = "every primary set's force system M_S is singular"
    messages[~finite] = "non-finite entry in the force formulation"
    bounds = [
        None if bound is None else np.broadcast_to(np.asarray(bound, float), (count, n_actuators)) for bound in (lower, upper)
    ]
    return Distribution(
        torques=torques,
        status=status,
        residual=residual + passive_residual,
        relative_residual=relative,
        limit_violation=np.where(solved, limit_violations(torques, *bounds), np.nan),
        messages=messages,
        info={"forces": forces, "weights": weights, "set_determinants": determinant, "one_sided_jump": jump},
    )
