"""Closed-form inverse kinematics of the three-joint chains of the built-in cases: an abduction, then a planar 2R.

A chain qualifies when its three joints are revolute, the first about u₁ and the other two about parallel axes
u₂ ⟂ u₁: a TriFinger finger (its base joint, then two flexion joints) and a Solo12 leg (HAA, then HFE and KFE).
With the joints' axes and points read at q = 0 from the model (product of exponentials), the tip's position
p(q) = o₁ + R(u₁, q₁)(P(q₂, q₃) − o₁) is solved for in two steps:

1. rotations about u₂ keep the component along u₂, so (R(u₁, q₁) u₂) · (p − o₁) = (tip₀ − o₁) · u₂, an equation
   A cos q₁ + B sin q₁ = c with two roots;
2. in the plane normal to u₂, the 2R triangle gives q₃ (two roots, by the law of cosines) and then q₂.

Of the up to four candidates, those inside the URDF's joint limits whose forward kinematics reach the target are
kept, and the one nearest the starting angles (the last point of a path) is chosen, so the branch follows by
continuity. Chains of other shapes use damped Newton (:func:`solve_newton`), which also resolves a redundant
chain's self-motion (a 7-joint arm, a 4-joint finger): see there.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from benchmarks.mechanisms.urdf.chains import pinocchio_module
from distributors.core.problem import Array

IK_TOLERANCE = 1e-10
"""Inverse kinematics converges when the tip's position error (m) and orientation error (rad) are below this."""

IK_ITERATIONS = 60
IK_DAMPING = 1e-10
NULL_SPACE_GAIN = 0.5
"""A redundant chain's step toward its rest posture, in its self-motion, per iteration (a fraction of the distance)."""

CLOSED_FORM_TOLERANCE = 1e-9
"""A candidate counts when its forward kinematics put the tip within this (m) of the target."""


def _rotation(axis: Array, angle: float) -> Array:
    """Rodrigues: the rotation by ``angle`` about the unit ``axis``."""
    x, y, z = axis
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


def _cross(a: Array, b: Array) -> Array:
    """a × b for two 3-vectors (np.cross costs microseconds of argument handling per call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


@dataclass(frozen=True)
class AbductionPlanarIK:
    """The geometry of an abduction + planar 2R chain at q = 0, in its root frame."""

    origin1: Array
    axis1: Array
    origin2: Array
    axis2: Array
    origin3: Array
    sign3: float
    tip0: Array

    @classmethod
    def of(cls, chain) -> AbductionPlanarIK | None:
        """The closed form of ``chain`` (a SpatialChain with a point contact), or None if its geometry is another."""
        if chain.contact == "rigid" or len(chain.joints) != 3:
            return None
        model = chain.model
        joints = [model.getJointId(name) for name in chain.joints]
        if any(model.joints[j].nv != 1 or "R" not in model.joints[j].shortname().removeprefix("JointModel") for j in joints):
            return None
        tip, _, jacobian = chain.tip_in_root(np.zeros(3))
        axes = [jacobian[3:, k] / np.linalg.norm(jacobian[3:, k]) for k in range(3)]
        data = chain._data
        origins = [data.oMi[j].translation.copy() for j in joints]
        if abs(axes[0] @ axes[1]) > 1e-9 or abs(abs(axes[1] @ axes[2]) - 1) > 1e-9:
            return None
        return cls(origins[0], axes[0], origins[1], axes[1], origins[2], float(np.sign(axes[1] @ axes[2])), tip.copy())

    @functools.cached_property
    def _constants(self) -> tuple[Array, Array, Array, float, Array, Array, tuple[float, float], float]:
        """What every target shares: u₁ × u₂, the plane's axes, the invariant, both links in the plane, their lengths
        and the phase between them."""
        normal = _cross(self.axis1, self.axis2)
        helper = np.array([1.0, 0.0, 0.0]) if abs(self.axis2[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        first = _cross(self.axis2, helper)
        first = first / np.linalg.norm(first)
        second = _cross(self.axis2, first)
        invariant = float((self.tip0 - self.origin1) @ self.axis2)
        upper = np.array([(self.origin3 - self.origin2) @ first, (self.origin3 - self.origin2) @ second])
        lower = np.array([(self.tip0 - self.origin2) @ first, (self.tip0 - self.origin2) @ second]) - upper
        lengths = float(np.linalg.norm(upper)), float(np.linalg.norm(lower))
        phase = float(np.arctan2(upper[1], upper[0]) - np.arctan2(lower[1], lower[0]))
        return normal, first, second, invariant, upper, lower, lengths, phase

    def candidates(self, target: Array) -> list[Array]:
        """Every (q₁, q₂, q₃) that puts the tip at ``target`` (root frame), before any joint limit."""
        normal, first, second, invariant, upper, lower, lengths, phase = self._constants
        offset = target - self.origin1
        along, across = offset @ self.axis2, offset @ normal
        radius = np.hypot(along, across)
        if radius == 0 or abs(invariant) > radius:
            return []
        base, spread = np.arctan2(across, along), np.arccos(np.clip(invariant / radius, -1.0, 1.0))
        found = []
        for q1 in (base + spread, base - spread):
            relative = self.origin1 + _rotation(self.axis1, q1).T @ offset - self.origin2
            goal = np.array([relative @ first, relative @ second])
            cosine = (goal @ goal - lengths[0] ** 2 - lengths[1] ** 2) / (2 * lengths[0] * lengths[1])
            if abs(cosine) > 1 + 1e-12:
                continue
            for bend in (np.arccos(np.clip(cosine, -1.0, 1.0)), -np.arccos(np.clip(cosine, -1.0, 1.0))):
                phi = bend + phase
                rotated = np.array(
                    [np.cos(phi) * lower[0] - np.sin(phi) * lower[1], np.sin(phi) * lower[0] + np.cos(phi) * lower[1]]
                )
                reach = upper + rotated
                q2 = np.arctan2(goal[1], goal[0]) - np.arctan2(reach[1], reach[0])
                found.append(np.array([_wrap(q1), _wrap(q2), _wrap(self.sign3 * phi)]))
        return found


def solve_closed_form(chain, solver: AbductionPlanarIK, target: Array, start: Array) -> Array | None:
    """The candidate within the chain's joint limits that reaches ``target`` and lies nearest ``start``; None if none does."""
    low, high = chain.limits
    within = [angles for angles in solver.candidates(target) if not ((angles < low - 1e-12).any() or (angles > high + 1e-12).any())]
    # nearest first (a stable sort: of equally near ones, the first found), so that the forward kinematics that
    # confirms a candidate usually runs once rather than for every candidate
    for angles in sorted(within, key=lambda angles: float(np.abs(angles - start).sum())):
        position, _, _ = chain.tip_in_root(angles)
        if np.abs(position - target).max() <= CLOSED_FORM_TOLERANCE:
            return np.clip(angles, low, high)
    return None


def solve_newton(chain, point: Array, rotation: Array | None, start: Array) -> Array | None:
    """Damped least squares from ``start`` to put the tip at ``point`` (and ``rotation``, for a rigid contact), within
    the joint limits; None if it does not converge in :data:`IK_ITERATIONS` steps.

    Each step is the least joint motion that removes the tip's error (Levenberg–Marquardt damping, at most 0.5 rad
    per joint). A redundant chain (more joints than the contact constrains) adds, in its self-motion (the null space
    of its Jacobian), a step of :data:`NULL_SPACE_GAIN` toward its rest posture, so that of the configurations that
    reach the target the one found is where the self-motion stops pulling toward rest: a local minimum of
    ‖q − q_rest‖ on the grasp (Liégeois' gradient projection, with the rest posture as the secondary goal). Along a
    path each point starts from the last one solved, so the solution follows by continuity.
    """
    pin = pinocchio_module()
    low, high = chain.limits
    angles = np.clip(start.astype(np.float64), low, high)
    rest = np.clip(chain.rest_angles, low, high)
    for _ in range(IK_ITERATIONS):
        position, tip_rotation, jacobian = chain.tip_in_root(angles)
        error = point - position
        if rotation is not None:
            error = np.concatenate([error, pin.log3(rotation @ tip_rotation.T)])
        else:
            jacobian = jacobian[:3]
        normal = jacobian.T @ jacobian
        damped = normal + IK_DAMPING * np.eye(len(angles)) * max(1.0, np.trace(normal))
        step = np.linalg.solve(damped, jacobian.T @ error)
        redundant = jacobian.shape[1] > jacobian.shape[0]
        if redundant:
            projector = np.eye(len(angles)) - np.linalg.pinv(jacobian) @ jacobian
            step = step + NULL_SPACE_GAIN * projector @ (rest - angles)
        if np.abs(error).max() <= IK_TOLERANCE and (not redundant or np.abs(step).max() <= 1e-9):
            return angles
        largest = np.abs(step).max()
        if largest > 0.5:
            step *= 0.5 / largest
        angles = np.clip(angles + step, low, high)
    if redundant and np.abs(error).max() <= IK_TOLERANCE:
        return angles  # the grasp is reached; the self-motion has not settled on rest within the iterations
    return None
