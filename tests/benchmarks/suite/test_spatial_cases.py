"""The built-in spatial cases (issue 14): reachable, with the cited limits and their cones; a run of one of them writes
contact columns that follow from τ, ranks no cone-breaking answer best, and sketches the mechanism in 3-D."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from benchmarks.mechanisms.cable_platform import rotations
from benchmarks.mechanisms.urdf.robots import SOLO12_TORQUE, TRIFINGER_TORQUE, UR5_TORQUE
from benchmarks.run.prepare import case_metadata, prepare_case
from benchmarks.run.runner import run
from benchmarks.suite.cases import get_case
from distributors.geometry.cones import friction_margins
from run_format import RunPaths

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser

EXPECTED = {
    "trifinger-cube-path": (9, 3, TRIFINGER_TORQUE),
    "trifinger-cube-grid": (9, 3, TRIFINGER_TORQUE),
    "solo12-stance-path": (12, 4, SOLO12_TORQUE),
    "solo12-stance-grid": (12, 4, SOLO12_TORQUE),
    "dual-ur5-box-path": (12, 0, UR5_TORQUE),
    "dual-ur5-box-grid": (12, 0, UR5_TORQUE),
}


@pytest.mark.parametrize("name", list(EXPECTED))
def test_each_spatial_case_is_reachable_with_its_limits_and_cones(name):
    case = get_case(name)
    actuators, contacts, limit = EXPECTED[name]
    prepared = prepare_case(case)
    assert case.mechanism.n_actuators == actuators and case.mechanism.task_dim == 6 and case.weight
    assert prepared.kinematics.valid.mean() >= 0.95
    np.testing.assert_array_equal(case.upper, np.resize(np.asarray(limit, dtype=float), actuators))
    np.testing.assert_array_equal(case.lower, -case.upper)
    assert (prepared.cones is None) == (contacts == 0)
    if contacts:
        assert prepared.cones.count == contacts


def test_the_sketch_ends_each_finger_at_its_contact_point():
    """Independently of the Jacobians: the forward kinematics' tips sit where the contact points are on the cube."""
    case = get_case("trifinger-cube-path")
    prepared = prepare_case(case)
    meta = case_metadata(prepared)
    for sketch in meta["sketches"]:
        pose = case.points[sketch["point"]]
        rotation = rotations(pose[None, 3:])[0]
        for chain, line in zip(case.mechanism.chains, sketch["lines"]):
            expected = pose[:3] + rotation @ chain.contact_point
            np.testing.assert_allclose(np.asarray(line)[-1], expected, atol=1e-9)
            np.testing.assert_allclose(np.asarray(line)[0], chain.base[:3, 3], atol=1e-12)


@pytest.fixture(scope="module")
def finger_run(tmp_path_factory):
    case = get_case("trifinger-cube-path")
    short = case.every(10)
    return run(
        [short], ["mu", "qp", "socp", "qp-cones"], output_root=tmp_path_factory.mktemp("spatial"), run_id="fingers", progress=False
    )


def test_contact_columns_follow_from_the_torques(finger_run):
    case = get_case("trifinger-cube-path")
    short = case.every(10)
    cones = prepare_case(short).cones
    frame = pd.read_csv(RunPaths(finger_run.folder).points("trifinger-cube-path", "socp"))
    first = frame[frame["load"] == 0].reset_index(drop=True)
    torques = first[[f"tau_{i + 1}" for i in range(9)]].to_numpy()
    margins = friction_margins(cones, torques)
    for contact in range(3):
        np.testing.assert_allclose(first[f"friction_margin_{contact + 1}"], margins[:, contact], atol=1e-12)


def test_answers_that_leave_the_cones_never_count_as_within_limits(finger_run):
    summary = finger_run.summary
    ran = summary[summary["run_status"] == "ran"].groupby("distributor")
    slipping = ran["cone_violations"].sum()
    within = ran["within_limits_all"].all()
    assert slipping["socp"] == 0 and within["socp"]
    assert slipping["mu"] > 0 and not within["mu"] and slipping["qp"] > 0 and not within["qp"]
    assert slipping["qp-cones"] == 0  # inside the inscribed pyramids, so inside the cones
    answered = summary.loc[summary["distributor"] == "socp", "max_cone_violation"].dropna()
    assert len(answered) and (answered <= 1e-7).all()  # NaN: a load with no OK answer (the fingers' weight)


def test_the_least_friction_margin_is_the_least_over_the_points(finger_run):
    frame = pd.read_csv(RunPaths(finger_run.folder).points("trifinger-cube-path", "mu"))
    summary = finger_run.summary
    for load, rows in frame.groupby("load"):
        margins = rows[[f"friction_margin_{k + 1}" for k in range(3)]].to_numpy()
        row = summary[(summary["distributor"] == "mu") & (summary["load"] == load)].iloc[0]
        assert row["min_friction_margin"] == pytest.approx(np.nanmin(margins), rel=1e-12)
        assert row["min_friction_margin"] < 0  # the closed form pulls on the cube somewhere: it would slip


def test_only_spatial_sketches_are_drawn_in_3d_and_the_report_renders(finger_run, monkeypatch):
    """A cable platform is 6-D too, but sketched in the plane: it keeps the planar figure (the report once failed on
    it); a run with a spatial case renders, drawing its path in 3-D and its contact forces."""
    from report import render, render_run
    from report.spatial_figures import path_in_space, sketched_in_space

    cable = case_metadata(prepare_case(dataclasses.replace(get_case("ipanema2-path"))))
    fingers = case_metadata(prepare_case(get_case("trifinger-cube-path")))
    assert not sketched_in_space(cable) and sketched_in_space(fingers)
    drawn_in_space = []

    def recording(meta, analysis):
        drawn_in_space.append(meta["name"])
        return path_in_space(meta, analysis)

    monkeypatch.setattr(render, "path_in_space", recording)
    html = render_run(finger_run.folder, jobs=1).read_text()
    assert drawn_in_space == ["trifinger-cube-path"]
    assert 'alt="Normal force and friction margin of each contact along s' in html
