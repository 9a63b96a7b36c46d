"""The cable slack path: a cable goes slack, the closed forms switch regime, the analytic centre stays smooth.

The regime switches are found here with the test's own code from the per-point files; the improved closed form is
held to its definition (Pott 2014: the closed form itself wherever that is within the bounds); the claim's verdict is
shown to turn when the analytic centre's breaks are put at a switch.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmarks.run.runner import run
from benchmarks.suite.cases import get_case
from benchmarks.suite.claims import evaluate_claims
from run_format.paths import RunPaths

pytestmark = pytest.mark.integration  # a whole run of the case

CASE = "ipanema2-slack-path"
NAMES = ["cable-closed-form", "cable-improved-closed-form", "analytic-centre", "p-norm"]
CLAIM = "analytic-centre-continuous-at-slack"


@pytest.fixture(scope="module")
def slack_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("slack")
    return run([get_case(CASE)], NAMES, output_root=folder, run_id="slack", progress=False, variants=False)


def _points(folder, name):
    frame = pd.read_csv(RunPaths(folder).points(CASE, name))
    return frame, [column for column in frame.columns if column.startswith("tau_")]


def test_every_instance_is_feasible_and_the_closed_form_leaves_its_bounds(slack_run):
    summary = pd.read_csv(slack_run.folder / "summary.csv")
    centre = summary[summary["distributor"] == "analytic-centre"]
    assert (centre["OK"] == centre["points"]).all()  # wrench-feasible everywhere
    closed = summary[summary["distributor"] == "cable-closed-form"]
    assert (closed["OK"] < closed["points"]).all() and (closed["OK"] > 0).all()


def test_the_improved_closed_form_is_the_closed_form_within_the_bounds_and_clamps_cable_8_at_zero_beyond(slack_run):
    """Where the closed form's tensions lie within [0, 200] N the improved closed form is the same; where they do not,
    it holds cable 8 (the lower cable at the far corner, the one the path takes away from) at its lower bound 0."""
    closed, tau = _points(slack_run.folder, "cable-closed-form")
    improved, _ = _points(slack_run.folder, "cable-improved-closed-form")
    ok = (closed["status"] == "OK").to_numpy()
    np.testing.assert_allclose(improved.loc[ok, tau].to_numpy(), closed.loc[ok, tau].to_numpy(), rtol=0, atol=1e-9)
    clamped = improved.loc[~ok, tau].to_numpy()
    assert np.all(np.abs(clamped[:, 7]) <= 1e-9)
    assert np.all(np.delete(clamped, 7, axis=1) > 1e-6)


def _switches(frame, tau, load):
    """s midway between consecutive OK points where a tension reaches or leaves its bound (0 or 200 N)."""
    rows = frame[(frame["load"] == load) & (frame["status"] == "OK")]
    values = rows[tau].to_numpy()
    at_bound = (np.abs(values) <= 1e-7) | (np.abs(values - 200.0) <= 1e-7)
    changed = np.flatnonzero((at_bound[1:] != at_bound[:-1]).any(axis=1))
    s = rows["s"].to_numpy()
    return (s[changed] + s[changed + 1]) / 2


def test_the_claim_holds_from_the_files_and_turns_when_the_centre_breaks_at_a_switch(slack_run):
    improved, tau = _points(slack_run.folder, "cable-improved-closed-form")
    summary = pd.read_csv(slack_run.folder / "summary.csv", keep_default_na=False)
    switches = [_switches(improved, tau, load) for load in sorted(improved["load"].unique())]
    assert all(len(here) == 1 for here in switches)  # one cable goes slack once under every load
    kinks = summary[summary["distributor"] == "cable-improved-closed-form"].sort_values("load")["kinks_at"]
    for here, places in zip(switches, kinks):  # its break in slope, confirmed by refinement, is at its switch
        assert any(abs(float(place) - here[0]) <= 0.05 for place in str(places).split(";") if place.strip())
    centre = summary[summary["distributor"] == "analytic-centre"]
    assert (centre["jumps"].astype(int) == 0).all() and (centre["kinks"].astype(int) == 0).all()
    row = evaluate_claims(slack_run.folder).set_index("claim_id").loc[CLAIM]
    assert row["holds"] == "yes" and row["value"] == 0
    assert f"{sum(map(len, switches))} regime switches" in row["note"]
    # the same files with the analytic centre's tensions breaking in slope at load 1's switch: the claim fails
    written, edited = (slack_run.folder / "summary.csv").read_bytes(), summary.copy()
    at = (edited["distributor"] == "analytic-centre") & (edited["load"].astype(int) == 0)
    edited.loc[at, "kinks"], edited.loc[at, "kinks_at"] = 1, f"{switches[0][0]:.4f}"
    edited.to_csv(slack_run.folder / "summary.csv", index=False)
    try:
        row = evaluate_claims(slack_run.folder).set_index("claim_id").loc[CLAIM]
        assert row["holds"] == "no" and row["value"] == 1
    finally:
        (slack_run.folder / "summary.csv").write_bytes(written)
