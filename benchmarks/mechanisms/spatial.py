"""Spatial hybrid mechanisms: several URDF chains on one object, d = 6 (see :mod:`benchmarks.mechanisms.urdf.chains`).

``mechanism.gamma(poses)`` solves each chain's inverse kinematics (in closed
form for an abduction then a planar 2R, :mod:`benchmarks.mechanisms.urdf.ik`;
otherwise damped Newton on Pinocchio's Jacobians; within the URDF's joint
limits; along a path each point starts from the last, so the branch follows
by continuity) and
stacks the actuated rows of (ⁱJ)⁻¹ into Γ (eqs. 1–4). ``gamma_at(angles)``
takes the actuated joint angles (N, r) instead and finds the object's pose
that they put the contacts at (a least-squares fit of the contact points;
angles that do not close the chains are unreachable).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms.base import KINEMATIC_RCOND, Kinematics, Mechanism, as_points
from benchmarks.mechanisms.cable_platform import checked_inertia, checked_point, rotations
from benchmarks.mechanisms.urdf.chains import PASSIVE_ROTATIONS, SpatialChain, moved_twists, tangent_axes
from benchmarks.mechanisms.urdf.contacts import contact_cones
from benchmarks.mechanisms.urdf.ik import AbductionPlanarIK, solve_closed_form, solve_newton
from benchmarks.mechanisms.urdf.statics import (
    ChainStatics,
    chain_statics,
    expected_rank,
    task_dimension,
)
from benchmarks.robots import ROBOTS, robot_file
from distributors.core.problem import Array
from distributors.geometry.cones import FrictionCones
from distributors.geometry.primary_sets import adjugate_by_svd

CLOSURE_TOLERANCE = 1e-8
"""gamma_at: joint angles close the chains when the fitted pose puts every contact within this (m) of its tip."""

GRAVITY = np.array([0.0, 0.0, -9.81])


def fit_pose(body: Array, world: Array) -> tuple[Array, Array, float]:
    """R, p minimising Σ‖R bᵢ + p − wᵢ‖² (Kabsch), and the largest residual."""
    body_mean, world_mean = body.mean(axis=0), world.mean(axis=0)
    u, _, vt = np.linalg.svd((world - world_mean).T @ (body - body_mean))
    sign = np.sign(np.linalg.det(u @ vt)) or 1.0
    rotation = u @ np.diag([1.0, 1.0, sign]) @ vt
    position = world_mean - rotation @ body_mean
    return rotation, position, float(np.abs(body @ rotation.T + position - world).max())


def _euler(rotation: Array) -> Array:
    """(roll, pitch, yaw) with R = Rx(roll)·Ry(pitch)·Rz(yaw)."""
    pitch = np.arcsin(np.clip(rotation[0, 2], -1.0, 1.0))
    roll = np.arctan2(-rotation[1, 2], rotation[2, 2])
    yaw = np.arctan2(-rotation[0, 1], rotation[0, 0])
    return np.array([roll, pitch, yaw])


class SpatialMechanism(Mechanism):
    """Chains from URDF models holding one object (or carrying one body), d = 6.

    Parameters
    ----------
    chains : sequence of SpatialChain
    name : str
    mass : float
        The object's (or body's) mass, for :meth:`weight_wrench` (0: none modelled).
    centre_of_mass : (float, float, float)
        In the object frame.
    reference : str
        What the reference point of twists and wrenches is, in words (the cube's centre, the body origin).
    inertia : array_like, shape (3, 3), optional
        The object's inertia about its centre of mass, object axes (kg·m²), for dynamic loads (default zero).
    friction_margin : float
        A safety margin on every contact's friction, 0 ≤ margin < 1: the cones use μ (1 − margin) (default 0).
    squeeze : float
        A least normal force (N) at every contact, on top of each chain's ``min_normal``: the grasp's required
        internal (squeeze) force (default 0).
    chain_weight : bool
        Include the chains' own weight (default True): each chain's gravity torques g(q) from its URDF's inertias,
        world gravity (0, 0, −9.81) carried through its mounting (for legs, through the body's pose), and for chains
        riding on the object, their links' weight carried by their contacts. False: weightless chains.
    """

    task_dim = 6

    def __init__(
        self,
        chains: Sequence[SpatialChain],
        *,
        name: str = "spatial",
        mass: float = 0.0,
        centre_of_mass: Sequence[float] = (0.0, 0.0, 0.0),
        reference: str = "the object frame's origin",
        chain_weight: bool = True,
        inertia: Sequence[Sequence[float]] | None = None,
        friction_margin: float = 0.0,
        squeeze: float = 0.0,
    ) -> None:
        chains = tuple(chains)
        if not (isinstance(friction_margin, int | float) and 0 <= friction_margin < 1):
            raise ValueError(f"friction_margin must be a number in [0, 1); got {friction_margin!r}")
        if not (isinstance(squeeze, int | float) and np.isfinite(squeeze) and squeeze >= 0):
            raise ValueError(f"squeeze must be a force >= 0 (N); got {squeeze!r}")
        self.friction_margin, self.squeeze = float(friction_margin), float(squeeze)
        self.inertia = checked_inertia(inertia, 3)
        if not isinstance(chain_weight, bool | np.bool_):
            raise ValueError(f"chain_weight must be true or false; got {chain_weight!r}")
        self.chain_weight = bool(chain_weight)
        if not chains:
            raise ValueError("a spatial mechanism needs at least one chain")
        if not all(isinstance(chain, SpatialChain) for chain in chains):
            raise ValueError("chains must be SpatialChain records")
        if not (np.isfinite(mass) and mass >= 0):
            raise ValueError(f"mass must be a number >= 0; got {mass!r}")
        self.chains = chains
        self.name = name
        self.mass = float(mass)
        self.centre_of_mass = checked_point(centre_of_mass, "centre_of_mass")
        self.reference = reference
        self.n_actuators = sum(len(chain.actuated) for chain in chains)
        self.n_joints = sum(len(chain.joints) for chain in chains)

    @property
    def actuator_labels(self) -> list[str]:
        return [f"{chain.name}.{joint}" for chain in self.chains for joint in chain.actuated]

    @property
    def chain_of_actuator(self) -> tuple[int, ...]:
        return tuple(i for i, chain in enumerate(self.chains) for _ in chain.actuated)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return ("x", "y", "z", "roll", "pitch", "yaw")

    def describe(self) -> str:
        parts = [
            f"{chain.name}: {_file_name(chain.urdf)} to {chain.tip_frame} ({chain.contact}, {chain.mount})" for chain in self.chains
        ]
        weight = "with the chains' own weight" if self.chain_weight else "weightless chains"
        task = "6" if self.square_chains else "6, generalised: " + "/".join(str(width) for width in self.chain_widths) + " columns"
        return f"{self.name} (d = {task}, r = {self.n_actuators}, {weight}, reference: {self.reference}): " + "; ".join(parts)

    # --- kinematics -------------------------------------------------------------------------------

    @staticmethod
    def _root_placement(chain: SpatialChain, rotation: Array, position: Array) -> tuple[Array, Array]:
        """Where the chain's URDF root is in the world (rotation, position), the object at (``rotation``, ``position``):
        fixed at ``base`` for an arm, carried at ``base`` in the object's frame for a leg."""
        if chain.mount == "ground":
            return chain.base[:3, :3], chain.base[:3, 3]
        return rotation @ chain.base[:3, :3], position + rotation @ chain.base[:3, 3]

    def _target_in_root(self, chain: SpatialChain, rotation: Array, position: Array) -> tuple[Array, Array | None]:
        """Where the chain's tip must be, in its root frame: a position, and for rigid contacts a rotation."""
        root_rotation, root_position = self._root_placement(chain, rotation, position)
        if chain.mount == "ground":
            world_point = position + rotation @ chain.contact_point
            world_rotation = rotation @ chain.contact_rotation
        else:
            world_point, world_rotation = chain.contact_point, None
        point = root_rotation.T @ (world_point - root_position)
        tip_rotation = None if chain.contact != "rigid" or world_rotation is None else root_rotation.T @ world_rotation
        return point, tip_rotation

    def _solve_chain(self, chain: SpatialChain, point: Array, rotation: Array | None, start: Array) -> Array | None:
        """The closed form where the chain has one (:mod:`benchmarks.mechanisms.urdf.ik`, the branch nearest
        ``start``), else damped Newton from ``start``, to put the tip at ``point`` (and ``rotation``); None if neither
        reaches it within the joint limits."""
        closed = self._closed_forms.get(id(chain))
        if closed is not None:
            return solve_closed_form(chain, closed, point, start)
        return solve_newton(chain, point, rotation, start)

    @functools.cached_property
    def _closed_forms(self) -> dict[int, AbductionPlanarIK | None]:
        return {id(chain): AbductionPlanarIK.of(chain) for chain in self.chains}

    def inverse_kinematics(self, points: npt.ArrayLike, *, ordered: bool = False) -> tuple[Array, npt.NDArray[np.bool_]]:
        """Joint positions (N, Σ joints: each chain's actuated, then passive) at object poses (N, 6), NaN where some chain
        cannot reach; and the reachable mask. ``ordered`` is the Mechanism interface's: every point starts from the last
        one solved, on a path and across a grid alike (in the order given), so the branch follows.
        """
        poses = as_points(points, 6)
        rotation = rotations(poses[:, 3:])
        angles = np.full((len(poses), self.n_joints), np.nan)
        reachable = np.isfinite(poses).all(axis=1)
        offsets = np.cumsum([0] + [len(chain.joints) for chain in self.chains])
        starts = [chain.rest_angles for chain in self.chains]
        for index in range(len(poses)):
            if not reachable[index]:
                continue
            solved = []
            for number, chain in enumerate(self.chains):
                target, target_rotation = self._target_in_root(chain, rotation[index], poses[index, :3])
                found = self._solve_chain(chain, target, target_rotation, starts[number])
                if found is None and not np.array_equal(starts[number], chain.rest_angles):
                    found = self._solve_chain(chain, target, target_rotation, chain.rest_angles)
                solved.append(found)
            if any(found is None for found in solved):
                reachable[index] = False
                continue
            for number, found in enumerate(solved):
                angles[index, offsets[number] : offsets[number + 1]] = found
                starts[number] = found
        return angles, reachable

    def chain_jacobian(self, chain: SpatialChain, angles: Array, rotation: Array, position: Array) -> Array:
        """ⁱJ (6 × 6): columns the object's twist (at the reference point, world axes) per unit rate of each joint."""
        tip, _, jacobian = chain.tip_in_root(angles)
        root_rotation, root_position = self._root_placement(chain, rotation, position)
        tip_world = root_position + root_rotation @ tip
        world = np.vstack([root_rotation @ jacobian[:3], root_rotation @ jacobian[3:]])
        actuated = moved_twists(world, tip_world, position)
        if chain.mount == "object":  # the body moves relative to the fixed foot: the negative screw
            actuated = -actuated
        if chain.contact == "rigid":
            return actuated
        axes = np.eye(3)
        if chain.contact == "soft":  # free about the two tangents only: it holds the turn about the normal
            axes = np.column_stack(tangent_axes(self.contact_normal(chain, rotation)))
        passive = moved_twists(np.vstack([np.zeros((3, axes.shape[1])), axes]), tip_world, position)
        return np.hstack([actuated, passive])

    @staticmethod
    def contact_normal(chain: SpatialChain, rotation: Array) -> Array:
        """The contact's normal in world axes: the object's inward normal turned with it, or a leg's ground normal."""
        return chain.normal if chain.mount == "object" else rotation @ chain.normal

    def poses_of(self, angles: Array) -> tuple[Array, Array]:
        """The object poses (N, 6) that joint positions (N, Σ joints) put the contacts at, and the largest closure residual."""
        offsets = np.cumsum([0] + [len(chain.joints) for chain in self.chains])
        poses, residual = np.full((len(angles), 6), np.nan), np.full(len(angles), np.inf)
        for index, row in enumerate(angles):
            if not np.isfinite(row).all():
                continue
            body, world = [], []
            for number, chain in enumerate(self.chains):
                tip, tip_rotation, _ = chain.tip_in_root(row[offsets[number] : offsets[number + 1]])
                if chain.mount == "ground":
                    tip_world = chain.base[:3, 3] + chain.base[:3, :3] @ tip
                    body.append(chain.contact_point)
                    world.append(tip_world)
                    if chain.contact == "rigid":
                        axes = chain.base[:3, :3] @ tip_rotation
                        body.extend(chain.contact_point + chain.contact_rotation[:, k] for k in range(3))
                        world.extend(tip_world + axes[:, k] for k in range(3))
                else:
                    body.append(chain.base[:3, 3] + chain.base[:3, :3] @ tip)
                    world.append(chain.contact_point)
            rotation, position, residual[index] = fit_pose(np.array(body), np.array(world))
            poses[index] = np.concatenate([position, _euler(rotation)])
        return poses, residual

    @property
    def chain_widths(self) -> tuple[int, ...]:
        """n_i, the columns of each chain's ⁱJ: its joints, and a point contact's three rotations."""
        return tuple(len(chain.joints) + PASSIVE_ROTATIONS[chain.contact] for chain in self.chains)

    @property
    def square_chains(self) -> bool:
        """Every ⁱJ is 6 × 6: Γ is eq. (4)'s, by the adjugate; otherwise :mod:`benchmarks.mechanisms.urdf.statics`."""
        return all(width == 6 for width in self.chain_widths)

    def chain_gravity(self, chain: SpatialChain, own: Array, rotation: Array, position: Array) -> tuple[Array, Array]:
        """g_i (n_i,: zeros at a point contact's rotations) of chain ``chain`` at its joint positions ``own``, the object
        at (``rotation``, ``position``); and the wrench (6,) of its moving links' weight about the reference point where
        the chain rides on the object (a leg, whose weight its foot carries), else zeros."""
        root_rotation, root_position = self._root_placement(chain, rotation, position)
        torques = chain.gravity_torques(own, root_rotation.T @ GRAVITY)
        torques = np.concatenate([torques, np.zeros(PASSIVE_ROTATIONS[chain.contact])])
        carried = np.zeros(6)
        if chain.mount == "object":
            mass, centre = chain.moving_mass(own)
            force = -mass * GRAVITY
            carried = np.concatenate([force, np.cross(root_position + root_rotation @ centre - position, force)])
        return torques, carried

    def gamma_at(self, angles: npt.ArrayLike, *, poses: Array | None = None) -> Kinematics:
        """Γ (eq. 4, or its generalisation to chains of any length) at joint positions (N, Σ joints; the actuated angles
        (N, r) when the URDFs have no passive joints).

        ``poses`` (N, 6) if known, else fitted from the contacts. With :attr:`chain_weight`, the kinematics carry the
        gravity torques g(q) and the right-hand side's offset (:meth:`Kinematics.supplied`).
        """
        angles = np.atleast_2d(np.asarray(angles, dtype=np.float64))
        if angles.shape[1] != self.n_joints:
            raise ValueError(
                f"angles must have shape (N, {self.n_joints}) (each chain's actuated, then passive joints); got {angles.shape}"
            )
        if poses is None:
            poses, residual = self.poses_of(angles)
            reachable = residual <= CLOSURE_TOLERANCE
        else:
            reachable = np.isfinite(angles).all(axis=1) & np.isfinite(poses).all(axis=1)
        count, n_chains, widths = len(angles), len(self.chains), self.chain_widths
        jacobians = np.zeros((count, n_chains, 6, max(widths)))
        jacobians[~reachable] = np.nan
        gravity = np.zeros((count, sum(widths))) if self.chain_weight else None
        carried = np.zeros((count, 6)) if self.chain_weight and any(c.mount == "object" for c in self.chains) else None
        offsets = np.cumsum([0] + [len(chain.joints) for chain in self.chains])
        columns = np.cumsum((0,) + widths)
        rotation = rotations(np.nan_to_num(poses[:, 3:]))
        for index in np.flatnonzero(reachable):
            for number, chain in enumerate(self.chains):
                own = angles[index, offsets[number] : offsets[number + 1]]
                jacobians[index, number, :, : widths[number]] = self.chain_jacobian(chain, own, rotation[index], poses[index, :3])
                if gravity is not None:
                    torques, weight = self.chain_gravity(chain, own, rotation[index], poses[index, :3])
                    gravity[index, columns[number] : columns[number + 1]] = torques
                    if carried is not None:
                        carried[index] += weight
        rcond = np.full((count, n_chains), np.nan)
        for number, width in enumerate(widths):
            sigma = np.linalg.svd(np.nan_to_num(jacobians[:, number, :, :width]), compute_uv=False)
            rank = expected_rank(width)
            with np.errstate(divide="ignore", invalid="ignore"):
                rcond[:, number] = np.where(sigma[:, 0] > 0, sigma[:, rank - 1] / sigma[:, 0], 0.0)
        rcond[~reachable] = np.nan
        singular = reachable & (np.nan_to_num(rcond, nan=0.0) <= KINEMATIC_RCOND).any(axis=1)
        if self.square_chains:
            gamma, cleared, wrench_map, wrench_offset, dets = self._square_gamma(jacobians, gravity, reachable, singular)
        else:
            gamma, wrench_map, wrench_offset, singular = self._general_gamma(jacobians, gravity, reachable, singular)
            cleared = np.where((reachable & ~singular)[:, None, None], gamma, np.nan)
            dets = np.prod(np.linalg.svd(np.nan_to_num(jacobians), compute_uv=False)[..., :6], axis=-1)
            dets[:, [number for number, width in enumerate(widths) if width < 6]] = 0.0
            dets[~reachable] = np.nan
        actuated = np.concatenate([columns[number] + np.arange(len(chain.actuated)) for number, chain in enumerate(self.chains)])
        return Kinematics(
            gamma=gamma,
            reachable=reachable,
            kinematic_singular=singular,
            angles=angles,
            chain_jacobians=jacobians,
            cleared_gamma=cleared,
            chain_rcond=rcond,
            elbow=np.zeros((count, n_chains), dtype=np.int8),
            gravity_torques=None if gravity is None else gravity[:, actuated],
            joint_gravity=gravity,
            wrench_map=wrench_map,
            wrench_offset=wrench_offset,
            carried_weight=carried,
            chain_det=dets,
        )

    def _square_gamma(self, jacobians: Array, gravity: Array | None, reachable, singular):
        """Γ of eq. (4) by the adjugate (finite cleared rows at singularities), and c = Σ ⁱJ⁻ᵀ g_i with the weight."""
        adjugates = adjugate_by_svd(np.nan_to_num(jacobians))
        dets = np.linalg.det(np.nan_to_num(jacobians))
        rows = [(number, joint) for number, chain in enumerate(self.chains) for joint in range(len(chain.actuated))]
        cleared = np.stack([adjugates[:, number, joint] for number, joint in rows], axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            gamma = np.stack([adjugates[:, number, joint] / dets[:, number, None] for number, joint in rows], axis=1)
        gamma[~(reachable & ~singular)] = np.nan
        cleared[~reachable] = np.nan
        offset = None
        if gravity is not None:
            offset = np.full((len(gamma), 6), np.nan)
            usable = reachable & ~singular
            weights = gravity.reshape(len(gamma), len(self.chains), 6)
            offset[usable] = np.linalg.solve(np.swapaxes(jacobians[usable], 2, 3), weights[usable][..., None])[..., 0].sum(
                axis=1
            )  # Σ ⁱJ⁻ᵀ g_i
        dets[~reachable] = np.nan
        return gamma, cleared, None, offset, dets

    def _general_gamma(self, jacobians: Array, gravity: Array | None, reachable, singular):
        """Γ, L and c of :func:`benchmarks.mechanisms.urdf.statics.chain_statics` at every usable point; a point
        whose structure differs from the rest (d changes) is treated as singular."""
        widths, count = self.chain_widths, len(jacobians)
        columns = np.cumsum((0,) + widths)
        actuated = [len(chain.actuated) for chain in self.chains]
        found: dict[int, ChainStatics] = {}
        for index in np.flatnonzero(reachable & ~singular):
            weights = [
                np.zeros(w) if gravity is None else gravity[index, columns[k] : columns[k + 1]] for k, w in enumerate(widths)
            ]
            found[index] = chain_statics([jacobians[index, k, :, :w] for k, w in enumerate(widths)], weights, actuated)
        sizes = [statics.gamma.shape[1] for statics in found.values()]
        task = task_dimension(widths) or (max(set(sizes), key=sizes.count) if sizes else 6)
        gamma = np.full((count, self.n_actuators, task), np.nan)
        wrench_map = np.full((count, task, 6), np.nan)
        wrench_offset = np.full((count, task), np.nan)
        singular = singular.copy()
        for index, statics in found.items():
            if statics.gamma.shape[1] != task:
                singular[index] = True
                continue
            gamma[index], wrench_map[index], wrench_offset[index] = statics.gamma, statics.wrench_map, statics.wrench_offset
        return gamma, wrench_map, wrench_offset if gravity is not None else None, singular

    def gamma(self, points: npt.ArrayLike, *, ordered: bool = False) -> Kinematics:
        """Γ at object poses (N, 6); unreachable poses are NaN and masked, never an exception."""
        poses = as_points(points, 6)
        angles, reachable = self.inverse_kinematics(poses, ordered=ordered)
        kinematics = self.gamma_at(angles, poses=np.where(reachable[:, None], poses, np.nan))
        return kinematics

    def force_maps(self, kinematics: Kinematics, index: npt.NDArray[np.intp]) -> tuple[Array, Array, Array]:
        """The statics in the chains' wrenches on the object at points ``index``: τ = A f, P f = 0, G f = w.

        f stacks each chain's wrench W_i (force, moment about the reference point); joint j of chain i carries
        ⁱJ[:, j] · W_i (virtual work), the passive joints (a point contact's rotations among them) none, and
        G = [I I …] sums the wrenches. Finite at kinematic singularities (see :mod:`distributors.methods.paper.force_form`).
        """
        if self.chain_weight or not self.square_chains:
            raise NotImplementedError(
                f"{self.name}: the force formulation at kinematic singularities is written for weightless square chains"
            )
        jacobians = kinematics.chain_jacobians[index]
        count, total = len(index), 6 * len(self.chains)
        actuated_rows, passive_rows = [], []
        for number, chain in enumerate(self.chains):
            for joint in range(6):
                row = np.zeros((count, total))
                row[:, 6 * number : 6 * number + 6] = jacobians[:, number, :, joint]
                (actuated_rows if joint < len(chain.actuated) else passive_rows).append(row)
        passive = np.stack(passive_rows, axis=1) if passive_rows else np.zeros((count, 0, total))
        grasp = np.broadcast_to(np.tile(np.eye(6), len(self.chains)), (count, 6, total))
        return np.stack(actuated_rows, axis=1), passive, grasp

    @property
    def rotational_coordinates(self) -> tuple[int, ...]:
        """roll, pitch, yaw; none where a chain's structure carries a share (Γ's columns then mix the object's twists)."""
        return () if any(width < 6 for width in self.chain_widths) else (3, 4, 5)

    @property
    def characteristic_length(self) -> float | None:
        """The grasp's (or stance's) radius (m): the farthest contact from the reference point, in the object frame for
        chains on the ground, horizontally for legs (their feet's spread about the body)."""
        spans = [
            float(np.linalg.norm(chain.contact_point if chain.mount == "ground" else chain.contact_point[:2]))
            for chain in self.chains
        ]
        return max(spans) if max(spans) > 0 else None

    @property
    def adds_to_wrench(self) -> bool:
        """Chains with weight, or not all square, change Γᵀτ's right-hand side (:meth:`Kinematics.supplied`)."""
        return self.chain_weight or not self.square_chains

    @property
    def has_contacts(self) -> bool:
        """Whether some chain meets the object (or the ground) at a point contact with friction."""
        return any(chain.contact != "rigid" for chain in self.chains)

    @property
    def _actuated_counts(self) -> list[int]:
        return [len(chain.actuated) for chain in self.chains]

    @property
    def cones_depend_on_load(self) -> bool:
        """Whether a chain's structure carries part of its contact force (fewer than 6 columns: a 2-joint leg's lateral
        force), so that the contact forces depend on the load as well as on τ (:meth:`friction_cones` needs it)."""
        return self.has_contacts and any(width < 6 for width in self.chain_widths)

    def friction_cones(
        self, kinematics: Kinematics, points: npt.ArrayLike, wrench: npt.ArrayLike | None = None
    ) -> FrictionCones | None:
        """The contacts' cones at each point (:func:`benchmarks.mechanisms.urdf.contacts.contact_cones`): f_k = A_k τ + b_k,
        for soft fingers also m_k = T_k τ + t_k; None without point or soft contacts. ``wrench`` is the task wrench,
        needed where a chain's structure carries a share (:attr:`cones_depend_on_load`)."""
        return contact_cones(self, kinematics, points, wrench)

    def chain_wrenches(self, kinematics: Kinematics, torques: Array) -> Array:
        """W_i = ⁱJ⁺ᵀ (τ̄_i − g_i) (N, n_chains, 6) of torques (N, r): each chain's wrench on the object (for a leg, the
        ground's on its foot), about the reference point in world axes; what a reader checks Σ W_i = w and the cones
        against. Chains whose structure carries a share (:attr:`cones_depend_on_load`) get only the part the torques fix;
        their contact forces are :meth:`friction_cones`' (given the load)."""
        widths, count = self.chain_widths, len(torques)
        columns = np.cumsum((0,) + widths)
        starts = np.cumsum([0] + [len(chain.actuated) for chain in self.chains])
        wrenches = np.full((count, len(self.chains), 6), np.nan)
        for number, (chain, width) in enumerate(zip(self.chains, widths)):
            jacobians = kinematics.chain_jacobians[:, number, :, :width]
            usable = np.isfinite(jacobians).all(axis=(1, 2)) & np.isfinite(torques).all(axis=1)
            joint = np.zeros((count, width))
            joint[:, : len(chain.actuated)] = torques[:, starts[number] : starts[number + 1]]
            if kinematics.joint_gravity is not None:
                joint -= kinematics.joint_gravity[:, columns[number] : columns[number + 1]]
            wrenches[usable, number] = np.einsum("nji,nj->ni", np.linalg.pinv(jacobians[usable]), joint[usable])
        return wrenches

    def sketch(self, point: Array, kinematics: Kinematics, index: int) -> list[Array]:
        """Polylines (k, 3) in the world: each chain from its root through its joints to its tip, then the polygon of
        the contact points (the grasp, or the feet's support polygon)."""
        if not kinematics.reachable[index]:
            return []
        pose = np.asarray(point, dtype=np.float64)
        rotation, position = rotations(pose[None, 3:])[0], pose[:3]
        offsets = np.cumsum([0] + [len(chain.joints) for chain in self.chains])
        lines, tips = [], []
        for number, chain in enumerate(self.chains):
            origins = chain.joint_origins(kinematics.angles[index, offsets[number] : offsets[number + 1]])
            root_rotation, root_position = self._root_placement(chain, rotation, position)
            world = root_position + origins @ root_rotation.T
            lines.append(np.vstack([root_position, world]))
            tips.append(world[-1])
        if len(tips) > 1:  # the contacts' polygon, its corners in order of angle about their centre
            tips_array = np.array(tips)
            centre = tips_array.mean(axis=0)
            order = np.argsort(np.arctan2(tips_array[:, 1] - centre[1], tips_array[:, 0] - centre[0]))
            lines.append(np.vstack([tips_array[order], tips_array[order[:1]]]))
        return lines

    def weight_wrench(self, points: npt.ArrayLike) -> Array:
        """The wrench (N, 6) the chains must supply to hold the object's weight: (−m g, −(R c) × m g) about the reference."""
        if self.mass == 0:
            return super().weight_wrench(points)
        poses = as_points(points, 6)
        lever = np.einsum("nij,j->ni", rotations(poses[:, 3:]), self.centre_of_mass)
        force = -self.mass * GRAVITY
        return np.concatenate([np.broadcast_to(force, lever.shape), np.cross(lever, force)], axis=1)


def _file_name(path: str) -> str:
    """The file name of a path."""
    return path.replace("\\", "/").rsplit("/", 1)[-1]


CHAIN_FIELDS = tuple(field.name for field in dataclasses.fields(SpatialChain))


class UrdfMechanism(SpatialMechanism):
    """A spatial mechanism described by data, as a case file gives it (``mechanism = "urdf-chains"``).

    Parameters
    ----------
    chains : sequence of mappings
        Each chain's :class:`SpatialChain` fields (``urdf``, ``base``, ``tip_frame``, ``actuated``, ``contact``,
        ``mount``, ``contact_point``, …). ``urdf`` is a file, or the name of a shipped model
        (:data:`benchmarks.robots.ROBOTS`).
    mass, centre_of_mass, reference, name, chain_weight, inertia, friction_margin, squeeze
        As :class:`SpatialMechanism` (``chain_weight = false`` in a case file leaves the chains weightless).
    """

    case_file_type = "urdf-chains"
    """What a TOML case file calls it (``mechanism = "urdf-chains"``)."""

    def __init__(
        self,
        chains: Sequence[Mapping[str, object] | SpatialChain],
        mass: float = 0.0,
        centre_of_mass: Sequence[float] = (0.0, 0.0, 0.0),
        reference: str = "the object frame's origin",
        name: str = "urdf chains",
        chain_weight: bool = True,
        inertia: Sequence[Sequence[float]] | None = None,
        friction_margin: float = 0.0,
        squeeze: float = 0.0,
    ) -> None:
        if isinstance(chains, Mapping) or not isinstance(chains, Sequence) or not chains:
            raise ValueError(f"chains must be a non-empty list of chain tables; got {chains!r}")
        records = []
        for number, chain in enumerate(chains):
            if isinstance(chain, SpatialChain):
                records.append(chain)
                continue
            if not isinstance(chain, Mapping):
                raise ValueError(f"chains[{number}] must be a table of a chain's fields; got {chain!r}")
            unknown = sorted(set(chain) - set(CHAIN_FIELDS))
            if unknown:
                raise ValueError(f"chains[{number}]: unknown fields {unknown}; a chain has {', '.join(CHAIN_FIELDS)}")
            fields = {
                key: (np.asarray(value, dtype=float) if key in ("base", "contact_rotation") else value)
                for key, value in chain.items()
            }
            if fields.get("urdf") in ROBOTS:
                fields["urdf"] = robot_file(str(fields["urdf"]))
            fields.setdefault("name", f"chain{number + 1}")
            try:
                records.append(SpatialChain(**fields))
            except TypeError as error:
                raise ValueError(f"chains[{number}]: {error}") from None
        super().__init__(
            records, name=name, mass=mass, centre_of_mass=centre_of_mass, reference=reference, chain_weight=chain_weight,
            inertia=inertia, friction_margin=friction_margin, squeeze=squeeze,
        )  # fmt: skip
