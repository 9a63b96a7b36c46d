"""The three spatial mechanisms of the built-in cases, built from the shipped URDFs (:mod:`benchmarks.robots`).

Each function documents its configuration; the torque limits come from
published figures, because the URDFs of ``finger_edu`` and ``solo12`` carry a
placeholder effort of 1000.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from benchmarks.mechanisms.cable_platform import rotations
from benchmarks.mechanisms.spatial import SpatialMechanism
from benchmarks.mechanisms.urdf.chains import SpatialChain
from benchmarks.robots import robot_file

FINGER_JOINTS = ("finger_base_to_upper_joint", "finger_upper_to_middle_joint", "finger_middle_to_lower_joint")
UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")

TRIFINGER_TORQUE = 0.36
"""N·m per joint: the maximum motor torque of the TriFinger fingers (``max_motor_torque`` of the open-dynamic-robot-initiative
``trifinger_simulation`` SimFinger; Wüthrich et al., "TriFinger: An Open-Source Robot for Learning Dexterity", CoRL 2020)."""

SOLO12_TORQUE = 2.7
"""N·m per joint: Solo's actuator module peaks at 2.7 N·m (Grimminger et al., "An Open Torque-Controlled Modular Robot
Architecture for Legged Locomotion Research", IEEE RA-L 5(2), 2020)."""

UR5_TORQUE = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
"""N·m: the UR5's joint torque limits as its URDF (``ur_description``) and Universal Robots' data give them."""

CUBE_HALF_SIDE = 0.0325
"""The TriFinger cube: 65 mm a side, 94 g (the Real Robot Challenge cube)."""
CUBE_MASS = 0.094
CUBE_INERTIA = np.eye(3) * CUBE_MASS * (2 * CUBE_HALF_SIDE) ** 2 / 6
"""About its centre: a uniform cube's m s²/6 on every axis."""

SOLO12_MASS = 2.5
"""kg, Solo12's total mass (its URDF's links): the body's 1.16 kg and the legs' 1.34 kg. With the chains' weight, the
body's share is the object's and each leg's own weight is carried through its foot; without it, the legs are massless
and the body carries all 2.5 kg."""
SOLO12_FEET = {"FL": (0.1946, 0.147), "FR": (0.1946, -0.147), "HL": (-0.1946, 0.147), "HR": (-0.1946, -0.147)}
"""The feet's ground points (m): below the hips at the standing pose, HFE = ±0.8 rad, KFE = ∓1.6 rad."""

BOX_MASS = 3.0
BOX_HALF_WIDTH = 0.1


def _placement(rotation: np.ndarray | None = None, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3] = np.eye(3) if rotation is None else rotation
    matrix[:3, 3] = translation
    return matrix


def _rz(angle: float) -> np.ndarray:
    return rotations(np.array([[0.0, 0.0, angle]]))[0]


TRIFINGER_MOUNT_RADIUS = 0.0455
"""m: each finger's base sits this far from the arena's centre, turned by −(0°, 120°, 240°) about the vertical, as the
TriFinger Edu is assembled (``distance_to_center`` = −(``offset_x_base_to_front`` + 0.02) of
open-dynamic-robot-initiative/robot_properties_fingers, ``xacro/edu/trifingeredu.urdf.xacro``); the finger_edu URDF's
root is the arena floor, from which its upper joint hangs at 0.283 m (the xacro's ``distance_to_ground``)."""


def trifinger(friction: float = 0.5, min_normal: float = 0.05, *, chain_weight: bool = True) -> SpatialMechanism:
    """Three ``finger_edu`` fingers hanging from the upper frame, as on the real TriFinger Edu, holding the cube by point
    contacts; with their own weight by default (g(q) from the URDF's links: about 0.12 N·m of the 0.36 N·m limit).

    The fingers are placed by :data:`TRIFINGER_MOUNT_RADIUS` at −0°, −120° and −240°, the whole arrangement turned
    about the vertical so that finger 0's rest posture points its tip at the cube's +x face (a cube can be set down at
    any yaw). Finger 0 touches the +x face, fingers 1 and 2 the +y and −y faces where the lines from the centre at 120°
    and 240° cross them; the normals are the faces' inward normals. The reference point is the cube's centre.
    """
    half = CUBE_HALF_SIDE
    offset = half / np.sqrt(3.0)  # where the 120° line meets the ±y face
    contacts = [
        ((half, 0.0, 0.0), (-1.0, 0.0, 0.0)),
        ((-offset, half, 0.0), (0.0, -1.0, 0.0)),
        ((-offset, -half, 0.0), (0.0, 1.0, 0.0)),
    ]
    rest = (0.0, 0.7, -1.4)
    chains = []
    for number, (point, normal) in enumerate(contacts):
        mount = -np.radians(120.0 * number)
        base = _placement(_rz(mount), -TRIFINGER_MOUNT_RADIUS * np.array([np.cos(mount), np.sin(mount), 0.0]))
        chains.append(
            SpatialChain(
                robot_file("finger_edu"), base, "finger_tip_link", FINGER_JOINTS, "point", contact_point=point, normal=normal,
                friction=friction, min_normal=min_normal, rest=rest, name=f"finger{number}",
            )
        )  # fmt: skip
    tip = chains[0].base[:3, :3] @ chains[0].tip_in_root(np.array(rest))[0] + chains[0].base[:3, 3]
    turn = _placement(_rz(-np.arctan2(tip[1], tip[0])))
    chains = [dataclasses.replace(chain, base=turn @ chain.base) for chain in chains]
    return SpatialMechanism(
        chains, name="TriFinger holding a cube", mass=CUBE_MASS, reference="the cube's centre", chain_weight=chain_weight,
        inertia=CUBE_INERTIA,
    )  # fmt: skip


def solo12(friction: float = 0.6, min_normal: float = 0.5, *, chain_weight: bool = True) -> SpatialMechanism:
    """Solo12 standing on its four feet: each leg's root rides on the body, its foot stands on the ground (z = 0).

    The feet stay at :data:`SOLO12_FEET`; the ground's normal is +z. The reference point is the body's origin.
    """
    chains = []
    for leg, (x, y) in SOLO12_FEET.items():
        knee = 1.0 if leg.startswith("F") else -1.0
        chains.append(
            SpatialChain(
                robot_file("solo12"), np.eye(4), f"{leg}_FOOT", (f"{leg}_HAA", f"{leg}_HFE", f"{leg}_KFE"), "point",
                mount="object", contact_point=(x, y, 0.0), friction=friction, min_normal=min_normal,
                rest=(0.0, 0.8 * knee, -1.6 * knee), name=leg,
            )
        )  # fmt: skip
    body = chains[0].model.inertias[0]  # the URDF's root link, the body
    mass, centre = (body.mass, body.lever.copy()) if chain_weight else (SOLO12_MASS, np.zeros(3))
    return SpatialMechanism(
        chains, name="Solo12 standing", mass=mass, centre_of_mass=centre, reference="the body's origin",
        chain_weight=chain_weight,
    )  # fmt: skip


def dual_ur5(*, chain_weight: bool = True, grasp: str = "weld", friction: float = 0.6, torsion: float = 0.01) -> SpatialMechanism:
    """Two UR5 arms, bases 0.9 m apart on the y axis facing each other, holding a box by its ±y faces.

    Each tool flange (``tool0``) meets the middle of a face, its z axis into the box. ``grasp = "weld"`` (default)
    welds it there: the flanges may pull and shear without limit, as if bolted. ``grasp = "friction"`` says what
    pressing two flat flanges on a box really is: soft-finger contacts at the faces (friction ``friction``, torsion
    ``torsion`` m), each arm then free to turn its flange about the face's tangents (two self-motions each). The
    reference point is the box's centre.
    """
    if grasp not in ("weld", "friction"):
        raise ValueError(f"grasp must be 'weld' or 'friction'; got {grasp!r}")
    tool_in = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    chains = []
    for number, (side, yaw) in enumerate(((-1.0, 0.0), (1.0, np.pi))):
        grip = rotations(np.array([[side * np.pi / 2, 0.0, 0.0]]))[0] @ tool_in
        contact = {"contact": "rigid"} if grasp == "weld" else {
            "contact": "soft", "normal": (0.0, -side, 0.0), "friction": friction, "torsion": torsion,
        }  # fmt: skip
        chains.append(
            SpatialChain(
                robot_file("ur5_robot"), _placement(_rz(yaw), (0.0, 0.45 * side, 0.0)), "tool0", UR5_JOINTS,
                contact_point=(0.0, BOX_HALF_WIDTH * side, 0.0), contact_rotation=grip,
                rest=(1.5, -1.2, 1.5, -1.8, -1.57, 0.0), name=f"arm{number + 1}", **contact,
            )
        )  # fmt: skip
    return SpatialMechanism(
        chains, name="two UR5 arms holding a box", mass=BOX_MASS, reference="the box's centre", chain_weight=chain_weight
    )


PANDA_JOINTS = tuple(f"panda_joint{k}" for k in range(1, 8))
PANDA_TORQUE = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
"""N·m: the Franka Emika Panda's joint torque limits, as its URDF (``franka_description``) and Franka's datasheet give
them."""

PANDA_REST = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
"""The rest posture the inverse kinematics starts from and pulls toward (rad): Franka's "ready" pose, hand down."""

PANDA_BOX_MASS = 2.0
"""kg: a box within the pair's payload (3 kg each)."""
PANDA_BOX_INERTIA = np.diag([0.2**2 + 0.1**2, 0.2**2 + 0.1**2, 0.2**2 + 0.2**2]) * PANDA_BOX_MASS / 12
"""About its centre: a uniform box 0.2 m (x) × 0.2 m (y, between the handles' ±0.1 m) × 0.1 m tall (our choice)."""


PANDA_BASE_HALF_DISTANCE = 0.5
PANDA_HANDLE_HEIGHT = 0.05
"""m: the hands hold the box on its top face, this far above its centre, at y = ±:data:`BOX_HALF_WIDTH`."""


def dual_panda(*, chain_weight: bool = True) -> SpatialMechanism:
    """Two Franka Panda arms (7 joints each), bases 1 m apart on the y axis facing each other, holding a box rigidly
    from above by two handles on its top face, each hand's tool centre point (``panda_hand_tcp``) pointing down and
    its fingers across the box.

    A top grasp keeps the arms in the posture they are built for (a hand pointing forward and level needs joint 6 at
    its lower stop). A 7-joint arm on a rigid grasp has one self-motion: Γ is 14 × 8
    (:mod:`benchmarks.mechanisms.urdf.statics`), and the inverse kinematics resolves it toward :data:`PANDA_REST`
    (:func:`~benchmarks.mechanisms.urdf.ik.solve_newton`).
    """
    chains = []
    for number, side in enumerate((-1.0, 1.0)):
        down = np.array([0.0, 0.0, -1.0])  # the hand's z axis
        across = np.array([0.0, -side, 0.0])  # the hand's x axis, toward the other arm
        grip = np.column_stack([across, np.cross(down, across), down])
        chains.append(
            SpatialChain(
                robot_file("panda"), _placement(_rz(-side * np.pi / 2), (0.0, PANDA_BASE_HALF_DISTANCE * side, 0.0)),
                "panda_hand_tcp", PANDA_JOINTS, "rigid",
                contact_point=(0.0, BOX_HALF_WIDTH * side, PANDA_HANDLE_HEIGHT), contact_rotation=grip,
                rest=PANDA_REST, name=f"panda{number + 1}",
            )
        )  # fmt: skip
    return SpatialMechanism(
        chains, name="two Panda arms holding a box", mass=PANDA_BOX_MASS, reference="the box's centre", chain_weight=chain_weight,
        inertia=PANDA_BOX_INERTIA,
    )  # fmt: skip


ALLEGRO_TORQUE = 0.7
"""N·m per joint: the Allegro Hand V4's joint torque (Wonik Robotics' specifications); its URDF carries 15."""

ALLEGRO_FINGERS = {"index": 0, "middle": 4, "ring": 8, "thumb": 12}
"""The first joint's number of each finger (``joint_<k>.0`` … ``joint_<k+3>.0``, tip ``link_<k+3>.0_tip``)."""

ALLEGRO_GRASP = {"index": (0.0, 0.6, 0.6, 0.6), "middle": (0.0, 0.6, 0.6, 0.6), "ring": (0.0, 0.6, 0.6, 0.6),
                 "thumb": (1.2, 0.3, 0.5, 0.6)}  # fmt: skip
"""The grasp posture (rad) that places the contacts: the three fingers half curled, the thumb opposed."""

ALLEGRO_BALL_MASS = 0.1


ALLEGRO_TORSION = 0.004
"""m: the soft fingertips' torsional friction, γ of |m_n| ≤ γ f_n: about μ times a contact patch of 5 mm radius (rubber
tips of 15 mm radius pressed by a few newtons; our estimate, after Kao and Cutkosky 1992)."""


def allegro_hand(
    friction: float = 0.8,
    min_normal: float = 0.1,
    *,
    chain_weight: bool = True,
    contact: str = "point",
    squeeze: float = 0.0,
    friction_margin: float = 0.0,
) -> SpatialMechanism:
    """A right Allegro hand, palm down 0.3 m above the table and fingers forward, holding a 100 g object by its four
    fingertips (4 joints each, point contacts, friction 0.8 of rubber tips).

    The contacts are where the fingertips are in :data:`ALLEGRO_GRASP`, and each contact's normal points from the
    fingertip to their centroid, the object's centre and reference point: a roughly round object the size of the
    grasp. A 4-joint finger on a point contact has one self-motion: Γ is 16 × 10. With ``contact = "soft"`` each
    fingertip also holds a moment about its normal (:data:`ALLEGRO_TORSION`): 4 joints for 4 contact constraints, Γ
    16 × 6. ``squeeze`` (N) and ``friction_margin`` tighten every contact (:class:`SpatialMechanism`).
    """
    palm_down = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # hand x down, y left, z forward
    base = _placement(palm_down, (0.0, 0.0, 0.3))
    urdf = robot_file("allegro_right_hand")
    probes = []
    for finger, first in ALLEGRO_FINGERS.items():
        joints = tuple(f"joint_{first + k}.0" for k in range(4))
        probes.append(SpatialChain(urdf, base, f"link_{first + 3}.0_tip", joints, contact, torsion=ALLEGRO_TORSION, name=finger))
    tips = np.array([base[:3, :3] @ chain.tip_in_root(np.array(ALLEGRO_GRASP[chain.name]))[0] + base[:3, 3] for chain in probes])
    centre = tips.mean(axis=0)
    chains = []
    for chain, tip in zip(probes, tips):
        chains.append(
            dataclasses.replace(
                chain, contact_point=tip - centre, normal=(centre - tip) / np.linalg.norm(centre - tip), friction=friction,
                min_normal=min_normal, rest=ALLEGRO_GRASP[chain.name],
            )
        )  # fmt: skip
    mechanism = SpatialMechanism(
        chains, name="Allegro hand holding an object" + (" with soft fingertips" if contact == "soft" else ""),
        mass=ALLEGRO_BALL_MASS, reference="the object's centre", chain_weight=chain_weight, squeeze=squeeze,
        friction_margin=friction_margin, inertia=np.eye(3) * 0.4 * ALLEGRO_BALL_MASS * 0.04**2,
    )  # fmt: skip
    mechanism.grasp_centre = centre
    return mechanism
