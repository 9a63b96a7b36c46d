"""Mechanisms: chain geometry to Γ (eq. 4), with masks and singularity analysis.

- :class:`HybridMechanism` — the general model of section II (planar revolute
  chains on a point or a platform);
- :class:`DualArm2R` — the paper's dual-arm five-bar (section III-C, eq. 13);
- :class:`PlanarPlatform3RRR` — a redundantly actuated 3-RRR platform (d = 3, r = 6);
- :class:`CableRobot4` — a planar point robot on four cables (tension limits);
- :class:`CableDrivenPlatform` — a rigid platform on cables, spatial or planar,
  with the published geometries of :data:`GEOMETRIES` (IPAnema 2, CoGiRo, KNTU).
"""

from benchmarks.mechanisms.base import KINEMATIC_RCOND, Kinematics, Mechanism
from benchmarks.mechanisms.cable_platform import GEOMETRIES, CableDrivenPlatform, CableGeometry
from benchmarks.mechanisms.cable_robot import CableRobot4
from benchmarks.mechanisms.dual_arm import TABLE_I, DualArm2R
from benchmarks.mechanisms.planar_chains import HybridMechanism, PlanarChain
from benchmarks.mechanisms.platform_3rrr import PlanarPlatform3RRR
from benchmarks.mechanisms.singularities import SingularityAnalysis, analyse_singularities, crossings

__all__ = [
    "KINEMATIC_RCOND",
    "TABLE_I",
    "GEOMETRIES",
    "CableDrivenPlatform",
    "CableGeometry",
    "CableRobot4",
    "DualArm2R",
    "HybridMechanism",
    "Kinematics",
    "Mechanism",
    "PlanarChain",
    "PlanarPlatform3RRR",
    "SingularityAnalysis",
    "analyse_singularities",
    "crossings",
]
