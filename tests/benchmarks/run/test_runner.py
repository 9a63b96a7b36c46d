"""The runner: what it writes, recomputed independently from the files; failures as rows; usage errors up front."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import distributors
from benchmarks.analysis.singular_points import FORCE_FORM_MESSAGE
from benchmarks.mechanisms import DualArm2R
from benchmarks.run.folders import OutputError, create_run_folder
from benchmarks.run.runner import CROSSING_COLUMNS, SUMMARY_COLUMNS, run
from benchmarks.suite.claims import CLAIMS
from distributors.geometry.primary_sets import primary_sets
from tests.conftest import SMALL_RUN_DISTRIBUTORS, small_cases

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser


def points(run, case, name):
    return pd.read_csv(run.folder / "points" / case / f"{name}.csv.gz")


def torques_of(frame):
    return frame[[c for c in frame.columns if c.startswith("tau_")]].to_numpy()


def test_manifest_and_tables_are_complete(small_run):
    manifest = json.loads((small_run.folder / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["finished"] >= manifest["started"]
    assert manifest["command"] == ["bench", "run", "(test)"]
    for solver in ("quadprog", "daqp", "osqp", "clarabel", "highspy", "cvxpy", "qpsolvers"):
        assert solver in manifest["versions"]
    assert manifest["distributors"] == SMALL_RUN_DISTRIBUTORS
    summary = pd.read_csv(small_run.folder / "summary.csv")
    assert list(summary.columns) == SUMMARY_COLUMNS
    expected_rows = sum(len(case.loads) for case in small_cases()) * len(SMALL_RUN_DISTRIBUTORS)
    assert len(summary) == expected_rows
    assert list(pd.read_csv(small_run.folder / "crossings.csv").columns) == CROSSING_COLUMNS
    ran = summary[summary["run_status"] != "skipped"]
    counts = ran[["OK", "SINGULAR", "INFEASIBLE", "INVALID", "FAILED", "UNBALANCED"]].sum(axis=1)
    np.testing.assert_array_equal(counts.to_numpy(), ran["points"].to_numpy())


def test_a_grid_skips_what_needs_a_trajectory(small_run):
    row = small_run.summary.query("case == 'paper-workspace' and distributor == 'smooth-qp'").iloc[0]
    assert row["run_status"] == "skipped" and "ordered" in row["message"]
    assert not (small_run.folder / "points" / "paper-workspace" / "smooth-qp.csv.gz").exists()


def test_failures_are_rows_and_the_run_goes_on(small_run):
    summary = small_run.summary
    for name, text in (("test-raises", "deliberate failure"), ("test-unbuildable", "not installed")):
        rows = summary[summary["distributor"] == name]
        assert (rows["run_status"] == "failed").all() and rows["message"].str.contains(text).all()
        np.testing.assert_array_equal(rows["FAILED"].to_numpy(), rows["points"].to_numpy())
        frame = points(small_run, "paper-horizontal", name)
        assert len(frame) == 201 and (frame["status"] == "FAILED").all() and frame["message"].str.contains(text).all()
    assert (summary.query("distributor == 'mu2'")["run_status"] == "ran").all()


def test_torques_in_the_csv_balance_the_load(small_run):
    mechanism = DualArm2R.paper()
    for case, ordered in (("paper-horizontal", True), ("paper-vertical", False)):
        for name in ("mu", "mu2", "min-norm", "qp", "min-max", "master-slave"):
            frame = points(small_run, case, name)
            ok = frame["status"].to_numpy() == "OK"
            gamma = mechanism.gamma(frame[["x", "y"]].to_numpy(), ordered=ordered).gamma
            at_singularity = ok & ~np.isfinite(gamma).all(axis=(1, 2))  # Γ unbounded: balanced in the chains' forces
            assert (frame["message"][at_singularity] == FORCE_FORM_MESSAGE).all()
            assert (frame["residual"][at_singularity] <= 1e-12).all()
            ok &= ~at_singularity
            torques = torques_of(frame)
            residual = np.einsum("nrd,nr->nd", gamma[ok], torques[ok]) - np.array([1.0, 2.0])
            assert ok.sum() >= 200
            assert np.abs(residual).max() < 1e-9, (case, name)
            np.testing.assert_allclose(frame["residual"][ok], np.abs(residual).max(axis=1), atol=1e-10)


def test_summary_numbers_follow_from_the_per_point_rows(small_run):
    summary = small_run.summary.set_index(["case", "distributor", "load"])
    for case in ("paper-horizontal", "paper-vertical", "cable-robot-path"):
        for name in ("mu", "r", "min-norm", "min-max"):
            frame = points(small_run, case, name)
            ok = frame["status"] == "OK"
            torques = torques_of(frame)[ok.to_numpy()]
            row = summary.loc[(case, name, 0)]
            assert row["peak_torque"] == pytest.approx(np.abs(torques).max(), rel=1e-10)
            assert row["rms_torque"] == pytest.approx(np.sqrt(np.mean(torques**2)), rel=1e-10)
            assert row["max_norm2"] == pytest.approx(np.linalg.norm(torques, axis=1).max(), rel=1e-10)
            assert row["OK"] == ok.sum()
            # steps between consecutive solved points (an unsolved point is bridged)
            steps = np.abs(np.diff(torques, axis=0)).max(axis=1)
            assert row["max_jump"] == pytest.approx(steps.max(), rel=1e-10)
            assert row["total_variation"] == pytest.approx(np.abs(np.diff(torques, axis=0)).sum(), rel=1e-10)


def test_optimality_gaps(small_run):
    summary = small_run.summary.query("run_status == 'ran'")
    minmax = summary[summary["distributor"] == "min-max"]
    np.testing.assert_allclose(minmax["gap_peak_worst"], 1.0, atol=1e-9)
    limited = summary["case"].str.startswith("cable")  # the one small case with limits (tensions in [0.1, 10])
    minnorm = summary[(summary["distributor"] == "min-norm") & ~limited]
    np.testing.assert_allclose(minnorm["gap_norm_worst"], 1.0, atol=1e-9)
    # with limits the 2-norm bound is the QP's (min ‖τ‖₂ within them), not min-norm's, which leaves them
    np.testing.assert_allclose(summary[(summary["distributor"] == "qp") & limited]["gap_norm_worst"], 1.0, atol=1e-9)
    cable_minnorm = summary[(summary["distributor"] == "min-norm") & limited].iloc[0]
    assert not cable_minnorm["within_limits_all"] and cable_minnorm["gap_norm_worst"] < 1
    balancing = summary[~summary["distributor"].isin(["eq15-as-printed"])].dropna(subset=["gap_peak_worst"])
    unlimited = balancing[~balancing["case"].str.startswith("cable")]
    assert (unlimited["gap_peak_worst"] >= 1 - 1e-9).all()
    assert (unlimited["gap_norm_worst"] >= 1 - 1e-9).all()
    # no answer that keeps to the limits beats the bounds that keep to them
    kept = balancing[balancing["case"].str.startswith("cable") & balancing["within_limits_all"].astype(bool)]
    assert len(kept) >= 3
    assert (kept["gap_peak_worst"] >= 1 - 1e-7).all() and (kept["gap_norm_worst"] >= 1 - 1e-7).all()
    mu2 = summary.query("distributor == 'mu2' and case == 'paper-vertical'").iloc[0]
    assert mu2["gap_norm_worst"] == pytest.approx(1.0, abs=1e-9)


def test_crossings_and_jumps_on_the_vertical_path(small_run):
    crossings = pd.read_csv(small_run.folder / "crossings.csv").query("case == 'paper-vertical' and distributor == 'mu'")
    assert list(crossings.sort_values("s")["crossing"]) == ["C", "D", "B"]
    summary = small_run.summary.set_index(["case", "distributor"])
    assert summary.loc[("paper-vertical", "mu"), "discontinuities"] == 3
    assert summary.loc[("paper-vertical", "mu2"), "discontinuities"] == 0
    assert summary.loc[("paper-horizontal", "mu"), "discontinuities"] == 0
    frame = points(small_run, "paper-vertical", "r")
    peak = np.where(frame["status"] == "OK", np.abs(frame[[c for c in frame.columns if c.startswith("tau_")]]).max(axis=1), np.nan)
    near = np.zeros(len(frame), dtype=bool)
    for s in crossings["s"]:
        near |= np.abs(frame["s"].to_numpy() - s) <= 0.02
    row = summary.loc[("paper-vertical", "r")]
    assert row["band_peak"] == pytest.approx(np.nanmax(peak[near]))
    assert row["away_peak"] == pytest.approx(np.nanmax(peak[~near]))


def test_analysis_file_against_independent_determinants(small_run):
    analysis = pd.read_csv(small_run.folder / "analysis" / "paper-vertical.csv.gz")
    gamma = DualArm2R.paper().gamma(analysis[["x", "y"]].to_numpy(), ordered=False).gamma
    for members in primary_sets(4, 2):
        tag = "-".join(str(m + 1) for m in members)
        np.testing.assert_allclose(analysis[f"det_{tag}"], np.linalg.det(gamma[:, members]), rtol=1e-9, atol=1e-12)
        u = analysis[[f"u_{tag}_tau{m + 1}" for m in members]].to_numpy()
        usable = np.abs(np.linalg.det(gamma[:, members])) > 1e-6
        balanced = np.einsum("nij,ni->nj", gamma[usable][:, members], u[usable])
        np.testing.assert_allclose(balanced, np.broadcast_to([1.0, 2.0], balanced.shape), atol=1e-8)


def test_claims_are_measured(small_run):
    claims = small_run.claims.set_index("claim_id")
    assert len(claims) == len(CLAIMS)
    assert claims.loc["mu2-equals-min-norm", "holds"] == "yes"
    assert claims.loc["eq15-as-printed-violates-equilibrium", "holds"] == "yes"
    # continuous in value, but the slope breaks at the kinematic singularity A (found, and kept, by refinement)
    assert claims.loc["mu-smooth-path-1", "holds"] == "no" and "(A)" in claims.loc["mu-smooth-path-1", "note"]
    assert claims.loc["mu-slope-discontinuous-path-2", "holds"] == "no"  # eq. (14) with ρ = μ jumps at C, D, B
    assert claims.loc["eq15-as-printed-draws-fig-4d", "holds"] == "yes"
    assert claims.loc["mu-avoids-static-singularities", "holds"] == "yes"
    assert claims.loc["mu-favours-kinematic-singularities", "holds"] == "yes"
    assert set(claims["holds"]) <= {"yes", "no", "not measured"}
    on_disk = pd.read_csv(small_run.folder / "claims.csv")
    assert list(on_disk["claim_id"]) == list(claims.index)


def test_claims_without_their_data_say_so(tmp_path):
    result = run(small_cases()[:1], ["mu"], output_root=tmp_path, run_id="partial", progress=False)
    claims = result.claims.set_index("claim_id")
    assert claims.loc["mu2-equals-min-norm", "holds"] == "not measured"
    assert "mu2" in claims.loc["mu2-equals-min-norm", "note"]


def test_usage_errors_come_before_any_work(tmp_path):
    with pytest.raises(distributors.UnknownDistributorError, match="registered"):
        run(small_cases()[:1], ["no-such-method"], output_root=tmp_path / "a")
    assert not (tmp_path / "a").exists()
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(OutputError, match="cannot create the output folder"):
        run(small_cases()[:1], ["mu"], output_root=blocker / "runs")
    create_run_folder(tmp_path / "b", "same")
    with pytest.raises(OutputError, match="already exists"):
        create_run_folder(tmp_path / "b", "same")
    with pytest.raises(ValueError, match="cannot be used as a file name"):
        create_run_folder(tmp_path / "b", "../escape")


def test_run_ids_do_not_collide(tmp_path):
    folders = {create_run_folder(tmp_path).name for _ in range(20)}
    assert len(folders) == 20


def test_what_solvers_claimed_is_kept(small_run):
    summary = small_run.summary.set_index(["case", "distributor"])
    for name in ("qp", "min-max", "smooth-qp"):
        row = summary.loc[("paper-horizontal", name)]
        assert row["claimed_solved"] == row["OK"] and row["correct_when_claimed"] == 1.0
        frame = points(small_run, "paper-horizontal", name)
        assert set(frame["solver_claimed"].dropna()) <= {"yes", "no"}
        assert (frame["solver_claimed"] == "yes").sum() == row["claimed_solved"]
    assert np.isnan(summary.loc[("paper-horizontal", "mu"), "claimed_solved"])
    assert (small_run.summary["timeouts"].fillna(0) == 0).all()


def test_limit_violations_recomputed_from_the_points(small_run):
    """The limit columns of the cable case, from its per-point τ and its limits [0.1, 10] (never from the summary code)."""
    summary = small_run.summary.set_index(["case", "distributor", "load"])
    case = next(name for name in summary.index.get_level_values(0).unique() if name.startswith("cable"))
    for name in ("mu", "min-norm", "qp", "min-max", "switch-mu"):
        frame = points(small_run, case, name)
        ok = (frame["status"] == "OK").to_numpy()
        torques = torques_of(frame)[ok]
        size = np.abs(torques).max(axis=1, keepdims=True)  # each bound's tolerance scale: max(|bound|, ‖τ‖∞)
        outside = ((0.1 - torques) > 1e-8 * np.maximum(0.1, size)) | ((torques - 10.0) > 1e-8 * np.maximum(10.0, size))
        count = int(outside.any(axis=1).sum())
        row = summary.loc[(case, name, 0)]
        assert row["limit_violations"] == count, name
        assert row["limit_violation_fraction"] == pytest.approx(count / ok.sum()), name
        assert bool(row["within_limits_all"]) == (count == 0), name
    assert not summary.loc[(case, "mu", 0)]["within_limits_all"] and summary.loc[(case, "qp", 0)]["within_limits_all"]


def _mu_torques_by_adjugates(gamma: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """Eq. (14) with ρ = μ for d = 2, written out here: Σ_S sign(det Γ_S) adj(Γ_Sᵀ) w / Σ_S |det Γ_S| (μ_S u_S =
    |det| adj w / det), finite also where a set is singular."""
    from itertools import combinations

    torques = np.zeros((gamma.shape[0], gamma.shape[1]))
    total = np.zeros(gamma.shape[0])
    for pair in combinations(range(gamma.shape[1]), 2):
        (a, b), (c, d) = gamma[:, pair[0], :].T, gamma[:, pair[1], :].T  # Γ_S rows: the two actuators
        det = a * d - b * c
        # Γ_Sᵀ = [[a, c], [b, d]]; adj(Γ_Sᵀ) = [[d, -c], [-b, a]]
        adjugate_w = np.stack([d * wrench[:, 0] - c * wrench[:, 1], -b * wrench[:, 0] + a * wrench[:, 1]], axis=1)
        torques[:, list(pair)] += np.sign(det)[:, None] * adjugate_w
        total += np.abs(det)
    return torques / total[:, None]


def test_the_mu_torques_stay_bounded_at_static_crossings_recomputed_from_gamma(small_run):
    """The claim's number (peak near each static crossing over the peak away from them), from τ_μ recomputed here from
    Γ by adjugates, not from the run's files; and the crossed set's own basic solution does grow there."""
    from benchmarks.run.prepare import prepare_case
    from benchmarks.suite.cases import paper_vertical

    prepared = prepare_case(paper_vertical(201))
    gamma, s = prepared.kinematics.gamma, prepared.case.parameter
    wrench = np.broadcast_to(prepared.case.wrench(0, kinematics=prepared.kinematics), (s.size, 2))
    peaks = np.abs(_mu_torques_by_adjugates(gamma, wrench)).max(axis=1)
    static = [where for crossing, where in zip(prepared.crossings, prepared.crossing_s) if crossing.kind == "static"]
    assert len(static) == 3  # B, C and D of Table I
    near = np.zeros(s.size, dtype=bool)
    for where in static:
        near |= np.abs(s - where) <= 0.02
    worst = max(peaks[np.abs(s - where) <= 0.02].max() for where in static) / peaks[~near].max()
    claims = small_run.claims.set_index("claim_id")
    assert claims.loc["mu-avoids-static-singularities", "value"] == pytest.approx(worst, rel=1e-6)
    assert worst < 2.0
    analysis = pd.read_csv(small_run.folder / "analysis" / "paper-vertical.csv.gz")
    for crossing, where in zip(prepared.crossings, prepared.crossing_s):
        if crossing.kind == "static":  # what the measure would say of a scheme that keeps the crossed set
            tag = crossing.set_label.replace(",", "-")
            alone = np.abs(analysis[[c for c in analysis.columns if c.startswith(f"u_{tag}_tau")]].to_numpy()).max(axis=1)
            assert np.nanmax(alone[np.abs(s - where) <= 0.02]) > 2.0 * np.nanmax(alone[~near])


def test_the_sets_without_the_singular_arm_lose_their_share_at_a(small_run):
    """The μ share of set 3-4 (arm 2 alone) near A, from |det Γ_S| recomputed here, against its median elsewhere."""
    from itertools import combinations

    from benchmarks.run.prepare import prepare_case
    from benchmarks.suite.cases import paper_horizontal

    prepared = prepare_case(paper_horizontal(201))
    gamma, s = prepared.kinematics.gamma, prepared.case.parameter
    sets = list(combinations(range(4), 2))
    with np.errstate(invalid="ignore"):  # an unreachable point has a NaN Γ
        weights = np.stack([np.abs(np.linalg.det(gamma[:, list(pair), :])) for pair in sets], axis=1)
        share = weights[:, sets.index((2, 3))] / weights.sum(axis=1)
    (where,) = [w for crossing, w in zip(prepared.crossings, prepared.crossing_s) if crossing.kind == "kinematic"]
    band = np.abs(s - where) <= 0.02
    ratio = np.nanmin(share[band]) / np.nanmedian(share[~band])
    claims = small_run.claims.set_index("claim_id")
    assert claims.loc["mu-favours-kinematic-singularities", "value"] == pytest.approx(ratio, rel=1e-6)
    assert ratio < 0.1


def test_the_force_ellipses_are_the_singular_values_of_each_set():
    """The report's ellipses of eq. (11) against an SVD of Γ_S taken here, at the points chosen."""
    from benchmarks.run.prepare import force_ellipsoids, prepare_case
    from benchmarks.suite.cases import paper_vertical

    prepared = prepare_case(paper_vertical(201))
    data = force_ellipsoids(prepared)
    gamma = prepared.kinematics.gamma
    for label, rows in data["sets"].items():
        pair = [int(i) - 1 for i in label.split("-")]
        for point, (major, minor, angle) in zip(data["points"], rows):
            sigma = np.linalg.svd(gamma[point][pair, :], compute_uv=False)
            assert (major, minor) == pytest.approx(tuple(sigma), rel=1e-10)
            axis = np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
            stretched = np.linalg.norm(gamma[point][pair, :] @ axis)  # along v₁, |Γ_S v₁| = σ₁
            assert stretched == pytest.approx(sigma[0], rel=1e-8)
