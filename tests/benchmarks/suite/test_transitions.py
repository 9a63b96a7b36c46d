"""Contact schedules, the built-in transition cases and their metrics.

The schedule's intervals and ramps are derived by hand; the crawl's statics are held to the whole robot's weight from
Pinocchio's own total mass of the URDF (independent of the chains' split); the transition metrics are recomputed here
from the per-point and analysis files with code of the test's own.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import distributors
from benchmarks.robots import robot_file
from benchmarks.run.runner import run
from benchmarks.suite.cases import get_case
from benchmarks.suite.schedules import ContactSchedule, gait
from run_format.paths import RunPaths


def test_a_crawl_gait_lifts_one_foot_at_a_time():
    """Duty 0.75, phases (0, 0.5, 0.25, 0.75), one cycle: foot i lifted on [φ_i + 0.75, φ_i + 1] mod 1, a quarter each."""
    schedule = gait(4, 1.0, 0.75, (0.0, 0.5, 0.25, 0.75))
    assert schedule.lifted[0] == ((0.75, 1.0),)
    assert schedule.lifted[1] == ((0.25, 0.5),)
    assert schedule.lifted[2] == ((0.0, 0.25),)
    assert schedule.lifted[3] == ((0.5, 0.75),)
    s = np.linspace(0, 1, 401)
    assert (~schedule.contact(s)).sum(axis=1).max() == 1


def test_activation_ramps_over_the_windows():
    """Lifted on [0.4, 0.6], W = 0.1: a = 1 until 0.3, (0.4 − s)/0.1 to 0.4, 0 inside, (s − 0.6)/0.1 to 0.7, then 1."""
    schedule = ContactSchedule(((), ((0.4, 0.6),)), 0.1)
    s = np.array([0.2, 0.35, 0.4, 0.5, 0.6, 0.65, 0.8])
    np.testing.assert_allclose(schedule.activation(s)[:, 1], [1.0, 0.5, 0.0, 0.0, 0.0, 0.5, 1.0])
    np.testing.assert_array_equal(schedule.contact(s)[:, 1], [True, True, True, False, True, True, True])
    np.testing.assert_array_equal(schedule.activation(s)[:, 0], 1.0)
    assert schedule.in_transition(s).tolist() == [False, True, True, False, True, True, False]


def test_an_interval_reaching_an_end_of_the_path_keeps_that_end_lifted():
    """Chain 1 lifted on [0, 0.2], chain 2 on [0.5, 1]: lifted at s = 0 and at s = 1 (an arm that lets go stays off to
    the end), and the only switches are the make at 0.2 and the break at 0.5."""
    schedule = ContactSchedule((((0.0, 0.2),), ((0.5, 1.0),)), 0.0)
    s = np.array([0.0, 0.1, 0.2, 0.5, 0.75, 1.0])
    np.testing.assert_array_equal(schedule.contact(s)[:, 0], [False, False, True, True, True, True])
    np.testing.assert_array_equal(schedule.contact(s)[:, 1], [True, True, True, True, False, False])
    np.testing.assert_array_equal(schedule.activation(s), schedule.contact(s).astype(float))
    assert schedule.switches() == [(0, 0.2, "make"), (1, 0.5, "break")]


@pytest.mark.parametrize(
    ("lifted", "window", "message"),
    [((((0.5, 0.2),),), 0.0, "0 <= s0 < s1 <= 1"), ((((0.1, 0.2), (0.25, 0.3)),), 0.05, "closer than two windows"),
     ((((0.1, 0.2),),), 1.5, "window")],
)  # fmt: skip
def test_bad_schedules_are_named(lifted, window, message):
    with pytest.raises(ValueError, match=message):
        ContactSchedule(lifted, window)


def test_lifted_chains_leave_the_closed_chain():
    """On the crawl, a lifted leg's rows of Γ are zero and its torques are its own g(q); its cone carries nothing."""
    from benchmarks.run.prepare import prepare_case

    case = get_case("solo12-crawl-path").every(6)
    prepared = prepare_case(case)
    touching = case.schedule.contact(case.parameter)
    assert (~touching).any()
    for leg in range(4):
        rows = prepared.kinematics.gamma[~touching[:, leg]][:, 3 * leg : 3 * leg + 3]
        assert np.all(rows == 0)
    where, torques = prepared.lifted_torques()
    np.testing.assert_array_equal(where, np.repeat(~touching, 3, axis=1))
    np.testing.assert_allclose(torques[where], prepared.kinematics.gravity_torques[where])
    cones = prepared.cones
    assert np.all(cones.force_maps[~touching] == 0) and np.all(cones.max_normal[~touching] == 0)


@pytest.fixture(scope="module")
def crawl_run(tmp_path_factory):
    case = get_case("solo12-crawl-path").every(2)
    names = ["min-norm", "socp", "socp-normal-ramp", "socp-weight-ramp", "socp-smooth"]
    return run([case], names, output_root=tmp_path_factory.mktemp("crawl"), run_id="crawl", progress=False, variants=False)


def _load_rows(folder, name, load=0):
    frame = pd.read_csv(RunPaths(folder).points("solo12-crawl-path", name))
    return frame[frame["load"] == load].reset_index(drop=True)


@pytest.mark.integration
def test_the_feet_carry_the_whole_robot(crawl_run):
    """Σ f_n of the feet in contact is the whole robot's weight (Pinocchio's total mass of the URDF, body and legs,
    lifted legs included) plus the body's vertical inertial force m a_z, which the horizontal circle leaves zero."""
    import pinocchio

    model = pinocchio.buildModelFromUrdf(robot_file("solo12"), pinocchio.JointModelFreeFlyer())  # the body on a joint of its own
    total = pinocchio.computeTotalMass(model)
    analysis = pd.read_csv(RunPaths(crawl_run.folder).analysis("solo12-crawl-path"))
    for name in ("min-norm", "socp", "socp-weight-ramp"):
        rows = _load_rows(crawl_run.folder, name)
        ok = rows["status"] == "OK"
        forces = rows[[f"normal_force_{k}" for k in range(1, 5)]].to_numpy()[ok]
        np.testing.assert_allclose(forces.sum(axis=1), total * 9.81, rtol=1e-6)
        lifted = analysis[[f"contact_{k}" for k in range(1, 5)]].to_numpy()[ok] == 0
        assert np.all(forces[lifted] == 0)


def _steps(values):
    kept = np.flatnonzero(np.isfinite(values).all(axis=1))
    return kept[:-1], kept[1:], np.abs(values[kept[1:]] - values[kept[:-1]]).max(axis=1)


@pytest.mark.integration
def test_transition_metrics_follow_from_the_files(crawl_run):
    summary = pd.read_csv(crawl_run.folder / "summary.csv")
    analysis = pd.read_csv(RunPaths(crawl_run.folder).analysis("solo12-crawl-path"))
    inside = analysis["in_transition"].to_numpy() == 1
    for name in ("min-norm", "socp", "socp-normal-ramp", "socp-weight-ramp", "socp-smooth"):
        rows = _load_rows(crawl_run.folder, name)
        answered = rows["status"].isin(["OK", "UNBALANCED"]).to_numpy()
        torques = np.where(answered[:, None], rows[[f"tau_{i}" for i in range(1, 13)]].to_numpy(), np.nan)
        forces = np.where(answered[:, None], rows[[f"normal_force_{k}" for k in range(1, 5)]].to_numpy(), np.nan)
        row = summary[(summary["distributor"] == name) & (summary["load"] == 0)].iloc[0]
        for values, column in ((torques, "step"), (forces, "force_step")):
            start, end, size = _steps(values)
            windowed = inside[start] | inside[end]
            assert row[f"{column}_in_windows"] == pytest.approx(size[windowed].max(), rel=1e-9)
            assert row[f"{column}_away"] == pytest.approx(size[~windowed].max(), rel=1e-9)
        start, end, size = _steps(torques)
        s = rows["s"].to_numpy()
        assert row["lipschitz_ratio"] == pytest.approx((size / (s[end] - s[start])).max() / np.nanmax(np.abs(torques)), rel=1e-9)
        assert row["window_failed"] == int((inside & (rows["status"] != "OK")).sum())


@pytest.mark.integration
def test_the_ramps_soften_the_touch_down(crawl_run):
    """The instant switch (socp) moves a foot's normal force by more in one step than either ramp does, by at least
    1.5×; equilibrium, limits and the exact cones hold at every OK point, inside the windows too."""
    summary = pd.read_csv(crawl_run.folder / "summary.csv").set_index(["distributor", "load"])
    for load in range(9):
        instant = summary.loc[("socp", load), "force_step_in_windows"]
        for remedy in ("socp-normal-ramp", "socp-weight-ramp"):
            assert instant >= 1.5 * summary.loc[(remedy, load), "force_step_in_windows"]
            assert summary.loc[(remedy, load), "window_cone_violation"] <= 1e-6
            assert summary.loc[(remedy, load), "window_max_residual"] <= 1e-7
            assert summary.loc[(remedy, load), "window_limit_violation"] <= 1e-7


@pytest.mark.integration
def test_the_ramp_claim_is_measured_from_the_summary(crawl_run):
    """The claim's value is the worst ratio of a ramp's force step in the windows to socp's, recomputed here."""
    from benchmarks.suite.claims import evaluate_claims

    summary = pd.read_csv(crawl_run.folder / "summary.csv").set_index(["distributor", "load"])["force_step_in_windows"]
    expected = max(
        summary[(remedy, load)] / summary[("socp", load)]
        for remedy in ("socp-normal-ramp", "socp-weight-ramp")
        for load in range(9)
    )
    row = evaluate_claims(crawl_run.folder).set_index("claim_id").loc["ramps-soften-touch-down"]
    assert row["value"] == pytest.approx(expected, rel=1e-12)
    assert row["holds"] == ("yes" if expected <= 1 / 1.5 else "no")
    # a ramp that leaves instances unanswered (its bounds too tight to carry the load) softens nothing: the claim fails
    written = (crawl_run.folder / "summary.csv").read_bytes()
    edited = pd.read_csv(crawl_run.folder / "summary.csv", keep_default_na=False)
    at = (edited["distributor"] == "socp-normal-ramp") & (edited["load"].astype(int) == 3)
    edited.loc[at, "OK"] = edited.loc[at, "OK"].astype(int) - 5
    edited.to_csv(crawl_run.folder / "summary.csv", index=False)
    try:
        row = evaluate_claims(crawl_run.folder).set_index("claim_id").loc["ramps-soften-touch-down"]
        assert row["holds"] == "no" and "socp-normal-ramp leaves 5 of" in row["note"]
    finally:
        (crawl_run.folder / "summary.csv").write_bytes(written)


WALKER = """
[[case]]
name = "my-walker"
mechanism = "urdf-chains"
path = {{ start = [0.0, -0.02, 0.22, 0.0, 0.0, 0.0], end = [0.0, 0.02, 0.22, 0.0, 0.0, 0.0], points = 21 }}
loads = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
weight = true
lower = -2.7
upper = 2.7
distributors = ["socp-weight-ramp"]
contacts = {{ gait = {{ chains = 4, cycles = 1, duty = 0.75, phases = [0.0, 0.5, 0.25, 0.75] }}, window = 0.1 }}

[case.parameters]
mass = 1.5
chains = [{chains}]
"""


@pytest.mark.integration
def test_a_case_file_with_a_gait_runs(tmp_path):
    """A walker of the user's own (Solo12's legs at a wider stance of its own, a lighter body) with a crawl gait from
    its case file: it runs, every point is a row with its status, and a lifted foot carries nothing."""
    from benchmarks.suite.case_files import load_case_file

    IDENTITY = "[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]"  # noqa: N806
    feet = {"FL": (0.21, 0.16), "FR": (0.21, -0.16), "HL": (-0.21, 0.16), "HR": (-0.21, -0.16)}
    tables = []
    for leg, (x, y) in feet.items():
        knee = 1.0 if leg.startswith("F") else -1.0
        tables.append(
            f'{{ urdf = "solo12", base = {IDENTITY}, tip_frame = "{leg}_FOOT", actuated = ["{leg}_HAA", "{leg}_HFE", "{leg}_KFE"], '
            f'contact = "point", mount = "object", contact_point = [{x}, {y}, 0.0], friction = 0.6, min_normal = 0.5, '
            f'rest = [0.0, {0.8 * knee}, {-1.6 * knee}], name = "{leg}" }}'
        )
    path = tmp_path / "walker.toml"
    path.write_text(WALKER.format(chains=", ".join(tables)), encoding="utf-8")
    (case,) = load_case_file(path)
    assert case.schedule.lifted[0] == ((0.75, 1.0),)
    result = run([case], ["socp", "min-norm"], output_root=tmp_path, run_id="walker", progress=False, variants=False)
    analysis = pd.read_csv(RunPaths(result.folder).analysis("my-walker"))
    for name in ("socp", "min-norm", "socp-weight-ramp"):
        rows = pd.read_csv(RunPaths(result.folder).points("my-walker", name))
        assert len(rows) == 21 and rows["status"].notna().all()
        forces = rows[[f"normal_force_{k}" for k in range(1, 5)]].to_numpy()
        lifted = analysis[[f"contact_{k}" for k in range(1, 5)]].to_numpy() == 0
        answered = (rows["status"] == "OK").to_numpy()
        assert lifted.any() and np.all(forces[answered][lifted[answered]] == 0)


def test_a_contact_made_at_a_window_boundary_carries_nothing_yet():
    """On the regrasp at s = 0.6, where the index finger grasps again: its activation is 0, not the 7e-16 that
    (s − s₁)/W rounds to; and the weight ramp given that rounding anyway answers as at a = 0, its limit (socp with
    the contact carrying nothing), where ρ = 10¹⁵/‖A‖² had left the interior-point answer at ten times the optimum."""
    from dataclasses import replace

    from distributors.methods.contact.transitions import ContactWeightRamp

    case = get_case("allegro-regrasp-path")
    index = int(np.argmin(np.abs(case.parameter - 0.6)))
    assert case.schedule.activation(case.parameter)[index, 0] == 0.0 and case.schedule.contact(case.parameter)[index, 0]
    kinematics = case.kinematics()
    made = case.scheduled_cones(case.mechanism.friction_cones(kinematics, case.points)).subset(np.array([index]))
    rounded = replace(made, activation=np.array([[7.4e-16, 1.0, 1.0, 1.0]]))
    gamma, wrench = kinematics.gamma[index : index + 1], case.wrench(0, kinematics=kinematics)[index : index + 1]
    limits = {"lower": case.lower, "upper": case.upper}
    ramp = distributors.get("socp-weight-ramp").distribute(gamma, wrench, cones=rounded, **limits)
    limit = distributors.get("socp").distribute(gamma, wrench, cones=ContactWeightRamp.carrying(made), **limits)
    assert ramp.ok.all() and limit.ok.all()
    cost = [0.5 * float(result.torques[0] @ result.torques[0]) for result in (ramp, limit)]
    assert cost[0] == pytest.approx(cost[1], rel=1e-5)


@pytest.mark.integration
def test_the_regrasp_lets_go_with_the_finger_and_keeps_the_cones(tmp_path):
    """On the hand's regrasp (every other point): every instance is answered; while lifted, the index finger carries
    nothing and its torques are its own g(q) (the file's g columns); the cone methods keep the cones in the windows; and
    the claim ``ramps-soften-regrasp`` is the worst ratio of the ramps' in-window force steps to the instant switch's,
    recomputed here from the summary (whether it holds is the full run's finding: here a window has three points)."""
    from benchmarks.suite.claims import evaluate_claims

    case = get_case("allegro-regrasp-path").every(2)
    names = ["socp", "socp-normal-ramp", "socp-weight-ramp", "qp-cones"]
    result = run([case], names, output_root=tmp_path, run_id="regrasp", progress=False, variants=False)
    paths = RunPaths(result.folder)
    analysis = pd.read_csv(paths.analysis("allegro-regrasp-path"))
    lifted = analysis["contact_1"].to_numpy() == 0
    assert lifted.sum() >= 3
    summary = pd.read_csv(paths.summary).set_index(["distributor", "load"])
    for name in names:
        rows = pd.read_csv(paths.points("allegro-regrasp-path", name))
        assert (rows["status"] == "OK").all()
        for _, frame in rows.groupby("load"):
            off = lifted[frame["point"].to_numpy()]
            assert np.all(frame["normal_force_1"].to_numpy()[off] == 0)
            torques = frame[[f"tau_{k}" for k in range(1, 5)]].to_numpy()[off]
            np.testing.assert_array_equal(torques, frame[[f"g_{k}" for k in range(1, 5)]].to_numpy()[off])
        assert (summary.loc[name, "window_cone_violation"] <= 1e-7).all()
        assert (summary.loc[name, "window_failed"] == 0).all()
    ratio = summary.loc["socp-normal-ramp", "force_step_in_windows"] / summary.loc["socp", "force_step_in_windows"]
    claim = evaluate_claims(result.folder).set_index("claim_id").loc["ramps-soften-regrasp"]
    weight = summary.loc["socp-weight-ramp", "force_step_in_windows"] / summary.loc["socp", "force_step_in_windows"]
    assert float(claim["value"]) == pytest.approx(max(ratio.max(), weight.max()))
    assert (claim["holds"] == "yes") == (max(ratio.max(), weight.max()) <= 1 / 1.5)
