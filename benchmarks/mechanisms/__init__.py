"""Mechanisms: chain geometry to Γ (eq. 4), with masks and singularity analysis.

- :class:`HybridMechanism` — the general model of section II (planar revolute
  chains on a point or a platform);
- :class:`DualArm2R` — the paper's dual-arm five-bar (section III-C, eq. 13);
- :class:`PlanarPlatform3RRR` — a redundantly actuated 3-RRR platform (d = 3, r = 6);
- :class:`CableRobot4` — a planar point robot on four cables (tension limits);
- :class:`CableDrivenPlatform` — a rigid platform on cables, spatial or planar,
  with the published geometries of :data:`GEOMETRIES` (IPAnema 2, CoGiRo, KNTU).
"""

import importlib
import pkgutil

from benchmarks.mechanisms.base import KINEMATIC_RCOND, Kinematics, Mechanism
from benchmarks.mechanisms.cable_platform import GEOMETRIES, CableDrivenPlatform, CableGeometry
from benchmarks.mechanisms.cable_robot import CableRobot4
from benchmarks.mechanisms.dual_arm import TABLE_I, DualArm2R
from benchmarks.mechanisms.planar_chains import HybridMechanism, PlanarChain
from benchmarks.mechanisms.platform_3rrr import PlanarPlatform3RRR
from benchmarks.mechanisms.singularities import SingularityAnalysis, analyse_singularities, crossings


def mechanism_types() -> dict[str, type[Mechanism]]:
    """Every mechanism class of this package that case files may name, by its own ``case_file_type``, sorted by name.

    The package's modules are the table: each is imported, and a :class:`Mechanism` subclass defined in it that sets
    ``case_file_type`` itself is found, so a new mechanism module needs no list to be edited elsewhere.
    """
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{module.name}")
    found: dict[str, type[Mechanism]] = {}
    pending = list(Mechanism.__subclasses__())
    while pending:
        kind = pending.pop()
        pending.extend(kind.__subclasses__())
        name = vars(kind).get("case_file_type")
        if name and kind.__module__.startswith(f"{__name__}."):
            found[name] = kind
    return dict(sorted(found.items()))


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
    "mechanism_types",
]
