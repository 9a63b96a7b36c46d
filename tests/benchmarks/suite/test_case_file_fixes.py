"""Case files that used to be read wrong: cable tension bounds, unknown skip names, built-in names, unsolvable cases."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from benchmarks.cli import main
from benchmarks.suite.case_files import CaseFileError, load_case_file

CABLE = """
[[case]]
name = "my-cables"
mechanism = "cable-robot"
parameters = {{ min_tension = 0.5, max_tension = 20.0 }}
path = {{ start = [-0.3, -0.3], end = [0.3, 0.3], points = 21 }}
loads = [[0.0, 1.0]]
{extra}
"""


def test_a_cable_robot_takes_its_tension_bounds_when_the_case_gives_none(tmp_path):
    path = tmp_path / "cables.toml"
    path.write_text(CABLE.format(extra=""))
    (case,) = load_case_file(path)
    np.testing.assert_array_equal(case.lower, [0.5] * 4)
    np.testing.assert_array_equal(case.upper, [20.0] * 4)
    import distributors

    gamma = case.mechanism.gamma(case.points).gamma
    result = distributors.get("qp").distribute(gamma, case.loads[0], case.lower, case.upper)
    assert result.ok.all() and (result.torques >= 0.5 - 1e-8).all()  # cables only pull, at least 0.5
    path.write_text(CABLE.format(extra="lower = 1.0"))  # the limit the case gives wins; the other stays the robot's
    (case,) = load_case_file(path)
    np.testing.assert_array_equal(case.lower, [1.0] * 4)
    np.testing.assert_array_equal(case.upper, [20.0] * 4)


def test_an_unknown_distributor_in_skip_is_an_error(tmp_path):
    path = tmp_path / "skip.toml"
    path.write_text(CABLE.format(extra='skip = { "qpp" = "a typo" }'))
    with pytest.raises(CaseFileError, match=r"skip\.qpp.*registered distributor"):
        load_case_file(path)


def test_a_case_file_cannot_take_a_built_in_name(tmp_path):
    path = tmp_path / "clash.toml"
    path.write_text(CABLE.format(extra="").replace('"my-cables"', '"paper-horizontal"'))
    with pytest.raises(CaseFileError, match="built-in case"):
        load_case_file(path)


def test_claims_are_not_measured_on_another_problem_under_a_built_in_name(tmp_path):
    from benchmarks.mechanisms import DualArm2R
    from benchmarks.run.runner import run
    from benchmarks.suite import cases

    paper = cases.paper_horizontal(101)
    longer = dataclasses.replace(paper, mechanism=DualArm2R(lengths=(1.0, 1.4, 1.8, 1.25)))
    claims = run([longer], ["mu", "r"], output_root=tmp_path, run_id="other", progress=False).claims.set_index("claim_id")
    assert claims.loc["mu-less-torque-than-r-path-1", "holds"] == "not measured"
    assert "not the built-in case" in claims.loc["mu-less-torque-than-r-path-1", "note"]
    same = run([paper], ["mu", "r"], output_root=tmp_path, run_id="same", progress=False).claims.set_index("claim_id")
    assert same.loc["mu-less-torque-than-r-path-1", "holds"] == "yes"  # the same problem, sampled more coarsely


def test_an_unsolvable_case_warns_and_says_why_each_point_is_invalid(tmp_path, capfd):
    path = tmp_path / "far.toml"
    path.write_text(CABLE.format(extra="").replace("[-0.3, -0.3], end = [0.3, 0.3]", "[5.0, 5.0], end = [6.0, 6.0]"))
    arguments = ["run", str(path), "--distributors", "mu", "--output", str(tmp_path), "--run-id", "far"]
    assert main([*arguments, "--quiet", "--no-report"]) == 0  # it ran: INVALID instances are data
    assert "no point is reachable; every instance will be INVALID" in capfd.readouterr().err
    frame = pd.read_csv(tmp_path / "far" / "points" / "my-cables" / "mu.csv.gz")
    assert (frame["status"] == "INVALID").all() and frame["message"].str.startswith("unreachable").all()


def test_a_path_too_coarse_to_see_near_a_crossing_gives_no_verdict_rather_than_a_nan_one(tmp_path):
    """On 41 points of path 1 the only point within the band of crossing A is A itself, where every μ share is
    NaN (the crossed set is singular): the claim is 'not measured' with the reason, not 'no' from a NaN ratio."""
    import warnings

    from benchmarks.run.runner import run
    from benchmarks.suite import cases

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # nanmin of an all-NaN band warned before
        claims = run([cases.paper_horizontal(41)], ["mu"], output_root=tmp_path, run_id="coarse", progress=False).claims
    claim = claims.set_index("claim_id").loc["mu-favours-kinematic-singularities"]
    assert claim["holds"] == "not measured"
    assert "crossing A" in claim["note"] and "sample the path finer" in claim["note"]
    fine = run([cases.paper_horizontal(201)], ["mu"], output_root=tmp_path, run_id="fine", progress=False).claims
    assert fine.set_index("claim_id").loc["mu-favours-kinematic-singularities", "holds"] == "yes"
