"""TOML case files: a valid file builds the case; every mistake names the file, the key and what was expected."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from benchmarks.suite import cases
from benchmarks.suite.case_files import CaseFileError, load_case_file

VALID = """
[[case]]
name = "paper-again"
description = "Fig. 3's path from a file"
mechanism = "dual-arm-2r"
path = { start = [-0.5, 0.1], end = [0.5, 0.1], points = 1001, follow_branch = true }
loads = [[1.0, 2.0]]
lower = -1.0
upper = 1.0

[[case]]
name = "platform-grid"
mechanism = "platform-3rrr"
parameters = { platform_radius = 0.25 }
grid = { x = [-0.1, 0.1, 5], y = [-0.1, 0.1, 4], fixed = [0.05] }
loads = [[1.0, 2.0, 0.1], [0.0, 1.0, 0.0]]

[[case]]
name = "cable-ring"
mechanism = "cable-robot"
parameters = { min_tension = 0.5 }
grid = { x = [-0.4, 0.4, 3], y = [-0.4, 0.4, 3] }
load_ring = 4
lower = [0.5, 0.5, 0.5, 0.5]
"""


def write(tmp_path, text, name="cases.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def test_a_valid_file_builds_the_same_case_as_the_built_in(tmp_path):
    first, platform, cable = load_case_file(write(tmp_path, VALID))
    builtin = cases.get_case("paper-horizontal-limits")
    np.testing.assert_array_equal(first.points, builtin.points)
    np.testing.assert_array_equal(first.loads, builtin.loads)
    np.testing.assert_array_equal(first.lower, builtin.lower)
    np.testing.assert_array_equal(first.upper, builtin.upper)
    assert first.follow_branch and first.layout == "path" and first.description == "Fig. 3's path from a file"
    assert platform.mechanism.platform_radius == 0.25 and platform.count == 20
    np.testing.assert_array_equal(platform.points[:, 2], 0.05)
    assert platform.loads.shape == (2, 3)
    assert cable.mechanism.min_tension == 0.5 and cable.loads.shape == (4, 2)
    np.testing.assert_array_equal(cable.upper, cable.mechanism.default_limits()[1])  # the side not given: the robot's own


HEAD = '[[case]]\nname = "x"\nmechanism = "dual-arm-2r"\n'
LINE = "path = { start = [0, 0], end = [1, 0] }\n"


@pytest.mark.parametrize(
    "text, key, expected",
    [
        ('[[case]]\nmechanism = "dual-arm-2r"\n', "case[0].name", "a name of letters"),
        ('[[case]]\nname = "a b"\n', "case[0].name", "a name of letters"),
        (
            '[[case]]\nname = "x"\nmechanism = "tripod"\n',
            "case[0].mechanism",
            "one of 'cable-platform', 'cable-robot', 'dual-arm-2r', 'platform-3rrr', 'urdf-chains'",
        ),
        (
            '[[case]]\nname = "x"\nmechanism = "dual-arm-2r"\nparameters = { wings = 2 }\n',
            "case[0].parameters.wings",
            "a parameter of dual-arm-2r",
        ),
        (
            '[[case]]\nname = "x"\nmechanism = "dual-arm-2r"\nparameters = { lengths = [1, 2] }\n',
            "case[0].parameters",
            "valid dual-arm-2r parameters",
        ),
        ('[[case]]\nname = "x"\nmechanism = "dual-arm-2r"\nloads = [[1, 2]]\n', "case[0]", "exactly one of 'path' and 'grid'"),
        (
            HEAD + 'path = { start = [0, 0], end = [1, 0], points = "many" }\nloads = [[1, 2]]\n',
            "case[0].path.points",
            "an integer ≥ 2",
        ),
        (
            '[[case]]\nname = "x"\nmechanism = "dual-arm-2r"\npath = { start = [0, 0, 0], end = [1, 0] }\nloads = [[1, 2]]\n',
            "case[0].path.start",
            "a list of 2 numbers",
        ),
        (HEAD + "grid = { x = [0, 1, 3] }\nloads = [[1, 2]]\n", "case[0].grid.y", "[start, stop, count]"),
        (
            '[[case]]\nname = "x"\nmechanism = "dual-arm-2r"\npath = { start = [0, 0], end = [1, 0] }\nloads = [[1, "2"]]\n',
            "case[0].loads[0][1]",
            "a finite number",
        ),
        (
            HEAD + LINE + "loads = [[1, 2]]\nlower = [1, 2]\n",
            "case[0].lower",
            "a list of 4 numbers",
        ),
        (HEAD + LINE + "loads = [[1, 2]]\nlower = 2\nupper = 1\n", "case[0]", "a consistent case"),
        (
            '[[case]]\nname = "x"\nmechanism = "dual-arm-2r"\npath = { start = [0, 0], end = [1, 0] }\nload_ring = 4\nspeed = 3\n',
            "case[0].speed",
            "one of the case keys",
        ),
        (
            HEAD.replace("dual-arm-2r", "platform-3rrr") + "grid = { x = [0, 1, 2], y = [0, 1, 2], fixed = [] }\nload_ring = 4\n",
            "case[0].grid.fixed",
            "a list of 1 numbers",
        ),
        ("title = 'no cases'\n", "case", "one or more [[case]] tables"),
        ("[[case]\nname = 1\n", "(syntax)", "valid TOML"),
    ],
)
def test_errors_name_file_key_and_expectation(tmp_path, text, key, expected):
    path = write(tmp_path, text, "broken.toml")
    with pytest.raises(CaseFileError) as caught:
        load_case_file(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {key}: expected {expected}"), message
    assert caught.value.key == key and caught.value.file == str(path)


def test_a_missing_file(tmp_path):
    with pytest.raises(CaseFileError, match="expected a readable file"):
        load_case_file(tmp_path / "absent.toml")


def test_repeated_names(tmp_path):
    one = '[[case]]\nname = "x"\nmechanism = "cable-robot"\ngrid = { x = [0, 0.1, 2], y = [0, 0.1, 2] }\nload_ring = 2\n'
    with pytest.raises(CaseFileError, match="a different name for each case"):
        load_case_file(write(tmp_path, one + one))
