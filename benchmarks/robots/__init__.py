"""URDF models shipped with the suite (kinematics only), from example-robot-data; see SOURCES.md and LICENSE here.

We ship the files we use instead of depending on the example-robot-data wheel, which carries about 400 MB of
meshes that a kinematic model never reads.
"""

from __future__ import annotations

from pathlib import Path

ROBOTS = {
    "finger_edu": "finger_edu.urdf",
    "solo12": "solo12.urdf",
    "ur5_robot": "ur5_robot.urdf",
    "panda": "panda.urdf",
    "allegro_right_hand": "allegro_right_hand.urdf",
    "solo8": "solo8.urdf",
}
"""The shipped models, by name."""


def robot_file(name: str) -> str:
    """The path of a shipped URDF model (a key of :data:`ROBOTS`)."""
    if name not in ROBOTS:
        raise ValueError(f"no shipped robot model {name!r}; there are {', '.join(ROBOTS)}")
    return str(Path(__file__).with_name(ROBOTS[name]))
