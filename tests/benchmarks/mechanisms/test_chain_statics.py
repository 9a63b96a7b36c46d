"""Chains of any length and the chains' own weight (issue 34), checked against statics recomputed with Pinocchio.

The independent check does not use the mechanism's Γ, its right-hand side or its gravity code: for each chain it asks
Pinocchio for the joint torques of gravity (``rnea`` at rest) and the tip's Jacobian, solves the chain's own statics
Jᵀ f = τ − g for the contact wrench f, moves every f to the reference point and sums them; the sum must be the wrench
the case asks for (for legs, the whole robot's weight, from Pinocchio's centre of mass of every link).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

import distributors
from benchmarks.mechanisms.cable_platform import rotations
from benchmarks.mechanisms.spatial import GRAVITY
from benchmarks.mechanisms.urdf.robots import allegro_hand, dual_panda, dual_ur5, solo12, trifinger
from benchmarks.mechanisms.urdf.statics import chain_statics
from benchmarks.suite.case_files import load_case_file
from benchmarks.suite.schedules import ContactSchedule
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
        expected = _expected_sum(mechanism, pose, load, task[index], full_q)
        np.testing.assert_allclose(total, expected, atol=1e-9 * scale)


def _lifted_cases():
    """(mechanism, poses, schedule, s, task) with chains of more than 6 joints and one chain lifted at some points."""
    from benchmarks.suite.cases import get_case

    regrasp = get_case("allegro-regrasp-path").every(2)
    panda, poses = dual_panda(), POSES["dual_panda"]
    release = ContactSchedule(((), ((0.5, 1.0),)), 0.0)  # arm 2 lifted at s = 1, the second pose
    load = np.array([0.3, -0.2, 0.1, 0.01, 0.02, -0.01])
    return {
        "allegro-regrasp": (regrasp.mechanism, regrasp.points, regrasp.schedule, regrasp.parameter, regrasp.task_wrench(1)),
        "dual-panda-release": (panda, poses, release, np.array([0.0, 1.0]), load + panda.weight_wrench(poses)),
    }


@pytest.mark.parametrize("name", ["allegro-regrasp", "dual-panda-release"])
def test_a_lifted_chain_of_more_than_six_joints_leaves_the_closed_chain(name):
    """4-joint fingers (Γ 16 × 10) and 7-joint arms (Γ 14 × 8): with a chain lifted, Γ keeps its rank d, the chain's
    rows are zero in the object's columns and keep its self-motion column; min-norm's answer with the lifted chain's
    torques set to its g(q) (as the runner writes them) satisfies Γᵀτ = ŵ; and by Pinocchio's own statics the lifted
    chain exerts nothing on the object while the others balance the task wrench alone."""
    mechanism, poses, schedule, s, task = _lifted_cases()[name]
    raw = mechanism.gamma(poses, ordered=True)
    widths = mechanism.chain_widths
    actuated = [len(chain.actuated) for chain in mechanism.chains]
    kinematics = schedule.kinematics(raw, actuated, s, widths)
    lifted_at = np.flatnonzero(~schedule.contact(s).all(axis=1))
    assert len(lifted_at) >= 1 and kinematics.valid.all()
    d = 6 + sum(width - 6 for width in widths)
    assert kinematics.gamma.shape[2] == d
    supplied = kinematics.supplied(task)
    result = distributors.get("min-norm").distribute(kinematics.gamma, supplied)
    assert result.ok.all()
    where, held = schedule.lifted_torques(raw, actuated, s)
    torques = np.where(where, held, result.torques)
    residual = np.einsum("nrd,nr->nd", kinematics.gamma, torques) - supplied
    assert np.abs(residual).max() <= 1e-9 * (np.abs(torques).max() + np.abs(supplied).max())
    starts = np.cumsum([0, *actuated])
    for index in lifted_at:
        assert np.linalg.matrix_rank(kinematics.gamma[index]) == d
        chain = int(np.flatnonzero(~schedule.contact(s)[index])[0])
        rows = slice(starts[chain], starts[chain + 1])
        assert np.all(kinematics.gamma[index, rows, :6] == 0)
        column = 6 + sum(width - 6 for width in widths[:chain])
        assert np.abs(kinematics.gamma[index, rows, column]).max() > 0  # its self-motion stays its own
        others = np.r_[: starts[chain], starts[chain + 1] : starts[-1]]
        assert np.all(kinematics.gamma[index, others, column] == 0)
        total, statics_residual, gravity, full_q = _independent_sum(mechanism, raw, torques[index], index, poses[index])
        scale = np.abs(torques[index]).max() + np.abs(task[index]).max()
        assert statics_residual <= 1e-9 * scale
        np.testing.assert_allclose(held[index, rows], gravity[rows], rtol=1e-10, atol=1e-12)  # τ = g: its wrench is 0
        np.testing.assert_allclose(total, task[index], atol=1e-9 * scale)


def test_a_schedule_on_chains_of_fewer_than_six_joints_is_refused_by_name():
    """Soft fingertips on TriFinger's 3-joint fingers (5 joints each) carry their torsion by structure: lifting one
    would change d along the path, so a case and the schedule's statics refuse it, naming the chains."""
    import dataclasses

    from benchmarks.mechanisms.spatial import SpatialMechanism
    from benchmarks.suite.case import Case

    point = trifinger()
    chains = [dataclasses.replace(chain, contact="soft", torsion=0.004) for chain in point.chains]
    soft = SpatialMechanism(chains, name="TriFinger with soft fingertips", mass=0.094, reference="the cube's centre")
    assert soft.chain_widths == (5, 5, 5)
    schedule = ContactSchedule((((0.4, 0.6),), (), ()), 0.1)
    poses, s = np.zeros((2, 6)), np.array([0.0, 0.5])
    poses[:, 2] = 0.06
    with pytest.raises(ValueError, match=r"chains \['finger0', 'finger1', 'finger2'\] have fewer than 6 joints"):
        Case("soft-regrasp", "", soft, poses, "path", np.zeros((1, 6)), ["w"], -np.ones(9), np.ones(9), parameter=s,
             schedule=schedule)  # fmt: skip
    with pytest.raises(ValueError, match=r"chains \[1, 2, 3\] have fewer than 6 joints \(n_i = \[5, 5, 5\]\)"):
        schedule.kinematics(point.gamma(poses, ordered=True), [3, 3, 3], s, soft.chain_widths)


def _expected_sum(mechanism, pose, load, task, full_q):
    """What the chains' wrenches must sum to: the task wrench, or for legs the load and the whole robot's weight (the
    ground carries the legs' weight too), from every link's centre of mass by Pinocchio."""
    legs = [chain for chain in mechanism.chains if chain.mount == "object"]
    if not legs:
        return task
    model = pin.buildModelFromUrdf(legs[0].urdf)
    data = model.createData()
    body = model.inertias[0]  # the root link, which Pinocchio's centre of mass leaves to the universe
    moving = pin.centerOfMass(model, data, full_q[legs[0].urdf])
    robot_mass = body.mass + data.mass[0]
    centre = (body.mass * body.lever + data.mass[0] * moving) / robot_mass
    rotation = rotations(pose[None, 3:])[0]
    force = -robot_mass * GRAVITY
    return load + np.concatenate([force, np.cross(rotation @ centre, force)])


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
        parameters = {{ mass = 1.43315091, chains = [{", ".join(legs)}] }}
        path = {{ start = [0.0, 0.0, {height!r}, 0.0, 0.0, 0.0], end = [0.02, 0.0, {height - 0.02!r}, 0.0, 0.05, 0.0], points = 5 }}
        loads = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
        weight = true
        lower = -2.7
        upper = 2.7
        """
    )


def test_two_joint_legs_run_from_a_case_file(tmp_path):
    """Solo8's legs have 2 joints: a share of each foot's force is carried by the leg's structure, so Γ has fewer
    columns than 6 and the contact forces depend on the load (the least-norm structural share). The distributors
    answer at every point, socp within the cones, and by Pinocchio's own statics each foot force balances its leg
    (Jᵀ F = g − τ) and the feet carry the whole robot and the load."""
    path = tmp_path / "solo8.toml"
    path.write_text(_solo8_case_text(), encoding="utf-8")
    (case,) = load_case_file(path)
    mechanism = case.mechanism
    kinematics = mechanism.gamma(case.points, ordered=True)
    assert kinematics.valid.all(), kinematics.reachable
    assert kinematics.gamma.shape[2] < 6 and mechanism.has_contacts and mechanism.cones_depend_on_load
    wrench = case.wrench(0, kinematics=kinematics)
    cones = mechanism.friction_cones(kinematics, case.points, case.task_wrench(0))
    for name in ("min-norm", "qp", "min-max", "mu", "socp"):
        result = distributors.get(name).distribute(kinematics.gamma, wrench, case.lower, case.upper, cones=cones)
        assert result.ok.all(), (name, result.messages)
    forces = cones.forces(result.torques)  # socp's
    model = pin.buildModelFromUrdf(mechanism.chains[0].urdf)
    data = model.createData()
    for index, pose in enumerate(case.points):
        rotation = rotations(pose[None, 3:])[0]
        q, total = pin.neutral(model), np.zeros(6)
        offset = 0
        for chain in mechanism.chains:
            for name, angle in zip(chain.joints, kinematics.angles[index, offset : offset + len(chain.joints)]):
                q[model.joints[model.getJointId(name)].idx_q] = angle
            offset += len(chain.joints)
        model.gravity.linear = rotation.T @ GRAVITY
        gravity = pin.rnea(model, data, q, np.zeros(model.nv), np.zeros(model.nv))
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        start = 0
        for slot, chain in enumerate(mechanism.chains):
            frame = model.getFrameId(chain.tip_frame)
            columns = [model.joints[model.getJointId(name)].idx_v for name in chain.joints]
            jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3, columns]
            torques = result.torques[index, start : start + len(chain.actuated)]
            start += len(chain.actuated)
            foot = rotation.T @ forces[index, slot]  # in the body's axes, the model's root
            np.testing.assert_allclose(-jacobian.T @ foot, torques - gravity[columns], atol=1e-9)
            lever = rotation @ data.oMf[frame].translation
            total += np.concatenate([forces[index, slot], np.cross(lever, forces[index, slot])])
        body = model.inertias[0]
        moving = pin.centerOfMass(model, data, q)
        mass = body.mass + data.mass[0]
        centre = rotation @ ((body.mass * body.lever + data.mass[0] * moving) / mass)
        weight = -mass * GRAVITY
        np.testing.assert_allclose(total, case.loads[0] + np.concatenate([weight, np.cross(centre, weight)]), atol=1e-9)


# --- robots the suite does not ship, from case files (tests/benchmarks/mechanisms/robots) ---------------------------

OTHER_ROBOTS = Path(__file__).with_name("robots")


def _placement_text(matrix: np.ndarray) -> str:
    return "[" + ", ".join("[" + ", ".join(repr(float(value)) for value in row) + "]" for row in matrix) + "]"


def _tip_in_world(urdf: str, frame: str, joints: dict[str, float], base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where a tip frame is, world axes, with the URDF's root at ``base`` and the named joints at their angles."""
    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    q = pin.neutral(model)
    for name, angle in joints.items():
        q[model.joints[model.getJointId(name)].idx_q] = angle
    pin.framesForwardKinematics(model, data, q)
    placement = data.oMf[model.getFrameId(frame)]
    return base[:3, :3] @ placement.translation + base[:3, 3], base[:3, :3] @ placement.rotation


def _case_file(
    tmp_path, name: str, chains: list[str], mass, start, end, limit: float | None = None, centre=(0.0, 0.0, 0.0)
) -> Path:
    limits = "" if limit is None else f"lower = {-limit}\nupper = {limit}\n"
    text = (
        f'[[case]]\nname = "{name}"\nmechanism = "urdf-chains"\n'
        f"parameters = {{ mass = {float(mass)!r}, centre_of_mass = {[float(x) for x in centre]}, "
        f"chains = [{', '.join(chains)}] }}\n"
        f"path = {{ start = {list(map(float, start))}, end = {list(map(float, end))}, points = 5 }}\n"
        f"loads = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.5, 0.0, 0.0, 0.05]]\nweight = true\n{limits}"
    )
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _go1_case(tmp_path) -> Path:
    """Go1 standing (3-joint legs, point feet): the feet where its standing posture puts them, 0.31 m below the body."""
    urdf = str(OTHER_ROBOTS / "go1.urdf")
    chains = []
    for leg in ("FL", "FR", "RL", "RR"):
        posture = {f"{leg}_hip_joint": 0.0, f"{leg}_thigh_joint": 0.8, f"{leg}_calf_joint": -1.5}
        foot, _ = _tip_in_world(urdf, f"{leg}_foot", posture, np.eye(4))
        chains.append(
            f'{{ urdf = "{urdf}", base = {_placement_text(np.eye(4))}, tip_frame = "{leg}_foot", '
            f'actuated = {list(posture)!r}, contact = "point", mount = "object", '
            f"contact_point = [{float(foot[0])!r}, {float(foot[1])!r}, 0.0], friction = 0.6, min_normal = 1.0, "
            f'rest = {list(posture.values())!r}, name = "{leg}" }}'.replace("'", '"')
        )
    height = 0.3113
    body = pin.buildModelFromUrdf(urdf).inertias[0]  # the trunk: the object the legs carry, with its own centre of mass
    end = (0.02, 0.01, height - 0.02, 0.03, 0.02, 0.05)
    return _case_file(tmp_path, "go1-standing", chains, body.mass, (0, 0, height, 0, 0, 0), end, 23.7, body.lever)


def _xarm7_case(tmp_path) -> Path:
    """Two xArm7 (7 joints each) holding a box from above: the hands where their rest postures put them."""
    urdf = str(OTHER_ROBOTS / "xarm7.urdf")
    rest = [0.0, -0.2, 0.0, 0.9, 0.0, 1.1, 0.0]
    names = [f"joint{k}" for k in range(1, 8)]
    tips, bases = [], []
    for side in (-1.0, 1.0):
        base = np.eye(4)
        angle = -side * np.pi / 2
        base[:2, :2] = [[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]
        base[1, 3] = 0.5 * side
        bases.append(base)
        tips.append(_tip_in_world(urdf, "link_eef", dict(zip(names, rest)), base))
    centre = (tips[0][0] + tips[1][0]) / 2
    chains = []
    for number, (base, (position, rotation)) in enumerate(zip(bases, tips)):
        chains.append(
            f'{{ urdf = "{urdf}", base = {_placement_text(base)}, tip_frame = "link_eef", actuated = {names!r}, '
            f'contact = "rigid", contact_point = {(position - centre).tolist()!r}, '
            f'contact_rotation = {_placement_text(rotation)}, rest = {rest!r}, name = "xarm{number + 1}" }}'.replace("'", '"')
        )
    end = centre + [0.03, 0.0, 0.03]
    return _case_file(tmp_path, "dual-xarm7", chains, 1.0, (*centre, 0, 0, 0), (*end, 0, 0, 0.05), 20.0)


def _left_allegro_case(tmp_path) -> Path:
    """A left Allegro hand (4-joint fingers), upright, holding an object where its grasp posture puts the tips."""
    urdf = str(OTHER_ROBOTS / "allegro_left_hand.urdf")
    fingers = {0: (0.0, 0.6, 0.6, 0.6), 4: (0.0, 0.6, 0.6, 0.6), 8: (0.0, 0.6, 0.6, 0.6), 12: (1.2, 0.3, 0.5, 0.6)}
    tips = {}
    for first, posture in fingers.items():
        joints = {f"joint_{first + k}.0": angle for k, angle in enumerate(posture)}
        tips[first] = (_tip_in_world(urdf, f"link_{first + 3}.0_tip", joints, np.eye(4))[0], joints)
    centre = np.mean([tip for tip, _ in tips.values()], axis=0)
    chains = []
    for first, (tip, joints) in tips.items():
        normal = (centre - tip) / np.linalg.norm(centre - tip)
        chains.append(
            f'{{ urdf = "{urdf}", base = {_placement_text(np.eye(4))}, tip_frame = "link_{first + 3}.0_tip", '
            f'actuated = {list(joints)!r}, contact = "point", contact_point = {(tip - centre).tolist()!r}, '
            f'normal = {normal.tolist()!r}, friction = 0.8, rest = {list(joints.values())!r}, name = "f{first}" }}'.replace(
                "'", '"'
            )
        )
    end = centre + [0.003, 0.0, 0.003]
    return _case_file(tmp_path, "left-allegro", chains, 0.05, (*centre, 0, 0, 0), (*end, 0, 0, 0.02))


@pytest.mark.parametrize(
    ("build", "methods", "shape"),
    [
        (_go1_case, ("qp", "min-norm", "socp", "mu"), (12, 6)),
        (_xarm7_case, ("qp", "min-norm", "min-max", "mu"), (14, 8)),
        (_left_allegro_case, ("qp", "min-norm", "min-max"), (16, 10)),
    ],
)
def test_robots_not_in_the_suite_run_from_their_urdfs(tmp_path, build, methods, shape):
    """A quadruped, a pair of 7-joint arms and a 4-joint-finger hand the suite does not ship, written as case files:
    most points reachable (a pose out of a finger's reach is INVALID, as in a run), every method OK at every reachable
    point, and Pinocchio's own statics balance the load there."""
    (case,) = load_case_file(build(tmp_path))
    mechanism = case.mechanism
    kinematics = mechanism.gamma(case.points, ordered=True)
    valid = kinematics.valid
    assert valid.sum() >= 4 and kinematics.gamma.shape[1:] == shape
    cones = mechanism.friction_cones(kinematics, case.points)
    for load in range(len(case.loads)):
        wrench = case.wrench(load, kinematics=kinematics)
        for name in methods:
            result = distributors.get(name).distribute(kinematics.gamma, wrench, case.lower, case.upper, cones=cones)
            assert result.ok[valid].all() and not result.ok[~valid].any(), (name, load, result.messages)
    result = distributors.get("min-norm").distribute(kinematics.gamma, case.wrench(1, kinematics=kinematics))
    task = case.task_wrench(1)
    for index in np.flatnonzero(valid):
        pose = case.points[index]
        total, residual, gravity, full_q = _independent_sum(mechanism, kinematics, result.torques[index], index, pose)
        scale = np.abs(result.torques[index]).max() + np.abs(task[index]).max()
        assert residual <= 1e-9 * scale
        np.testing.assert_allclose(kinematics.gravity_torques[index], gravity, rtol=1e-10, atol=1e-12)
        expected = _expected_sum(mechanism, pose, case.loads[1], task[index], full_q)
        np.testing.assert_allclose(total, expected, atol=1e-9 * scale)


@pytest.mark.integration
@pytest.mark.parametrize("name", ["dual-panda-box-path", "solo12-stance-path", "trifinger-cube-path", "allegro-grasp-path"])
def test_the_per_point_files_balance_by_pinocchios_statics(tmp_path, name):
    """A run's per-point file alone (τ, g, w) with the angles the mechanism gives its points: g is Pinocchio's, and
    τ − g balances w (for legs, w and the legs' own weight) through each chain's Jacobian."""

    import pandas as pd

    from benchmarks.run.runner import run
    from benchmarks.suite.cases import get_case
    from run_format import RunPaths

    case = get_case(name)
    short = case.every(25)
    outcome = run([short], ["qp"], output_root=tmp_path, run_id="statics", progress=False)
    frame = pd.read_csv(RunPaths(outcome.folder).points(name, "qp"))
    assert len(frame) and (frame["status"] == "OK").all()
    mechanism = short.mechanism
    kinematics = mechanism.gamma(short.points, ordered=True)
    r = mechanism.n_actuators
    for row in frame.itertuples(index=False):
        values = row._asdict()
        index = int(values["point"])
        torques = np.array([values[f"tau_{k + 1}"] for k in range(r)])
        gravity_column = np.array([values[f"g_{k + 1}"] for k in range(r)])
        task = np.array([values[f"w_{k + 1}"] for k in range(6)])
        pose = short.points[index]
        total, residual, gravity, full_q = _independent_sum(mechanism, kinematics, torques, index, pose)
        scale = np.abs(torques).max() + np.abs(task).max()
        np.testing.assert_allclose(gravity_column, gravity, rtol=1e-9, atol=1e-12)
        assert residual <= 1e-8 * scale
        load = short.loads[int(values["load"])]
        np.testing.assert_allclose(total, _expected_sum(mechanism, pose, load, task, full_q), atol=1e-8 * scale)


def test_a_urdf_robots_primary_sets_are_named_by_their_chains_and_joints():
    """TriFinger: actuators 1–3 are finger0's joints 1–3 from the base, 4–6 finger1's, 7–9 finger2's."""
    from benchmarks.suite.cases import get_case

    mechanism = get_case("trifinger-cube-path").mechanism
    assert mechanism.set_name("1,2,4,6,8,9") == "finger0 1,2 · finger1 1,3 · finger2 2,3"
    assert mechanism.set_name("7,8,9") == "finger2 1,2,3"
    assert get_case("paper-vertical").mechanism.set_name("1,3") == "1,3"  # no chain prefixes: the label itself
