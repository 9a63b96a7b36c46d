"""The friction cones of a spatial mechanism's point and soft-finger contacts, from its chains' statics.

The cones take the force part of each chain's wrench on the object (:mod:`benchmarks.mechanisms.urdf.statics`), and for
a soft finger its moment about the normal at the contact; the mechanism's friction margin and squeeze tighten them.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms.base import as_points
from benchmarks.mechanisms.cable_platform import rotations
from benchmarks.mechanisms.urdf.statics import chain_force_maps, structural_force_maps
from distributors.core.types import Array
from distributors.geometry.cones import FrictionCones, Torsion


def contact_cones(mechanism, kinematics, points: npt.ArrayLike, wrench: npt.ArrayLike | None = None) -> FrictionCones | None:
    """The contacts' cones at each point: f_k = A_k τ + b_k, the force part of the chain's wrench W_i, and for soft
    fingers m_k = T_k τ + t_k, its moment about the normal at the contact; None without point or soft contacts.

    W_i is the wrench chain i exerts on the object (ⁱJᵀ W_i = τ̄_i − g_i, τ̄_i the chain's actuated torques and
    zeros at its passive joints, g_i its gravity torques): a force at the contact, and for a soft finger a moment
    about the normal, the object's inward normal (world axes) or, for a leg, the ground's. W_i = ⁱJ⁺ᵀ (τ̄_i − g_i) for
    square chains (ⁱJ⁺ = ⁱJ⁻¹) and wider ones. Where a chain's structure carries a share (:attr:`cones_depend_on_load`),
    W_i adds Z_i λ_i with λ the least-norm structural wrenches that balance the task ``wrench`` w (N, 6) or (6,),
    which must then be given: no stiffness decides between the statically indeterminate shares, so the least-norm
    one is taken, and a cone it leaves may still be kept by another (a conservative check). The mechanism's
    :attr:`friction_margin` and :attr:`squeeze` tighten every cone: μ (1 − margin), and f_n ≥ the squeeze.
    """
    contacts = [number for number, chain in enumerate(mechanism.chains) if chain.contact != "rigid"]
    actuated = [len(chain.actuated) for chain in mechanism.chains]
    if not contacts:
        return None
    poses = as_points(points, 6)
    count = len(poses)
    if mechanism.cones_depend_on_load:
        if wrench is None:
            why = "a chain's structure carries a share"
            raise ValueError(f"{mechanism.name}: the contact forces depend on the load here ({why}): pass the task wrench")
        full = np.broadcast_to(np.asarray(wrench, dtype=np.float64), (count, 6))
        maps, forces = structural_force_maps(kinematics, mechanism.chain_widths, actuated, full)
    else:
        maps, forces = chain_force_maps(kinematics, mechanism.chain_widths, actuated, mechanism.n_actuators)
    rotation = rotations(np.nan_to_num(poses[:, 3:]))
    normals = np.zeros((count, len(contacts), 3))
    levers = np.zeros((count, len(contacts), 3))  # the contact point from the reference point, world axes
    for slot, number in enumerate(contacts):
        chain = mechanism.chains[number]
        normals[:, slot] = chain.normal if chain.mount == "object" else np.einsum("nij,j->ni", rotation, chain.normal)
        if chain.mount == "object":
            levers[:, slot] = chain.contact_point - poses[:, :3]
        else:
            levers[:, slot] = np.einsum("nij,j->ni", rotation, chain.contact_point)
    friction = [mechanism.chains[number].friction * (1.0 - mechanism.friction_margin) for number in contacts]
    least = [max(mechanism.chains[number].min_normal, mechanism.squeeze) for number in contacts]
    torsion = _torsion(mechanism, maps[:, contacts], None if forces is None else forces[:, contacts], normals, levers, contacts)
    offsets = None if forces is None else forces[:, contacts, :3]
    return FrictionCones(maps[:, contacts, :3], normals, friction, least, offsets, torsion)


def _torsion(mechanism, maps: Array, forces: Array | None, normals: Array, levers: Array, contacts: list[int]) -> Torsion | None:
    """The soft fingers' moments about their normals at the contact: n · (M − p × f), from the wrenches' maps."""
    gammas = np.array(
        [mechanism.chains[number].torsion if mechanism.chains[number].contact == "soft" else 0.0 for number in contacts]
    )
    if not (gammas > 0).any():
        return None
    moment_maps = maps[:, :, 3:] - np.cross(levers[:, :, :, None], maps[:, :, :3], axis=2)
    torsion_maps = np.einsum("nki,nkir->nkr", normals, moment_maps)
    offsets = None
    if forces is not None:
        offsets = np.einsum("nki,nki->nk", normals, forces[:, :, 3:] - np.cross(levers, forces[:, :, :3]))
    return Torsion(torsion_maps, gammas, offsets)
