"""The mechanism types a case file may name come from the mechanism modules themselves, not from a list."""

from __future__ import annotations

from benchmarks.mechanisms import CableDrivenPlatform, CableRobot4, DualArm2R, PlanarPlatform3RRR, mechanism_types
from benchmarks.mechanisms.spatial import UrdfMechanism
from benchmarks.suite.case_files import MECHANISM_TYPES


class Elsewhere(DualArm2R):
    """A subclass outside the package, which inherits its parent's name: neither makes it a type of its own."""


class Named(DualArm2R):
    case_file_type = "named-outside"


def test_the_types_are_the_classes_that_name_themselves_in_the_package():
    assert mechanism_types() == {
        "cable-platform": CableDrivenPlatform,
        "cable-robot": CableRobot4,
        "dual-arm-2r": DualArm2R,
        "platform-3rrr": PlanarPlatform3RRR,
        "urdf-chains": UrdfMechanism,
    }
    assert MECHANISM_TYPES == mechanism_types()
