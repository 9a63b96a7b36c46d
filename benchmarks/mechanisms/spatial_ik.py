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
continuity. Chains of other shapes use damped Newton (:mod:`benchmarks.mechanisms.spatial`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from distributors.problem import Array

CLOSED_FORM_TOLERANCE = 1e-9
"""A candidate counts when its forward kinematics put the tip within this (m) of the target."""


def _rotation(axis: Array, angle: float) -> Array:
    """Rodrigues: the rotation by ``angle`` about the unit ``axis``."""
    x, y, z = axis
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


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
        if chain.contact != "point" or len(chain.joints) != 3:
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

    def candidates(self, target: Array) -> list[Array]:
        """Every (q₁, q₂, q₃) that puts the tip at ``target`` (root frame), before any joint limit."""
        offset = target - self.origin1
        normal = np.cross(self.axis1, self.axis2)
        along, across = offset @ self.axis2, offset @ normal
        invariant = (self.tip0 - self.origin1) @ self.axis2
        radius = np.hypot(along, across)
        if radius == 0 or abs(invariant) > radius:
            return []
        base, spread = np.arctan2(across, along), np.arccos(np.clip(invariant / radius, -1.0, 1.0))
        first = self._plane_axis()
        second = np.cross(self.axis2, first)

        def planar(point: Array) -> Array:
            relative = point - self.origin2
            return np.array([relative @ first, relative @ second])

        upper, lower = planar(self.origin3), planar(self.tip0) - planar(self.origin3)
        lengths = np.linalg.norm(upper), np.linalg.norm(lower)
        found = []
        for q1 in (base + spread, base - spread):
            local = self.origin1 + _rotation(self.axis1, q1).T @ offset
            goal = planar(local)
            cosine = (goal @ goal - lengths[0] ** 2 - lengths[1] ** 2) / (2 * lengths[0] * lengths[1])
            if abs(cosine) > 1 + 1e-12:
                continue
            phase = np.arctan2(upper[1], upper[0]) - np.arctan2(lower[1], lower[0])
            for bend in (np.arccos(np.clip(cosine, -1.0, 1.0)), -np.arccos(np.clip(cosine, -1.0, 1.0))):
                phi = bend + phase
                rotated = np.array(
                    [np.cos(phi) * lower[0] - np.sin(phi) * lower[1], np.sin(phi) * lower[0] + np.cos(phi) * lower[1]]
                )
                reach = upper + rotated
                q2 = np.arctan2(goal[1], goal[0]) - np.arctan2(reach[1], reach[0])
                found.append(np.array([_wrap(q1), _wrap(q2), _wrap(self.sign3 * phi)]))
        return found

    def _plane_axis(self) -> Array:
        helper = np.array([1.0, 0.0, 0.0]) if abs(self.axis2[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        first = np.cross(self.axis2, helper)
        return first / np.linalg.norm(first)


def solve_closed_form(chain, solver: AbductionPlanarIK, target: Array, start: Array) -> Array | None:
    """The candidate within the chain's joint limits that reaches ``target`` and lies nearest ``start``; None if none does."""
    low, high = chain.limits
    best, distance = None, np.inf
    for angles in solver.candidates(target):
        if (angles < low - 1e-12).any() or (angles > high + 1e-12).any():
            continue
        position, _, _ = chain.tip_in_root(angles)
        if np.abs(position - target).max() > CLOSED_FORM_TOLERANCE:
            continue
        gap = float(np.abs(angles - start).sum())
        if gap < distance:
            best, distance = np.clip(angles, low, high), gap
    return best
