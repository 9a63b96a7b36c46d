"""URDF joints handled as they are: a continuous joint is an angle (Pinocchio stores it as cos, sin), and joints the
chains cannot model (several degrees of freedom, mimic couplings) are refused, naming the joint."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks.mechanisms.urdf import robots
from benchmarks.mechanisms.urdf.chains import SpatialChain
from benchmarks.robots import robot_file
from benchmarks.suite.cases import get_case

FINGER = Path(robot_file("finger_edu"))


def _ur5_with_continuous_wrist(tmp_path: Path) -> Path:
    text = Path(robot_file("ur5_robot")).read_text(encoding="utf-8")
    edited = text.replace('<joint name="wrist_3_joint" type="revolute">', '<joint name="wrist_3_joint" type="continuous">', 1)
    assert edited != text
    path = tmp_path / "ur5_robot.urdf"
    path.write_text(edited, encoding="utf-8")
    return path


def test_a_continuous_wrist_gives_the_revolute_wrists_gamma(tmp_path, monkeypatch):
    """The shipped UR5 with wrist_3 made continuous: every path point stays reachable, with the same Γ (the poses keep
    wrist_3 within the revolute joint's ±2π, so the two robots are the same there)."""
    points = get_case("dual-ur5-box-path").points[::10]
    reference = robots.dual_ur5().gamma(points)
    continuous = _ur5_with_continuous_wrist(tmp_path)
    original = robots.robot_file
    monkeypatch.setattr(robots, "robot_file", lambda name: str(continuous) if name == "ur5_robot" else original(name))
    mechanism = robots.dual_ur5()
    assert mechanism.chains[0].urdf == str(continuous)
    low, high = mechanism.chains[0].limits
    assert np.isinf(low[5]) and np.isinf(high[5])  # an angle without limits, not the ±1.01 of its cos and sin slots
    kinematics = mechanism.gamma(points)
    assert kinematics.valid.all() and reference.valid.all()
    np.testing.assert_allclose(kinematics.gamma, reference.gamma, rtol=1e-7, atol=1e-9)


def _finger_chain(path: Path) -> SpatialChain:
    joints = ("finger_base_to_upper_joint", "finger_upper_to_middle_joint", "finger_middle_to_lower_joint")
    return SpatialChain(str(path), np.eye(4), "finger_tip_link", joints, contact="point", normal=(0.0, 0.0, 1.0))


def test_a_mimic_joint_is_refused_naming_it(tmp_path):
    text = FINGER.read_text(encoding="utf-8")
    marker = '<joint name="finger_middle_to_lower_joint" type="revolute">'
    path = tmp_path / "finger.urdf"
    path.write_text(text.replace(marker, marker + '\n    <mimic joint="finger_upper_to_middle_joint"/>', 1), encoding="utf-8")
    with pytest.raises(ValueError, match="joint 'finger_middle_to_lower_joint' .* mimics another joint"):
        _finger_chain(path)


def test_a_planar_joint_is_refused_naming_it(tmp_path):
    text = FINGER.read_text(encoding="utf-8")
    old = '<joint name="finger_upper_to_middle_joint" type="revolute">'
    path = tmp_path / "finger.urdf"
    path.write_text(text.replace(old, old.replace("revolute", "planar"), 1), encoding="utf-8")
    with pytest.raises(ValueError, match="joint 'finger_upper_to_middle_joint' .* has 3 degrees of freedom"):
        _finger_chain(path)


def test_the_shipped_finger_is_accepted():
    assert _finger_chain(FINGER).joints[:3] == (
        "finger_base_to_upper_joint",
        "finger_upper_to_middle_joint",
        "finger_middle_to_lower_joint",
    )


def _deep_finger(tmp_path: Path, links: int) -> Path:
    """The finger hung below ``links`` nested fixed links (its base link renamed into the chain's last)."""
    text = FINGER.read_text(encoding="utf-8")
    chain = "".join(
        f'<link name="spacer_{k}"/><joint name="spacer_joint_{k}" type="fixed"><parent link="spacer_{k}"/>'
        f'<child link="spacer_{k + 1}"/></joint>'
        for k in range(links)
    )
    chain += f'<link name="spacer_{links}"/><joint name="spacer_to_base" type="fixed"><parent link="spacer_{links}"/>'
    chain += '<child link="base_link"/></joint>'
    path = tmp_path / f"deep_{links}.urdf"
    path.write_text(text.replace("</robot>", chain + "</robot>", 1), encoding="utf-8")
    return path


def test_a_urdf_deeper_than_the_bound_is_refused_with_its_depth_before_the_parser(tmp_path):
    from benchmarks.mechanisms.urdf.chains import MAX_URDF_DEPTH, load_model, urdf_depth

    shallow, deep = _deep_finger(tmp_path, 50), _deep_finger(tmp_path, 5000)
    assert urdf_depth(shallow) > 50 and urdf_depth(deep) > 5000
    assert load_model(str(shallow)).existJointName("finger_base_to_upper_joint")
    with pytest.raises(ValueError, match=rf"joints deep; at most {MAX_URDF_DEPTH}"):
        load_model(str(deep))
