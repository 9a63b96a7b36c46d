"""A robot of the user's own from a TOML case file (``mechanism = "urdf-chains"``): the same Γ as the built-in
TriFinger, URDF paths beside the case file, and errors that name the key and the value."""

from __future__ import annotations

import shutil
import textwrap

import numpy as np
import pytest

from benchmarks.mechanisms.urdf.robots import trifinger
from benchmarks.robots import robot_file
from benchmarks.suite.case_files import CaseFileError, load_case_file


def _chain_tables(urdf: str) -> str:
    mechanism = trifinger()
    tables = []
    for chain in mechanism.chains:
        base = ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in chain.base)
        tables.append(
            f'{{ urdf = "{urdf}", base = [{base}], tip_frame = "finger_tip_link", actuated = {list(chain.actuated)!r}, '
            f'contact = "point", contact_point = {chain.contact_point.tolist()!r}, normal = {chain.normal.tolist()!r}, '
            f'friction = 0.5, min_normal = 0.05, rest = [0.0, 0.7, -1.4], name = "{chain.name}" }}'
        )
    return ", ".join(tables).replace("'", '"')


def _case_text(urdf: str, extra: str = "") -> str:
    return textwrap.dedent(
        f"""
        [[case]]
        name = "my-fingers"
        mechanism = "urdf-chains"
        parameters = {{ mass = 0.094, chains = [{_chain_tables(urdf)}] {extra}}}
        path = {{ start = [-0.01, 0.0, 0.055, 0.0, 0.0, -0.1], end = [0.01, 0.005, 0.07, 0.1, 0.05, 0.15], points = 11 }}
        loads = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
        weight = true
        lower = -0.36
        upper = 0.36
        """
    )


@pytest.mark.parametrize("urdf", ["finger_edu", "robots/finger.urdf"])
def test_a_case_file_builds_the_built_in_trifinger(tmp_path, urdf):
    (tmp_path / "robots").mkdir()
    shutil.copy(robot_file("finger_edu"), tmp_path / "robots" / "finger.urdf")
    path = tmp_path / "cases.toml"
    path.write_text(_case_text(urdf), encoding="utf-8")
    (case,) = load_case_file(path)
    built_in = trifinger()
    mine, theirs = case.mechanism.gamma(case.points, ordered=True), built_in.gamma(case.points, ordered=True)
    assert mine.valid.all()
    np.testing.assert_allclose(mine.gamma, theirs.gamma, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(case.task_wrench(0), built_in.weight_wrench(case.points))
    np.testing.assert_allclose(mine.wrench_offset, theirs.wrench_offset, rtol=1e-12, atol=1e-15)  # the fingers' weight


@pytest.mark.parametrize(
    "replace, fragment",
    [
        (("finger_tip_link", "no_such_frame"), "tip_frame 'no_such_frame' is not in"),
        (("friction = 0.5", "friction = -1.0"), "friction must be a number > 0; got -1.0"),
        (("friction = 0.5", "friction = true"), "friction must be a number > 0; got True"),
        (
            (
                '"finger_upper_to_middle_joint", "finger_middle_to_lower_joint"]',
                '"finger_upper_to_middle_joint", "finger_upper_to_middle_joint"]',
            ),
            "more than once",
        ),
        (
            (
                'actuated = ["finger_base_to_upper_joint", "finger_upper_to_middle_joint", "finger_middle_to_lower_joint"]',
                "actuated = []",
            ),
            "actuated must name at least one joint",
        ),
        (("rest = [0.0, 0.7, -1.4]", 'rest = ["a", "b", "c"]'), "rest must be joint angles (numbers)"),
        (("mass = 0.094", "mass = 0.094, centre_of_mass = [0.0, 0.0]"), "centre_of_mass must be 3 finite numbers"),
        (("mass = 0.094", "mass = 0.094, centre_of_mass = 1.0"), "centre_of_mass must be 3 finite numbers"),
        (("min_normal = 0.05", 'min_normal = "some"'), "min_normal must be a number >= 0; got 'some'"),
        (("tip_frame =", "tipframe ="), "unknown fields ['tipframe']"),
        (('urdf = "finger_edu"', 'urdf = "missing.urdf"'), "no such file"),
    ],
)
def test_bad_chains_name_the_key_and_the_value(tmp_path, replace, fragment):
    path = tmp_path / "cases.toml"
    path.write_text(_case_text("finger_edu").replace(*replace, 1), encoding="utf-8")
    with pytest.raises(CaseFileError) as caught:
        load_case_file(path)
    assert "case[0].parameters" in str(caught.value) and fragment in str(caught.value)


def test_a_single_chain_is_refused_as_too_few_actuators(tmp_path):
    """One finger (3 actuated joints) cannot hold a cube in space (d = 6): refused naming r and d, not a crash later."""
    text = _case_text("finger_edu")
    start = text.index("chains = [") + len("chains = [")
    first = text[start : text.index("}, {", start) + 1]
    path = tmp_path / "cases.toml"
    path.write_text(text[:start] + first + text[text.index("] }", start) :], encoding="utf-8")
    with pytest.raises(CaseFileError, match=r"actuate 3 joints in all; holding the object needs at least 6"):
        load_case_file(path)
