"""Fig. 2: one configuration per case A–F of Table I, checked against the table's geometric meaning."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from benchmarks.mechanisms import TABLE_I, DualArm2R
from benchmarks.mechanisms.dual_arm import eq13_gamma
from benchmarks.mechanisms.fig2 import COLLINEAR_JOINTS, singular_configurations
from benchmarks.run.prepare import case_metadata, prepare_case
from benchmarks.suite import cases
from benchmarks.suite.cases import reachable_box
from run_format import RunPaths
from run_format.files import read_json

PAPER = DualArm2R.paper()


@pytest.fixture(scope="module")
def configurations():
    return {found.set_label: found for found in singular_configurations(PAPER, reachable_box(PAPER, (-3.0, 4.0, -4.0, 3.0)))}


def _misalignment(joints: np.ndarray, triple: tuple[int, int, int]) -> float:
    """|sin| of the angle at the first joint between the other two: 0 when the three centres are collinear."""
    a, b, c = (joints[j - 1] for j in triple)
    u, v = b - a, c - a
    return abs(u[0] * v[1] - u[1] * v[0]) / (np.linalg.norm(u) * np.linalg.norm(v))


def test_one_configuration_per_case_of_table_i(configurations):
    assert sorted(found.case for found in configurations.values()) == list("ABCDEF")
    for label, found in configurations.items():
        assert (found.case, found.kind) == TABLE_I[label][:2]


def test_the_aligned_joints_are_the_ones_table_i_names(configurations):
    """The search finds det Γ_S = 0; Table I says which three joint centres are then collinear: an independent check."""
    for label, found in configurations.items():
        assert _misalignment(found.joints, COLLINEAR_JOINTS[label]) <= 1e-8, label
        for other, triple in COLLINEAR_JOINTS.items():
            if other != label:  # each panel shows its own singularity alone
                assert _misalignment(found.joints, triple) >= 0.05, (label, other)


def test_each_configuration_closes_the_chain_and_is_singular_for_its_set(configurations):
    for label, found in configurations.items():
        ends = PAPER.forward(found.angles[None])[0]
        np.testing.assert_allclose(ends[0], ends[1], atol=1e-9)
        np.testing.assert_allclose(ends[0], found.point, atol=1e-12)
        _, cleared = eq13_gamma(found.angles[None], PAPER.lengths)  # eq. (13) in closed form, not the code that searched
        rows = [int(x) - 1 for x in label.split(",")]
        sub = cleared[0, rows]
        assert abs(np.linalg.det(sub)) <= 1e-9 * np.prod(np.linalg.norm(sub, axis=1)), label
        others = [list(pair) for pair in itertools.combinations(range(4), 2) if list(pair) != rows]
        clearances = [abs(np.linalg.det(cleared[0, pair])) / np.prod(np.linalg.norm(cleared[0, pair], axis=1)) for pair in others]
        assert min(clearances) > 0.1
        arm = {"1,2": 0, "3,4": 1}.get(label)
        if arm is not None:  # kinematic: that arm's Jacobian is singular, sin θ(elbow) = 0
            assert abs(np.sin(found.angles[2 * arm + 1])) <= 1e-12


def test_grids_of_the_dual_arm_carry_them_and_paths_do_not():
    grid = case_metadata(prepare_case(cases.paper_workspace(30)))
    assert [entry["case"] for entry in grid["singular_configurations"]] == list("ABCDEF")
    assert case_metadata(prepare_case(cases.paper_horizontal(51)))["singular_configurations"] is None


def test_the_report_draws_fig_2_once(small_run):
    html = (small_run.folder / "report.html").read_text()
    assert html.count('alt="The dual arm in each singular configuration A–F of Table I') == 1
    meta = read_json(RunPaths(small_run.folder).case_metadata("paper-workspace"))
    assert len(meta["singular_configurations"]) == 6
