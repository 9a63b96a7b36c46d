"""Soft-finger contacts, squeeze and friction margin (issue 35), against an SOCP written independently in the contact
forces: Pinocchio's Jacobians and gravity, the grasp's equilibrium, Coulomb cones with the margin, |m_n| ≤ γ f_n and
the squeeze, and the torque limits; the socp method on (Γ, ŵ, cones) must reach the same torques."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from benchmarks.mechanisms.cable_platform import rotations
from benchmarks.mechanisms.spatial import GRAVITY
from benchmarks.mechanisms.urdf.robots import ALLEGRO_TORQUE, allegro_hand

pin = pytest.importorskip("pinocchio")
cp = pytest.importorskip("cvxpy")


def _independent_socp(mechanism, kinematics, index, pose, task, limit):
    """min ½‖τ‖² over the fingertips' (f, m_n): τ_i = g_i + J_iᵀ (f_i, m_n,i n_i) from Pinocchio, Σ of the wrenches
    about the object's centre = task, friction, torsion, squeeze and limits."""
    rotation = rotations(pose[None, 3:])[0]
    forces, moments, torques, constraints = [], [], [], []
    wrench = 0
    offset = 0
    for chain in mechanism.chains:
        model = pin.buildModelFromUrdf(chain.urdf)
        data = model.createData()
        q = pin.neutral(model)
        ids = [model.getJointId(name) for name in chain.joints]
        for joint, angle in zip(ids, kinematics.angles[index, offset : offset + len(chain.joints)]):
            q[model.joints[joint].idx_q] = angle
        offset += len(chain.joints)
        base = chain.base[:3, :3]
        model.gravity.linear = base.T @ GRAVITY
        columns = [model.joints[joint].idx_v for joint in ids]
        g = pin.rnea(model, data, q, np.zeros(model.nv), np.zeros(model.nv))[columns]
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        frame = model.getFrameId(chain.tip_frame)
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:, columns]
        jacobian = np.vstack([base @ jacobian[:3], base @ jacobian[3:]])  # world axes, at the fingertip
        tip = chain.base[:3, 3] + base @ data.oMf[frame].translation
        normal = rotation @ chain.normal
        force, moment = cp.Variable(3), cp.Variable()
        tau = g + jacobian[:3].T @ force + moment * (jacobian[3:].T @ normal)  # τ = g + Jᵀ (f, m_n n)
        torques.append(tau)
        along = normal @ force
        helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        first = np.cross(normal, helper)
        first /= np.linalg.norm(first)
        second = np.cross(normal, first)
        mu = chain.friction * (1 - mechanism.friction_margin)
        constraints += [
            along >= max(chain.min_normal, mechanism.squeeze),
            cp.SOC(mu * along, cp.hstack([first @ force, second @ force])),
            cp.abs(moment) <= chain.torsion * along,
            cp.abs(tau) <= limit,
        ]
        lever = tip - pose[:3]
        skew = np.array([[0, -lever[2], lever[1]], [lever[2], 0, -lever[0]], [-lever[1], lever[0], 0]])
        wrench = wrench + cp.hstack([force, skew @ force + moment * normal])
        forces.append(force)
        moments.append(moment)
    constraints.append(wrench == task)
    everything = cp.hstack(torques)
    problem = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(everything)), constraints)
    problem.solve(solver="CLARABEL")
    assert problem.status == "optimal", problem.status
    return everything.value


def test_soft_fingers_with_squeeze_and_margin_match_an_independent_socp():
    mechanism = allegro_hand(contact="soft", squeeze=1.0, friction_margin=0.2)
    centre = mechanism.grasp_centre
    poses = np.array([[*centre, 0.0, 0.0, 0.0], [centre[0] + 0.005, centre[1], centre[2] + 0.005, 0.0, 0.0, 0.05]])
    kinematics = mechanism.gamma(poses, ordered=True)
    assert kinematics.valid.all() and kinematics.gamma.shape[1:] == (16, 6)  # 4 joints hold 4 constraints: square
    cones = mechanism.friction_cones(kinematics, poses)
    load = np.array([0.1, -0.05, 0.05, 0.002, 0.001, -0.002])
    task = load + mechanism.weight_wrench(poses)
    result = distributors.get("socp").distribute(
        kinematics.gamma, kinematics.supplied(task), -ALLEGRO_TORQUE, ALLEGRO_TORQUE, cones=cones
    )
    assert result.ok.all(), result.messages
    for index, pose in enumerate(poses):
        independent = _independent_socp(mechanism, kinematics, index, pose, task[index], ALLEGRO_TORQUE)
        np.testing.assert_allclose(result.torques[index], independent, rtol=1e-4, atol=1e-5)
    # every OK answer of the cone-honouring methods keeps the squeeze, the margin and the torsion limit
    for name in ("socp", "qp-cones", "min-max-cones"):
        answer = distributors.get(name).distribute(
            kinematics.gamma, kinematics.supplied(task), -ALLEGRO_TORQUE, ALLEGRO_TORQUE, cones=cones
        )
        ok = answer.ok
        assert ok.any(), name
        normal = np.einsum("nki,nki->nk", cones.forces(answer.torques[ok]), cones.normals[ok])
        assert (normal >= 1.0 - 1e-7).all(), name
        twist = cones.subset(np.flatnonzero(ok)).torsion.moments(answer.torques[ok])
        assert (np.abs(twist) <= 0.004 * normal + 1e-7).all(), name
        forces = cones.forces(answer.torques[ok])
        across = np.linalg.norm(forces - normal[..., None] * cones.normals[ok], axis=-1)
        assert (across <= 0.8 * 0.8 * normal + 1e-7).all(), name  # μ (1 − margin)


def test_a_weld_stated_as_the_friction_grasp_it_is():
    """The dual UR5's flanges welded to the box shear it harder than friction 0.6 allows; stated as soft-finger contacts
    at the faces, socp finds a squeeze that holds it within the cones (the weld's answer slips)."""
    from benchmarks.mechanisms.urdf.robots import UR5_TORQUE, dual_ur5

    poses = np.array([[0.4, 0.0, 0.3, 0.0, 0.0, 0.0], [0.45, 0.05, 0.35, 0.0, 0.0, 0.1]])
    limit = np.tile(UR5_TORQUE, 2)
    weld = dual_ur5()
    kinematics = weld.gamma(poses, ordered=True)
    welded = distributors.get("qp").distribute(kinematics.gamma, kinematics.supplied(weld.weight_wrench(poses)), -limit, limit)
    wrenches = weld.chain_wrenches(kinematics, welded.torques)
    needed = []
    turned = rotations(poses[:, 3:])
    for arm, side in enumerate((-1.0, 1.0)):
        normal = turned @ np.array([0.0, -side, 0.0])
        force = wrenches[:, arm, :3]
        along = np.einsum("ni,ni->n", force, normal)
        needed.append(np.linalg.norm(force - along[:, None] * normal, axis=1) / along)
    assert np.max(needed) > 0.6  # the weld's answer would slip at μ = 0.6
    grasp = dual_ur5(grasp="friction", friction=0.6)
    kinematics = grasp.gamma(poses, ordered=True)
    assert kinematics.gamma.shape[1:] == (12, 10)  # two self-motions per arm: the flanges may tilt on the faces
    cones = grasp.friction_cones(kinematics, poses)
    result = distributors.get("socp").distribute(
        kinematics.gamma, kinematics.supplied(grasp.weight_wrench(poses)), -limit, limit, cones=cones
    )
    assert result.ok.all()
    wrenches = grasp.chain_wrenches(kinematics, result.torques)
    turned = rotations(poses[:, 3:])
    for arm, side in enumerate((-1.0, 1.0)):  # the arms' own statics: each flange's force inside its cone
        normal = turned @ np.array([0.0, -side, 0.0])  # the face's normal turns with the box
        force = wrenches[:, arm, :3]
        along = np.einsum("ni,ni->n", force, normal)
        slack = 1e-6 * np.abs(force).max()  # the cone check's relative tolerance (CONE_RTOL)
        assert (np.linalg.norm(force - along[:, None] * normal, axis=1) <= 0.6 * along + slack).all()
