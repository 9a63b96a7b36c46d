"""The inertial wrench of a rigid object moving along a timed path: what the chains (or cables) must add to its weight.

Poses are (x, y, z, roll, pitch, yaw) with R = Rx(roll)·Ry(pitch)·Rz(yaw) (the convention of every spatial mechanism
here, and CASPR's SPATIAL_EULER_XYZ), or (x, y, φ) in the plane with R = Rz(φ). The angular velocity of
R = Rx(a) Ry(b) Rz(c), in world axes, is

    ω = ȧ x̂ + ḃ e₂ + ċ e₃,   e₂ = Rx(a) ŷ,   e₃ = Rx(a) Ry(b) ẑ,

and its derivative α = ä x̂ + b̈ e₂ + c̈ e₃ + ḃ (ȧ x̂ × e₂) + ċ ((ȧ x̂ + ḃ e₂) × e₃). With the centre of mass at
c = p + R c_b and the inertia I_w = R I_c Rᵀ about it (I_c in the body frame), Newton–Euler gives the wrench the
actuators must supply beyond the weight, about the reference point p:

    F = m a_c,   M = I_w α + ω × I_w ω + (c − p) × F,   a_c = a_p + α × r + ω × (ω × r),   r = R c_b.

Adding the weight wrench (−m g and its moment) gives m(a_c − g) and the rest, the object's full dynamic load.
"""

from __future__ import annotations

import numpy as np

from distributors.core.types import Array


def _rx(angle: Array) -> Array:
    cos, sin = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(angle), np.zeros_like(angle)
    return np.stack([one, zero, zero, zero, cos, -sin, zero, sin, cos], axis=-1).reshape(angle.shape + (3, 3))


def _ry(angle: Array) -> Array:
    cos, sin = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(angle), np.zeros_like(angle)
    return np.stack([cos, zero, sin, zero, one, zero, -sin, zero, cos], axis=-1).reshape(angle.shape + (3, 3))


def angular_motion(angles: Array, rates: Array, accelerations: Array) -> tuple[Array, Array, Array]:
    """R (N, 3, 3), ω (N, 3) and α (N, 3) in world axes from Euler XYZ angles, their rates and accelerations (N, 3)."""
    a, b, c = angles.T
    first = _rx(a)
    e1 = np.broadcast_to([1.0, 0.0, 0.0], angles.shape)
    e2 = first[:, :, 1]
    both = first @ _ry(b)
    e3 = both[:, :, 2]
    cos, sin = np.cos(c), np.sin(c)
    one, zero = np.ones_like(c), np.zeros_like(c)
    rz = np.stack([cos, -sin, zero, sin, cos, zero, zero, zero, one], axis=-1).reshape(c.shape + (3, 3))
    rotation = both @ rz
    da, db, dc = rates.T
    omega = da[:, None] * e1 + db[:, None] * e2 + dc[:, None] * e3
    alpha = accelerations[:, :1] * e1 + accelerations[:, 1:2] * e2 + accelerations[:, 2:3] * e3
    alpha = alpha + db[:, None] * np.cross(da[:, None] * e1, e2)
    alpha = alpha + dc[:, None] * np.cross(da[:, None] * e1 + db[:, None] * e2, e3)
    return rotation, omega, alpha


def inertial_wrench(poses: Array, velocities: Array, accelerations: Array, mass: float, centre: Array, inertia: Array) -> Array:
    """The wrench (N, d) beyond the weight that moves the object along the timed poses (N, d), d = 6 or planar d = 3.

    Parameters
    ----------
    poses, velocities, accelerations : Array, shape (N, d)
        The pose coordinates and their first and second time derivatives (Euler rates, not ω).
    mass : float
    centre : Array, shape (3,) or (2,)
        The centre of mass in the body frame.
    inertia : Array, shape (3, 3), or a number (I_zz) in the plane
        About the centre of mass, body axes.
    """
    poses, velocities, accelerations = (np.asarray(value, dtype=np.float64) for value in (poses, velocities, accelerations))
    if poses.shape[1] == 3:  # planar: (x, y, φ), moments about z
        phi, rate, spin = poses[:, 2], velocities[:, 2], accelerations[:, 2]
        cos, sin = np.cos(phi), np.sin(phi)
        lever = np.stack([cos * centre[0] - sin * centre[1], sin * centre[0] + cos * centre[1]], axis=1)
        perpendicular = np.stack([-lever[:, 1], lever[:, 0]], axis=1)
        acceleration = accelerations[:, :2] + spin[:, None] * perpendicular - rate[:, None] ** 2 * lever
        force = mass * acceleration
        moment = float(np.asarray(inertia).reshape(-1)[-1]) * spin + lever[:, 0] * force[:, 1] - lever[:, 1] * force[:, 0]
        return np.column_stack([force, moment])
    rotation, omega, alpha = angular_motion(poses[:, 3:], velocities[:, 3:], accelerations[:, 3:])
    lever = np.einsum("nij,j->ni", rotation, np.asarray(centre, dtype=np.float64))
    acceleration = accelerations[:, :3] + np.cross(alpha, lever) + np.cross(omega, np.cross(omega, lever))
    force = mass * acceleration
    world = rotation @ np.asarray(inertia, dtype=np.float64) @ np.swapaxes(rotation, 1, 2)
    spin = np.einsum("nij,nj->ni", world, alpha) + np.cross(omega, np.einsum("nij,nj->ni", world, omega))
    return np.concatenate([force, spin + np.cross(lever, force)], axis=1)
