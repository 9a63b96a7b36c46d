"""The three spatial mechanisms of the built-in cases, built from the shipped URDFs (:mod:`benchmarks.robots`).

Each function documents its configuration; the torque limits come from
published figures, because the URDFs of ``finger_edu`` and ``solo12`` carry a
placeholder effort of 1000.
"""

from __future__ import annotations

import numpy as np

from benchmarks.mechanisms.cable_platform import rotations
from benchmarks.mechanisms.spatial import SpatialMechanism
from benchmarks.mechanisms.spatial_chains import SpatialChain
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

SOLO12_MASS = 2.5
"""kg, Solo12's total mass, carried by the legs (the legs themselves are taken as massless)."""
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


def trifinger(friction: float = 0.5, min_normal: float = 0.05, *, chain_weight: bool = True) -> SpatialMechanism:
    """Three ``finger_edu`` fingers at 0°, 120° and 240° holding the cube at its centre by point contacts.

    The fingers' roots are 0.15 m from the arena's centre, each turned to face it (as on the TriFinger platform).
    Finger 0 touches the +x face, fingers 1 and 2 the +y and −y faces where the lines from the centre at 120° and
    240° cross them; the normals are the faces' inward normals. The reference point is the cube's centre.
    """
    half = CUBE_HALF_SIDE
    offset = half / np.sqrt(3.0)  # where the 120° line meets the ±y face
    contacts = [
        ((half, 0.0, 0.0), (-1.0, 0.0, 0.0)),
        ((-offset, half, 0.0), (0.0, -1.0, 0.0)),
        ((-offset, -half, 0.0), (0.0, 1.0, 0.0)),
    ]
    chains = []
    for number, (point, normal) in enumerate(contacts):
        angle = np.arctan2(point[1], point[0])
        base = _placement(_rz(angle - np.pi / 2), 0.15 * np.array([np.cos(angle), np.sin(angle), 0.0]))
        chains.append(
            SpatialChain(
                robot_file("finger_edu"), base, "finger_tip_link", FINGER_JOINTS, "point", contact_point=point, normal=normal,
                friction=friction, min_normal=min_normal, rest=(0.0, 0.7, -1.4), name=f"finger{number}",
            )
        )  # fmt: skip
    return SpatialMechanism(
        chains, name="TriFinger holding a cube", mass=CUBE_MASS, reference="the cube's centre", chain_weight=chain_weight
    )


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
    return SpatialMechanism(
        chains, name="Solo12 standing", mass=SOLO12_MASS, reference="the body's origin", chain_weight=chain_weight
    )


def dual_ur5(*, chain_weight: bool = True) -> SpatialMechanism:
    """Two UR5 arms, bases 0.9 m apart on the y axis facing each other, holding a box rigidly by its ±y faces.

    Each tool flange (``tool0``) is welded to the middle of a face, its z axis into the box. The reference point is
    the box's centre.
    """
    tool_in = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    chains = []
    for number, (side, yaw) in enumerate(((-1.0, 0.0), (1.0, np.pi))):
        grip = rotations(np.array([[side * np.pi / 2, 0.0, 0.0]]))[0] @ tool_in
        chains.append(
            SpatialChain(
                robot_file("ur5_robot"), _placement(_rz(yaw), (0.0, 0.45 * side, 0.0)), "tool0", UR5_JOINTS, "rigid",
                contact_point=(0.0, BOX_HALF_WIDTH * side, 0.0), contact_rotation=grip,
                rest=(1.5, -1.2, 1.5, -1.8, -1.57, 0.0), name=f"arm{number + 1}",
            )
        )  # fmt: skip
    return SpatialMechanism(
        chains, name="two UR5 arms holding a box", mass=BOX_MASS, reference="the box's centre", chain_weight=chain_weight
    )
