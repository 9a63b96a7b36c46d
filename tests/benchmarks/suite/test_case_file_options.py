"""Distributors with options inside TOML case files (issue 13, §7): they run on their case only, under their spec name."""

from __future__ import annotations

import textwrap

import numpy as np
import pandas as pd
import pytest

import distributors
from benchmarks.run.prepare import prepare_case
from benchmarks.run.runner import run
from benchmarks.suite import cases
from benchmarks.suite.case_files import CaseFileError, load_case_file
from run_format import RunPaths

CASE = """
[[case]]
name = "short-path"
mechanism = "dual-arm-2r"
path = { start = [-0.5, 0.3], end = [0.5, 0.3], points = 41, follow_branch = true }
loads = [[1.0, 2.0]]
lower = -1.0
upper = 1.0
distributors = ["mu(power=3)", "qp(solver=daqp)", "mu(power=3)"]
"""


def _write(tmp_path, text):
    path = tmp_path / "cases.toml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def test_the_case_keeps_its_distributors_as_canonical_specs(tmp_path):
    (case,) = load_case_file(_write(tmp_path, CASE))
    assert case.distributors == ("mu(power=3)", "qp(solver=daqp)")  # duplicates dropped, options as spec_name writes them


@pytest.mark.parametrize(
    "value, fragment",
    [
        ('["mu(powr=3)"]', "options that 'mu' takes"),
        ('["no-such-method"]', "a list of distributor names"),
        ('"mu"', "a list of distributor names"),
        ('["qp(solver=)"]', "a list of distributor names"),
    ],
)
def test_bad_distributors_name_the_key_and_the_value(tmp_path, value, fragment):
    text = CASE.replace('distributors = ["mu(power=3)", "qp(solver=daqp)", "mu(power=3)"]', f"distributors = {value}")
    with pytest.raises(CaseFileError) as caught:
        load_case_file(_write(tmp_path, text))
    message = str(caught.value)
    assert "case[0].distributors" in message and fragment in message


def test_a_case_files_distributors_run_on_that_case_only(tmp_path):
    (user,) = load_case_file(_write(tmp_path, CASE))
    builtin = cases.paper_horizontal(41)
    summary = run([builtin, user], ["mu", "min-norm"], output_root=tmp_path / "runs", run_id="options", progress=False).summary
    ran = summary[summary["run_status"] == "ran"]
    assert set(ran.loc[ran["case"] == "short-path", "distributor"]) == {"mu", "min-norm", "mu(power=3)", "qp(solver=daqp)"}
    assert set(ran.loc[ran["case"] == "paper-horizontal", "distributor"]) == {"mu", "min-norm"}
    skipped = summary[(summary["case"] == "paper-horizontal") & (summary["run_status"] != "ran")]
    assert set(skipped["distributor"]) == {"mu(power=3)", "qp(solver=daqp)"}
    assert skipped["message"].str.contains("asked for only by the case file of short-path").all()

    points = pd.read_csv(RunPaths(tmp_path / "runs" / "options").points("short-path", "mu(power=3)"))
    torques = points[[column for column in points.columns if column.startswith("tau_")]].to_numpy()
    prepared = prepare_case(user)
    expected = distributors.get("mu", power=3.0).distribute(prepared.kinematics.gamma, user.wrench(0)).torques
    plain = distributors.get("mu").distribute(prepared.kinematics.gamma, user.wrench(0)).torques
    np.testing.assert_allclose(torques, expected, rtol=1e-12, atol=1e-12)
    assert np.nanmax(np.abs(expected - plain)) > 1e-3  # the option reached the method

    resumed = run([builtin, user], ["mu", "min-norm"], output_root=tmp_path / "runs", run_id="options", resume=True, progress=False)
    columns = ["case", "distributor", "run_status", "message", "OK"]
    pd.testing.assert_frame_equal(resumed.summary[columns], summary[columns])
