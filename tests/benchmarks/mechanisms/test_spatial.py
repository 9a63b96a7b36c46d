"""Spatial chains from URDF (issue 14): Γ against finite differences of the forward kinematics, the planar dual arm
rebuilt in 3-D, inverse kinematics against forward kinematics, and errors that name the value."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.mechanisms import DualArm2R
from benchmarks.mechanisms.cable_platform import rotations
from benchmarks.mechanisms.spatial import SpatialMechanism, fit_pose
from benchmarks.mechanisms.urdf.chains import SpatialChain
from benchmarks.mechanisms.urdf.ik import solve_newton
from benchmarks.mechanisms.urdf.robots import dual_ur5, solo12, trifinger
from benchmarks.robots import robot_file

FINGER_JOINTS = ("finger_base_to_upper_joint", "finger_upper_to_middle_joint", "finger_middle_to_lower_joint")


def _placement(rotation=None, translation=(0.0, 0.0, 0.0)):
    matrix = np.eye(4)
    matrix[:3, :3], matrix[:3, 3] = np.eye(3) if rotation is None else rotation, translation
    return matrix


_finger_mechanism, _legs, _arms = trifinger, solo12, dual_ur5
"""The built-in mechanisms (benchmarks/mechanisms/urdf/robots.py): fingers, legs and arms."""


MECHANISMS = {
    "fingers": (_finger_mechanism, np.array([0.0, 0.0, 0.06, 0.0, 0.0, 0.0]), np.array([0.01, 0.01, 0.01, 0.1, 0.1, 0.1])),
    "legs": (_legs, np.array([0.0, 0.0, 0.2229, 0.0, 0.0, 0.0]), np.array([0.02, 0.02, 0.02, 0.1, 0.1, 0.1])),
    "arms": (_arms, np.array([0.4, 0.0, 0.3, 0.0, 0.0, 0.0]), np.array([0.05, 0.05, 0.05, 0.2, 0.2, 0.2])),
}


@pytest.fixture(scope="module", params=list(MECHANISMS))
def reachable(request, rng_module):
    build, centre, spread = MECHANISMS[request.param]
    mechanism = build()
    poses = centre + spread * rng_module.uniform(-1, 1, size=(12, 6))
    kinematics = mechanism.gamma(poses)
    assert kinematics.valid.sum() >= 8, request.param
    return request.param, mechanism, poses[kinematics.valid], kinematics


@pytest.fixture(scope="module")
def rng_module():
    return np.random.default_rng(1214)


def _object_pose_after(mechanism, number, angles, pose, joint, step):
    """The object's pose when joint ``joint`` of chain ``number`` moves by ``step`` and its tip link stays welded to the
    object (arms) or to the ground (legs): forward kinematics only, no Jacobian."""
    chain = mechanism.chains[number]
    rotation, position = rotations(pose[None, 3:])[0], pose[:3]
    tip0, tip_rotation0, _ = chain.tip_in_root(angles)
    moved = angles.copy()
    moved[joint] += step
    tip1, tip_rotation1, _ = chain.tip_in_root(moved)
    base = chain.base
    if chain.mount == "ground":  # object = tip ∘ (tip⁻¹ object), with the tip in the world
        world0 = (base[:3, :3] @ tip_rotation0, base[:3, 3] + base[:3, :3] @ tip0)
        world1 = (base[:3, :3] @ tip_rotation1, base[:3, 3] + base[:3, :3] @ tip1)
        relative_rotation = world0[0].T @ rotation
        relative_position = world0[0].T @ (position - world0[1])
        return world1[0] @ relative_rotation, world1[1] + world1[0] @ relative_position
    # a leg: the foot link stays put in the world; body = foot_world ∘ (body→foot)⁻¹
    root_rotation0 = rotation @ base[:3, :3]
    foot_rotation = root_rotation0 @ tip_rotation0
    foot_position = position + rotation @ base[:3, 3] + root_rotation0 @ tip0
    new_root_rotation = foot_rotation @ tip_rotation1.T
    new_root_position = foot_position - new_root_rotation @ tip1
    new_rotation = new_root_rotation @ base[:3, :3].T
    return new_rotation, new_root_position - new_rotation @ base[:3, 3]


def _log(rotation):
    angle = np.arccos(np.clip((np.trace(rotation) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return np.zeros(3)
    return (
        angle
        / (2 * np.sin(angle))
        * np.array([rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0], rotation[1, 0] - rotation[0, 1]])
    )


def test_chain_jacobians_are_finite_differences_of_the_forward_kinematics(reachable):
    _, mechanism, poses, kinematics = reachable
    offsets = np.cumsum([0] + [len(chain.joints) for chain in mechanism.chains])
    step = 1e-6
    for point in range(min(4, len(poses))):
        pose = poses[point]
        for number, chain in enumerate(mechanism.chains):
            angles = kinematics.angles[kinematics.valid][point, offsets[number] : offsets[number + 1]]
            jacobian = kinematics.chain_jacobians[kinematics.valid][point, number]
            for joint in range(len(chain.actuated)):
                ahead = _object_pose_after(mechanism, number, angles, pose, joint, step)
                behind = _object_pose_after(mechanism, number, angles, pose, joint, -step)
                velocity = (ahead[1] - behind[1]) / (2 * step)
                omega = _log(ahead[0] @ behind[0].T) / (2 * step)
                np.testing.assert_allclose(jacobian[:, joint], np.concatenate([velocity, omega]), atol=1e-6, err_msg=chain.name)


def test_gamma_rows_invert_the_chain_jacobians_and_balance_by_virtual_work(reachable, rng_module):
    _, mechanism, _, kinematics = reachable
    gamma = kinematics.gamma[kinematics.valid]
    jacobians = kinematics.chain_jacobians[kinematics.valid]
    start = 0
    for number, chain in enumerate(mechanism.chains):
        rows = gamma[:, start : start + len(chain.actuated)]
        inverse = np.linalg.inv(jacobians[:, number])[:, : len(chain.actuated)]
        np.testing.assert_allclose(rows, inverse, rtol=1e-9, atol=1e-9)
        start += len(chain.actuated)
    # a twist t moves the actuated joints by Γ t; power τ·(Γ t) equals (Γᵀτ)·t for every τ
    twist = rng_module.normal(size=6)
    torques = rng_module.normal(size=mechanism.n_actuators)
    assert np.allclose(np.einsum("nrd,d,r->n", gamma, twist, torques), np.einsum("nrd,r,d->n", gamma, torques, twist))


def test_inverse_kinematics_then_forward_kinematics_returns_the_poses(reachable):
    _, mechanism, poses, kinematics = reachable
    fitted, residual = mechanism.poses_of(kinematics.angles[kinematics.valid])
    assert residual.max() <= 1e-9
    np.testing.assert_allclose(fitted, poses, atol=1e-9)
    again = mechanism.gamma_at(kinematics.angles[kinematics.valid])
    np.testing.assert_allclose(again.gamma, kinematics.gamma[kinematics.valid], rtol=1e-7, atol=1e-7)


def test_inverse_kinematics_respects_the_joint_limits(reachable):
    _, mechanism, _, kinematics = reachable
    offsets = np.cumsum([0] + [len(chain.joints) for chain in mechanism.chains])
    for number, chain in enumerate(mechanism.chains):
        low, high = chain.limits
        angles = kinematics.angles[kinematics.valid][:, offsets[number] : offsets[number + 1]]
        assert (angles >= low - 1e-12).all() and (angles <= high + 1e-12).all()


PLANAR_ARM = """<robot name="planar2r">
  <link name="base"/><link name="upper"/><link name="lower"/><link name="slider"/><link name="tip"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-10" upper="10" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/><origin xyz="{l1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-10" upper="10" effort="1" velocity="1"/></joint>
  <joint name="lift" type="prismatic"><parent link="lower"/><child link="slider"/><origin xyz="{l2} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="slider"/><child link="tip"/></joint>
</robot>"""


def test_the_planar_dual_arm_built_in_3d_gives_todays_gamma_in_its_planar_rows(tmp_path):
    """Each arm: two revolute joints about z, then a passive prismatic joint along z (so that with the point contact's
    three passive rotations the chain is square); Γ's (vx, vy) columns are eq. (13)'s, and the others vanish."""
    planar = DualArm2R.paper()
    chains = []
    for number, (base, lengths) in enumerate(
        ((planar.chains[0].base, planar.lengths[:2]), (planar.chains[1].base, planar.lengths[2:]))
    ):
        path = tmp_path / f"arm{number}.urdf"
        path.write_text(PLANAR_ARM.format(l1=lengths[0], l2=lengths[1]))
        chains.append(
            SpatialChain(
                str(path), _placement(translation=(*base, 0.0)), "tip", ("shoulder", "elbow"), "point", name=f"arm{number}"
            )
        )
    spatial = SpatialMechanism(chains, name="dual arm in 3-D")
    points = np.array([[0.3, 0.1], [0.5, 0.7], [0.6, -0.2], [-0.4, 0.1]])
    flat = planar.gamma(points)
    angles = np.insert(flat.angles, [2, 4], 0.0, axis=1)  # θ1, θ2, lift = 0, θ3, θ4, lift = 0
    poses = np.concatenate([points, np.zeros((len(points), 4))], axis=1)
    lifted = spatial.gamma_at(angles, poses=poses)
    np.testing.assert_allclose(lifted.gamma[:, :, :2], flat.gamma, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(lifted.gamma[:, :, 2:], 0.0, atol=1e-9)


def test_fit_pose_recovers_a_rigid_motion(rng_module):
    body = rng_module.normal(size=(5, 3))
    rotation = rotations(rng_module.uniform(-1, 1, size=(1, 3)))[0]
    world = body @ rotation.T + np.array([0.3, -0.2, 0.5])
    found, position, residual = fit_pose(body, world)
    np.testing.assert_allclose(found, rotation, atol=1e-12)
    np.testing.assert_allclose(position, [0.3, -0.2, 0.5], atol=1e-12)
    assert residual <= 1e-12


def test_unreachable_poses_are_masked():
    mechanism = _finger_mechanism()
    kinematics = mechanism.gamma(np.array([[0.0, 0.0, 0.06, 0, 0, 0], [0.0, 0.0, 5.0, 0, 0, 0], [np.nan, 0, 0, 0, 0, 0]]))
    assert kinematics.reachable.tolist() == [True, False, False]
    assert np.isnan(kinematics.gamma[1:]).all()


@pytest.mark.parametrize(
    "change, fragment",
    [
        ({"urdf": "no/such/file.urdf"}, "no such file 'no/such/file.urdf'"),
        ({"tip_frame": "no_frame"}, "tip_frame 'no_frame' is not in"),
        ({"rest": (0.0, 0.1)}, "rest must give 3 angles (actuated, then passive); got (0.0, 0.1)"),
        ({"actuated": (*FINGER_JOINTS[:2], "nonexistent")}, "joints ['nonexistent'] are not in"),
        ({"friction": 0.0}, "friction must be a number > 0; got 0.0"),
        ({"friction": -0.3}, "friction must be a number > 0; got -0.3"),
        ({"contact": "glue"}, "contact must be one of ('rigid', 'point', 'soft'); got 'glue'"),
        ({"base": np.ones((4, 4))}, "must be a rotation"),
    ],
)
def test_bad_chains_name_the_value(change, fragment):
    arguments = {
        "urdf": robot_file("finger_edu"),
        "base": np.eye(4),
        "tip_frame": "finger_tip_link",
        "actuated": FINGER_JOINTS,
        "contact": "point",
        "name": "bad",
    }
    arguments.update(change)
    with pytest.raises(ValueError) as caught:
        SpatialChain(**arguments)
    assert fragment in str(caught.value)


@pytest.mark.parametrize("build", [_finger_mechanism, _legs], ids=["fingers", "legs"])
def test_the_closed_form_inverse_kinematics_finds_every_configuration(build, rng_module):
    """Forward kinematics of random angles, then the closed form: the angles are among its candidates, and each
    candidate reaches the target; and it agrees with damped Newton started nearby."""
    from benchmarks.mechanisms.urdf.ik import AbductionPlanarIK, solve_closed_form

    mechanism = build()
    for chain in mechanism.chains:
        solver = AbductionPlanarIK.of(chain)
        assert solver is not None, chain.name
        low, high = chain.limits
        for _ in range(30):
            angles = rng_module.uniform(np.maximum(low, -2.5), np.minimum(high, 2.5))
            target = chain.tip_in_root(angles)[0]
            candidates = solver.candidates(target)
            assert min(np.abs(candidate - angles).max() for candidate in candidates) <= 1e-8
            assert max(np.abs(chain.tip_in_root(candidate)[0] - target).max() for candidate in candidates) <= 1e-12
            chosen = solve_closed_form(chain, solver, target, angles + 0.01)
            newton = solve_newton(chain, target, None, angles + 0.01)
            if abs(angles[2]) < 0.05:  # a nearly straight knee: its mirror branch is about as near the start
                assert np.abs(chain.tip_in_root(chosen)[0] - target).max() <= 1e-9
                continue
            np.testing.assert_allclose(chosen, angles, atol=1e-8)
            if newton is not None:
                np.testing.assert_allclose(newton, chosen, atol=1e-7)


def test_arms_with_six_joints_have_no_closed_form_here():
    from benchmarks.mechanisms.urdf.ik import AbductionPlanarIK

    assert all(AbductionPlanarIK.of(chain) is None for chain in _arms().chains)
