"""Statics of chains of any length on one object: Γ generalised beyond square chains, and the chains' own weight.

A chain i has n_i joints (its actuated ones, its URDF's passive ones, and for a point contact three passive
rotations at the contact), whose rates move the object by ⁱJ (6 × n_i, :mod:`benchmarks.mechanisms.urdf.chains`).
The joint torques balance the wrench W_i the chain exerts on the object and the chain's own weight:

    τ̄_i = g_i(q) + ⁱJᵀ W_i                                                    (statics of chain i)

with τ̄_i the chain's actuated torques and zeros at its passive joints, and g_i the gravity torques of its links
(:meth:`SpatialChain.gravity_torques`). With u_i = τ̄_i − g_i and the SVD ⁱJ = U S Vᵀ of rank ρ_i:

- u_i must lie in the range of ⁱJᵀ: N_iᵀ u_i = 0, N_i (n_i × (n_i − ρ_i)) the self-motions (a 7-joint arm on a rigid
  grasp, a 4-joint finger on a point contact: one each), which no object wrench can hold still;
- then W_i = ⁱJ⁺ᵀ u_i + Z_i λ_i, where Z_i (6 × (6 − ρ_i)) spans the wrenches the chain's structure carries without
  any joint torque (a 2-joint leg's lateral foot force: one), λ_i free.

Σ W_i = w holds for some λ exactly when Qᵀ Σ ⁱJ⁺ᵀ u_i = Qᵀ w, Q (6 × m) an orthonormal basis of the wrenches no
structure carries (the complement of the range of Z = [Z_1 … Z_k]; Q = I when every chain has rank 6). So

    Γᵀ τ = ŵ,   Γ = [ rows of ⁱJ⁺ Q | rows of N_1 | … | rows of N_k ]  (the actuated rows of each chain),
    ŵ = (Qᵀ w + Qᵀ Σ ⁱJ⁺ᵀ g_i,  N_1ᵀ g_1, …, N_kᵀ g_k),

an r × d system with d = m + Σ (n_i − ρ_i): the task coordinates of eq. (4) are the object's m free twists and the
chains' self-motion rates, whose conjugate forces are zero. For square chains (n_i = ρ_i = 6) this is Γ of eq. (4)
itself, with ⁱJ⁺ = ⁱJ⁻¹, and ŵ = w + Σ ⁱJ⁻ᵀ g_i. Every distributor then works unchanged: its basic solutions leave
r − d actuators at zero torque, and μ_S, r_S are taken of the square d × d system Γ_S. μ_S and the solutions do not
depend on the bases chosen (a change of basis multiplies every det Γ_S alike); r_S is that of orthonormal N_i and Q.

The wrench W_i of a point contact is a pure force there: its force part is the contact force, an affine function of
τ (the chain's weight gives the offset), which the friction cones take (:class:`distributors.geometry.cones.FrictionCones`).
Where structure carries a share (Z non-empty), the contact forces are not fixed by τ: :func:`structural_force_maps`
takes the least-norm share that balances the load, so those cones depend on the load.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from distributors.core.types import Array

RANK_RCOND = 1e-10
"""A chain's singular value counts (toward its rank) above this times its largest: the same threshold as
:data:`benchmarks.mechanisms.base.KINEMATIC_RCOND`."""


@dataclass(frozen=True)
class ChainStatics:
    """One point's generalised Γ and what goes with it.

    Attributes
    ----------
    gamma : Array, shape (r, d)
    wrench_map : Array, shape (d, 6)
        L of ŵ = L w + c: Qᵀ stacked over zeros.
    wrench_offset : Array, shape (d,)
        c: what the chains' weight adds.
    inverse_transposes : list of Array, shape (6, n_i)
        ⁱJ⁺ᵀ per chain: W_i = ⁱJ⁺ᵀ u_i (plus a structural share where there is one).
    structural : bool
        Some chain's structure carries wrenches (Z non-empty): τ does not fix the chains' wrenches.
    """

    gamma: Array
    wrench_map: Array
    wrench_offset: Array
    inverse_transposes: list[Array]
    structural: bool


def expected_rank(joints: int) -> int:
    """The rank ⁱJ (6 × n) has away from singularities: min(6, n)."""
    return min(6, joints)


def chain_statics(
    jacobians: Sequence[Array], gravity: Sequence[Array], actuated: Sequence[int], *, square_path: bool = True
) -> ChainStatics:
    """Γ, L and c at one point (see the module docstring).

    Parameters
    ----------
    jacobians : sequence of Array, shape (6, n_i)
        ⁱJ per chain, actuated columns first.
    gravity : sequence of Array, shape (n_i,)
        g_i per chain (zeros for weightless chains and at a point contact's rotations).
    actuated : sequence of int
        The number of actuated joints of each chain (its first columns).
    square_path : bool
        Chains of rank 6 with 6 joints use ⁱJ⁻¹ by LU rather than the pseudo-inverse (the same matrix, rounded once).
    """
    inverses, nulls, structure = [], [], []
    for jacobian in jacobians:
        joints = jacobian.shape[1]
        rank = expected_rank(joints)
        if square_path and joints == 6:
            inverses.append(np.linalg.inv(jacobian))
            nulls.append(np.zeros((6, 0)))
            continue
        u, sigma, vt = np.linalg.svd(jacobian)
        inverses.append((vt[:rank].T / sigma[:rank]) @ u[:, :rank].T)
        nulls.append(vt[rank:].T)
        if rank < 6:
            structure.append(u[:, rank:])
    if structure:
        stacked = np.hstack(structure)
        u, sigma, _ = np.linalg.svd(stacked)
        carried = int((sigma > RANK_RCOND * max(sigma[0], 1e-300)).sum())
        free = u[:, carried:]
    else:
        free = np.eye(6)
    m = free.shape[1]
    extra = [null.shape[1] for null in nulls]
    d = m + sum(extra)
    blocks, offset = [], np.zeros(d)
    offset[:m] = free.T @ sum(inverse.T @ weight for inverse, weight in zip(inverses, gravity))
    start = m
    for inverse, null, weight, count in zip(inverses, nulls, gravity, actuated):
        block = np.zeros((count, d))
        block[:, :m] = inverse[:count] @ free
        block[:, start : start + null.shape[1]] = null[:count]
        offset[start : start + null.shape[1]] = null.T @ weight
        start += null.shape[1]
        blocks.append(block)
    wrench_map = np.zeros((d, 6))
    wrench_map[:m] = free.T
    return ChainStatics(np.vstack(blocks), wrench_map, offset, [inverse.T for inverse in inverses], bool(structure))


def task_dimension(joints: Sequence[int]) -> int | None:
    """d of the generalised Γ for chains of ``joints`` (n_i) joints, or None where structure makes it depend on the
    configuration (some chain of fewer than 6 joints: m follows from the rank of Z at each point)."""
    if any(count < 6 for count in joints):
        return None
    return 6 + sum(count - 6 for count in joints)


def chain_force_maps(kinematics, widths: Sequence[int], actuated: Sequence[int], n_actuators: int) -> tuple[Array, Array | None]:
    """A (N, n_chains, 6, r) and b (N, n_chains, 6) of every chain's wrench W_i = ⁱJ⁺ᵀ (τ̄_i − g_i) (force, moment about
    the reference point), where τ fixes it
    (every chain of 6 columns or more); b is None for weightless chains. ``kinematics`` is a
    :class:`benchmarks.mechanisms.base.Kinematics` (its ``chain_jacobians``, ``joint_gravity`` and ``valid``)."""
    count = len(kinematics.chain_jacobians)
    columns = np.cumsum((0, *widths))
    starts = np.cumsum((0, *actuated))
    maps = np.zeros((count, len(widths), 6, n_actuators))
    forces = np.zeros((count, len(widths), 6)) if kinematics.joint_gravity is not None else None
    with np.errstate(invalid="ignore"):
        for number, width in enumerate(widths):
            jacobians = kinematics.chain_jacobians[:, number, :, :width]
            inverse = np.full((count, width, 6), np.nan)
            if width == 6:
                usable = np.isfinite(jacobians).all(axis=(1, 2)) & (np.abs(np.linalg.det(np.nan_to_num(jacobians))) > 0)
                inverse[usable] = np.linalg.inv(jacobians[usable])
            else:
                usable = np.isfinite(jacobians).all(axis=(1, 2)) & kinematics.valid
                inverse[usable] = np.linalg.pinv(jacobians[usable])
            transposed = np.swapaxes(inverse, 1, 2)  # ⁱJ⁺ᵀ (count, 6, width)
            maps[:, number, :, starts[number] : starts[number + 1]] = transposed[:, :, : actuated[number]]
            if forces is not None:
                weight = kinematics.joint_gravity[:, columns[number] : columns[number + 1]]
                forces[:, number] = -np.einsum("nij,nj->ni", transposed, weight)
    return maps, forces


def structural_force_maps(kinematics, widths: Sequence[int], actuated: Sequence[int], wrench: Array) -> tuple[Array, Array]:
    """A and b of every chain's wrench (N, n_chains, 6, r), (N, n_chains, 6) where structure carries a share, at the task
    ``wrench`` (N, 6).

    W_i = ⁱJ⁺ᵀ u_i + Z_i λ_i with u = S τ − g and λ = Z⁺ (w̄ − Σ ⁱJ⁺ᵀ u_j), w̄ the task wrench with the legs' own weight:
    the least-norm structural wrenches that balance the load (no stiffness model decides between the statically
    indeterminate shares), affine in τ.
    """
    count, n_actuators = len(wrench), int(sum(actuated))
    columns = np.cumsum((0, *widths))
    starts = np.cumsum((0, *actuated))
    maps = np.full((count, len(widths), 6, n_actuators), np.nan)
    forces = np.full((count, len(widths), 6), np.nan)
    carried = np.zeros((count, 6)) if kinematics.carried_weight is None else kinematics.carried_weight
    select = [np.zeros((width, n_actuators)) for width in widths]  # S_i: τ into chain i's joint torques
    for number, own in enumerate(actuated):
        select[number][np.arange(own), starts[number] + np.arange(own)] = 1.0
    for index in np.flatnonzero(kinematics.valid):
        inverses, structure = [], []
        for number, width in enumerate(widths):
            u, sigma, vt = np.linalg.svd(kinematics.chain_jacobians[index, number, :, :width])
            rank = expected_rank(width)
            inverses.append(((vt[:rank].T / sigma[:rank]) @ u[:, :rank].T).T)  # ⁱJ⁺ᵀ (6, width)
            structure.append(u[:, rank:])
        shares = np.linalg.pinv(np.hstack(structure))  # Z⁺: the least-norm structural wrenches
        gravity = [np.zeros(width) for width in widths]
        if kinematics.joint_gravity is not None:
            gravity = [kinematics.joint_gravity[index, columns[k] : columns[k + 1]] for k in range(len(widths))]
        transmitted = sum(inverse @ chosen for inverse, chosen in zip(inverses, select))  # Σ ⁱJ⁺ᵀ S_j (6, r)
        held = wrench[index] + carried[index] + sum(inverse @ weight for inverse, weight in zip(inverses, gravity))
        lam_map, lam_offset = -shares @ transmitted, shares @ held  # λ = lam_map τ + lam_offset
        first = 0
        for number, (inverse, part) in enumerate(zip(inverses, structure)):
            rows = slice(first, first + part.shape[1])
            first += part.shape[1]
            linear = inverse @ select[number] + part @ lam_map[rows]
            offset = -inverse @ gravity[number] + part @ lam_offset[rows]
            maps[index, number], forces[index, number] = linear, offset
    return maps, forces
