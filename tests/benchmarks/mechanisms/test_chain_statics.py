"""Chains of any length and the chains' own weight (issue 34), checked against statics recomputed with Pinocchio.

The independent check does not use the mechanism's Γ, its right-hand side or its gravity code: for each chain it asks
Pinocchio for the joint torques of gravity (``rnea`` at rest) and the tip's Jacobian, solves the chain's own statics
Jᵀ f = τ − g for the contact wrench f, moves every f to the reference point and sums them; the sum must be the wrench
the case asks for (for legs, the whole robot's weight, from Pinocchio's centre of mass of every link).
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

import distributors
from benchmarks.mechanisms.cable_platform import rotations
from benchmarks.mechanisms.spatial import GRAVITY
from benchmarks.mechanisms.urdf.robots import allegro_hand, dual_panda, dual_ur5, solo12, trifinger
from benchmarks.mechanisms.urdf.statics import chain_statics
from benchmarks.suite.case_files import load_case_file
from distributors.geometry.cones import FrictionCones, pyramid_rows

pin = pytest.importorskip("pinocchio")

POSES = {
    "trifinger": np.array([[0.0, 0.0, 0.06, 0.0, 0.0, 0.0], [0.01, 0.005, 0.07, 0.1, 0.05, 0.15]]),
    "solo12": np.array([[0.0, 0.0, 0.22, 0.0, 0.0, 0.0], [0.03, 0.02, 0.2, -0.05, 0.05, 0.1]]),
    "dual_ur5": np.array([[0.4, 0.0, 0.3, 0.0, 0.0, 0.0], [0.5, 0.1, 0.4, 0.0, 0.0, 0.2]]),
    "dual_panda": np.array([[0.0, 0.0, 0.3, 0.0, 0.0, 0.0], [0.15, 0.05, 0.4, 0.0, 0.0, 0.1]]),
}
BUILDERS = {"trifinger": trifinger, "solo12": solo12, "dual_ur5": dual_ur5, "dual_panda": dual_panda}


def _allegro_poses(mechanism):
    centre = mechanism.grasp_centre
    return np.array([[*centre, 0.0, 0.0, 0.0], [centre[0] + 0.01, centre[1], centre[2] + 0.01, 0.0, 0.0, 0.1]])


def _built(name):
    if name == "allegro":
        mechanism = allegro_hand()
        return mechanism, _allegro_poses(mechanism)
    return BUILDERS[name](), POSES[name]


def _independent_sum(mechanism, kinematics, torques, index, pose):
    """Σ of the chains' wrenches about the reference point (world axes) from Pinocchio's statics alone, the largest
    residual of Jᵀ f = τ − g over the chains, and Pinocchio's own g of the actuated joints."""
    rotation, position = rotations(pose[None, 3:])[0], pose[:3]
    total, residual, gravity = np.zeros(6), 0.0, []
    start, offset = 0, 0
    full_q = {}
    for chain in mechanism.chains:
        model = pin.buildModelFromUrdf(chain.urdf)
        data = model.createData()
        angles = kinematics.angles[index, offset : offset + len(chain.joints)]
        offset += len(chain.joints)
        q = full_q.setdefault(chain.urdf, pin.neutral(model))
        ids = [model.getJointId(name) for name in chain.joints]
        for joint, angle in zip(ids, angles):
            q[model.joints[joint].idx_q] = angle
        root_rotation = chain.base[:3, :3] if chain.mount == "ground" else rotation @ chain.base[:3, :3]
        root_position = chain.base[:3, 3] if chain.mount == "ground" else position + rotation @ chain.base[:3, 3]
        model.gravity.linear = root_rotation.T @ GRAVITY
        columns = [model.joints[joint].idx_v for joint in ids]
        g = pin.rnea(model, data, q, np.zeros(model.nv), np.zeros(model.nv))[columns]
        gravity.extend(g[: len(chain.actuated)])
        frame = model.getFrameId(chain.tip_frame)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:, columns]
        if chain.contact == "point":
            jacobian = jacobian[:3]
        joint_torques = np.zeros(len(columns))
        joint_torques[: len(chain.actuated)] = torques[start : start + len(chain.actuated)]
        start += len(chain.actuated)
        # τ = g + Jᵀ W for an arm (W: the chain's wrench on the object); τ = g − Jᵀ F for a leg (F: the ground's on it)
        sign = 1.0 if chain.mount == "ground" else -1.0
        wrench, *_ = np.linalg.lstsq(sign * jacobian.T, joint_torques - g, rcond=None)
        residual = max(residual, float(np.abs(sign * jacobian.T @ wrench - (joint_torques - g)).max()))
        force = root_rotation @ wrench[:3]
        moment = root_rotation @ wrench[3:] if chain.contact == "rigid" else np.zeros(3)
        tip = root_position + root_rotation @ data.oMf[frame].translation
        total += np.concatenate([force, moment + np.cross(tip - position, force)])
    return total, residual, np.array(gravity), full_q


@pytest.mark.parametrize("name", ["trifinger", "solo12", "dual_ur5", "dual_panda", "allegro"])
def test_the_chains_balance_the_load_by_pinocchios_own_statics(name):
    mechanism, poses = _built(name)
    kinematics = mechanism.gamma(poses, ordered=True)
    assert kinematics.valid.all()
    load = np.array([0.3, -0.2, 0.1, 0.01, 0.02, -0.01])
    task = load + mechanism.weight_wrench(poses)
    result = distributors.get("min-norm").distribute(kinematics.gamma, kinematics.supplied(task))
    assert result.ok.all()
    for index, pose in enumerate(poses):
        total, residual, gravity, full_q = _independent_sum(mechanism, kinematics, result.torques[index], index, pose)
        scale = np.abs(result.torques[index]).max() + np.abs(task[index]).max()
        assert residual <= 1e-9 * scale  # τ − g lies in the range of Jᵀ: the self-motions are held still
        np.testing.assert_allclose(kinematics.gravity_torques[index], gravity, rtol=1e-10, atol=1e-12)
        expected = task[index].copy()
        legs = [chain for chain in mechanism.chains if chain.mount == "object"]
        if legs:  # the ground carries the legs' weight too: the whole robot's, from every link's centre of mass
            model = pin.buildModelFromUrdf(legs[0].urdf)
            data = model.createData()
            body = model.inertias[0]  # the root link, which Pinocchio's centre of mass leaves to the universe
            moving = pin.centerOfMass(model, data, full_q[legs[0].urdf])
            robot_mass = body.mass + data.mass[0]
            centre = (body.mass * body.lever + data.mass[0] * moving) / robot_mass
            rotation = rotations(pose[None, 3:])[0]
            force = -robot_mass * GRAVITY
            expected = load + np.concatenate([force, np.cross(rotation @ centre, force)])
        np.testing.assert_allclose(total, expected, atol=1e-9 * scale)


@pytest.mark.parametrize("name", ["trifinger", "solo12", "dual_ur5"])
def test_the_general_path_equals_the_gamma_path_on_square_chains(name):
    """The pseudo-inverse statics of any chain give eq. (4)'s Γ (by the adjugate) and c = Σ ⁱJ⁻ᵀ g on square chains."""
    mechanism = BUILDERS[name]()
    kinematics = mechanism.gamma(POSES[name], ordered=True)
    widths = mechanism.chain_widths
    assert set(widths) == {6}
    columns = np.cumsum((0,) + widths)
    for index in range(len(POSES[name])):
        jacobians = [kinematics.chain_jacobians[index, k, :, :6] for k in range(len(widths))]
        gravity = [kinematics.joint_gravity[index, columns[k] : columns[k + 1]] for k in range(len(widths))]
        general = chain_statics(jacobians, gravity, [len(c.actuated) for c in mechanism.chains], square_path=False)
        np.testing.assert_allclose(general.gamma, kinematics.gamma[index], rtol=1e-9, atol=1e-9 * np.abs(general.gamma).max())
        np.testing.assert_allclose(general.wrench_map, np.eye(6), atol=1e-15)
        np.testing.assert_allclose(general.wrench_offset, kinematics.wrench_offset[index], rtol=1e-9, atol=1e-12)


def test_self_motions_add_task_coordinates_and_their_rows_vanish_on_the_other_chains():
    mechanism = dual_panda()
    kinematics = mechanism.gamma(POSES["dual_panda"], ordered=True)
    assert kinematics.gamma.shape == (2, 14, 8)
    assert np.abs(kinematics.gamma[:, 7:, 6]).max() == 0 and np.abs(kinematics.gamma[:, :7, 7]).max() == 0
    null = kinematics.gamma[:, :7, 6]  # arm 1's self-motion: ⁱJ times it is zero
    np.testing.assert_allclose(np.einsum("nij,nj->ni", kinematics.chain_jacobians[:, 0, :, :7], null), 0.0, atol=1e-12)


def test_weightless_chains_switch_off_and_keep_the_former_gamma():
    heavy, light = trifinger(), trifinger(chain_weight=False)
    poses = POSES["trifinger"]
    first, second = heavy.gamma(poses, ordered=True), light.gamma(poses, ordered=True)
    np.testing.assert_array_equal(first.gamma, second.gamma)
    assert second.gravity_torques is None and not second.adds_to_wrench
    assert np.abs(first.gravity_torques).max() > 0.05  # a third of the 0.36 N·m limit, before any load


def test_cone_offsets_move_the_pyramid_and_the_exact_check_alike(rng):
    maps = rng.normal(size=(5, 2, 3, 4))
    normals = np.broadcast_to([0.0, 0.0, 1.0], (5, 2, 3))
    offsets = rng.normal(size=(5, 2, 3))
    cones = FrictionCones(maps, normals, [0.5, 0.8], [0.1, 0.0], offsets)
    torques = rng.normal(size=(5, 4))
    forces = np.einsum("nkir,nr->nki", maps, torques) + offsets
    np.testing.assert_allclose(cones.forces(torques), forces)
    rows, right = pyramid_rows(cones, 4)
    shifted = pyramid_rows(FrictionCones(maps, normals, [0.5, 0.8], [0.1, 0.0]), 4)
    # the same half-spaces in f: row·(Aτ + b) ≤ h₀  ⇔  row·Aτ ≤ h₀ − row·b
    np.testing.assert_allclose(rows, shifted[0])
    np.testing.assert_allclose(np.einsum("nmr,nr->nm", rows, torques) - right,
                               np.einsum("nmr,nr->nm", shifted[0], torques) - shifted[1] + (shifted[1] - right))  # fmt: skip
    facet = np.cos(np.pi / 4) * 0.5
    inside = np.hypot(forces[..., 0], forces[..., 1]) <= facet * forces[..., 2]
    lhs = (np.einsum("nmr,nr->nm", rows, torques) - right).reshape(5, 2, 5)
    assert ((lhs[:, 0, :4] <= 1e-12).all(axis=1) | ~inside[:, 0]).all()  # inside the inscribed circle: inside every facet


def test_socp_keeps_the_cones_of_fingers_with_weight():
    mechanism = trifinger()
    poses = POSES["trifinger"]
    kinematics = mechanism.gamma(poses, ordered=True)
    cones = mechanism.friction_cones(kinematics, poses)
    assert cones.offsets is not None
    wrench = kinematics.supplied(mechanism.weight_wrench(poses))
    result = distributors.get("socp").distribute(kinematics.gamma, wrench, -0.36, 0.36, cones=cones)
    assert result.ok.all()
    wrenches = mechanism.chain_wrenches(kinematics, result.torques)
    for slot, chain in enumerate(mechanism.chains):  # the force from the chain's own statics, in its cone
        force = wrenches[:, slot, :3]
        normal = np.einsum("nij,j->ni", rotations(poses[:, 3:]), chain.normal)
        along = np.einsum("ni,ni->n", force, normal)
        across = np.linalg.norm(force - along[:, None] * normal, axis=1)
        assert (along >= chain.min_normal - 1e-7).all() and (across <= chain.friction * along + 1e-7).all()
        np.testing.assert_allclose(force, cones.forces(result.torques)[:, slot], atol=1e-12)


def _solo8_feet() -> dict[str, np.ndarray]:
    """Where Solo8's feet are, body frame, at its standing posture (HFE ±0.8, KFE ∓1.6): a 2-joint leg reaches only
    the points of its own plane, so the feet are placed by the model itself."""
    from benchmarks.robots import robot_file

    model = pin.buildModelFromUrdf(robot_file("solo8"))
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.array([0.8, -1.6, 0.8, -1.6, -0.8, 1.6, -0.8, 1.6]))
    return {leg: data.oMf[model.getFrameId(f"{leg}_FOOT")].translation.copy() for leg in ("FL", "FR", "HL", "HR")}


def _solo8_case_text() -> str:
    legs = []
    for leg, foot in _solo8_feet().items():
        x, y = repr(float(foot[0])), repr(float(foot[1]))
        legs.append(
            f'{{ urdf = "solo8", base = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]], '
            f'tip_frame = "{leg}_FOOT", actuated = ["{leg}_HFE", "{leg}_KFE"], contact = "point", mount = "object", '
            f"contact_point = [{x}, {y}, 0.0], friction = 0.6, rest = [{0.8 if leg[0] == 'F' else -0.8}, "
            f'{-1.6 if leg[0] == "F" else 1.6}], name = "{leg}" }}'
        )
    height = -float(_solo8_feet()["FL"][2])
    return textwrap.dedent(
        f"""
        [[case]]
        name = "solo8-standing"
        mechanism = "urdf-chains"
        parameters = {{ mass = 1.433, chains = [{", ".join(legs)}] }}
        path = {{ start = [0.0, 0.0, {height!r}, 0.0, 0.0, 0.0], end = [0.02, 0.0, {height - 0.02!r}, 0.0, 0.05, 0.0], points = 5 }}
        loads = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
        weight = true
        lower = -2.7
        upper = 2.7
        """
    )


def test_two_joint_legs_run_from_a_case_file(tmp_path):
    """Solo8's legs have 2 joints: a share of each foot's force is carried by the leg's structure, so Γ has fewer
    columns than 6, the cones are refused with the reason, and the distributors answer at every reachable point."""
    path = tmp_path / "solo8.toml"
    path.write_text(_solo8_case_text(), encoding="utf-8")
    (case,) = load_case_file(path)
    mechanism = case.mechanism
    kinematics = mechanism.gamma(case.points, ordered=True)
    assert kinematics.valid.all(), kinematics.reachable
    assert kinematics.gamma.shape[2] < 6 and not mechanism.has_contacts and "structure" in mechanism.cone_refusal
    wrench = case.wrench(0, kinematics=kinematics)
    for name in ("min-norm", "qp", "min-max", "mu"):
        result = distributors.get(name).distribute(kinematics.gamma, wrench, case.lower, case.upper)
        assert result.ok.all(), (name, result.messages)
