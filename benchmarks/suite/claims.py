"""The paper's claims about Figs. 3 and 4, and our own findings, measured from a run's files.

Each claim becomes one row of ``claims.csv``: what is claimed, where, what we
measured, the number, the criterion and whether it holds. A claim whose data
is not in the run (a case or distributor left out) is a row that says so.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.analysis import metrics
from benchmarks.run.reader import MissingData, RunFiles
from benchmarks.suite.transition_claims import (
    CRAWL,
    RAMP_FACTOR,
    REGRASP,
    SLACK,
    centre_continuous_at_slack,
    ramps_soften,
    ramps_soften_regrasp,
)
from run_format import RunPaths

PATH_1 = "paper-horizontal"
PATH_2 = "paper-vertical"

SAME_PEAK_TOLERANCE = 0.10
"""'Approximately the same' maximum torque: within 10 % (our reading of the paper's words)."""

IDENTITY_TOLERANCE = 1e-9
"""Relative agreement that counts as equal for μ² against min-norm."""

EQUILIBRIUM_BROKEN = 1e-6
"""A relative residual above this breaks equilibrium (every sound method stays near 1e-15)."""


@dataclass(frozen=True)
class Claim:
    """A claim and how to measure it: ``measure`` returns (value, holds, note)."""

    claim_id: str
    claim: str
    source: str
    case: str
    measure_text: str
    criterion: str
    measure: Callable[[RunFiles], tuple[float, bool, str]]


def _peak(torques: np.ndarray) -> float:
    return metrics.magnitude(torques)["peak_torque"]


def _best_rcond(files: RunFiles, case: str) -> tuple[float, bool, str]:
    analysis = files.analysis(case)
    columns = [column for column in analysis.columns if column.startswith("rcond_")]
    best = analysis[columns].max(axis=1, skipna=True).to_numpy()
    worst = int(np.nanargmin(best))
    return float(np.nanmin(best)), True, f"lowest at s = {analysis['s'].iloc[worst]:.3f}"


def _rcond_claim(case: str, threshold: float) -> Callable[[RunFiles], tuple[float, bool, str]]:
    def measure(files: RunFiles) -> tuple[float, bool, str]:
        value, _, note = _best_rcond(files, case)
        return value, value >= threshold, note

    return measure


def _u12_versus_u34(files: RunFiles) -> tuple[float, bool, str]:
    analysis = files.analysis(PATH_1)
    u12 = analysis[["u_1-2_tau1", "u_1-2_tau2"]].abs().max(axis=1).to_numpy()
    u34 = analysis[["u_3-4_tau3", "u_3-4_tau4"]].abs().max(axis=1).to_numpy()
    ratio = float(np.nanmax(u12) / np.nanmax(u34))
    share = float(np.nanmean(u12 < u34))
    return (
        ratio,
        ratio < 1,
        f"peak ‖u12‖∞ = {np.nanmax(u12):.3g}, peak ‖u34‖∞ = {np.nanmax(u34):.3g}; "
        f"‖u12‖∞ < ‖u34‖∞ at {100 * share:.0f} % of the points",
    )


def _mu_versus_r(case: str) -> Callable[[RunFiles], tuple[float, bool, str]]:
    def measure(files: RunFiles) -> tuple[float, bool, str]:
        mu, r = _peak(files.torques(case, "mu")), _peak(files.torques(case, "r"))
        return mu / r, mu < r, f"peak |τ|: mu {mu:.4g}, r {r:.4g}"

    return measure


def _named(files: RunFiles, case: str, places: list[float]) -> str:
    """'0.500 (A), 0.731': each place with the letter of a singularity crossing within 0.01 of it."""
    crossings = files.crossings(case) if places else {}
    named = []
    for place in places:
        letters = [letter for letter, s in crossings.items() if abs(s - place) <= 0.01]
        named.append(f"{place:.3f}" + (f" ({', '.join(letters)})" if letters else ""))
    return ", ".join(named) or "none"


def _mu_smooth_path1(files: RunFiles) -> tuple[float, bool, str]:
    jumps, kinks = files.breaks(PATH_1, "mu")
    note = f"jumps in value at s = {_named(files, PATH_1, jumps)}; kinks (slope breaks) at s = {_named(files, PATH_1, kinks)}"
    return float(len(jumps) + len(kinks)), not jumps and not kinks, note


def _mu2_smoother(files: RunFiles) -> tuple[float, bool, str]:
    mu_jumps, mu_kinks = files.breaks(PATH_2, "mu")
    mu2_jumps, mu2_kinks = files.breaks(PATH_2, "mu2")
    parameter = files.points(PATH_2, "mu")["s"].to_numpy()
    rough_mu = metrics.smoothness(files.torques(PATH_2, "mu"), parameter)["roughness"]
    rough_mu2 = metrics.smoothness(files.torques(PATH_2, "mu2"), parameter)["roughness"]
    breaks_mu, breaks_mu2 = len(mu_jumps) + len(mu_kinks), len(mu2_jumps) + len(mu2_kinks)
    holds = breaks_mu2 < breaks_mu and rough_mu2 < rough_mu
    return (
        float(breaks_mu2),
        holds,
        (
            f"jumps + kinks: mu2 {breaks_mu2}, mu {breaks_mu} (mu jumps at s = {_named(files, PATH_2, mu_jumps)}); "
            f"roughness: mu2 {rough_mu2:.3g}, mu {rough_mu:.3g}"
        ),
    )


def _mu_kind_of_discontinuity(files: RunFiles) -> tuple[float, bool, str]:
    jumps, kinks = files.breaks(PATH_2, "mu")
    note = (
        f"eq. (14) with ρ = μ jumps in value at s = {_named(files, PATH_2, jumps)} (μ_S·u_S changes sign with det Γ_S); "
        f"kinks at s = {_named(files, PATH_2, kinks)}. See eq15-as-printed-draws-fig-4d for what the figure shows"
    )
    return float(len(jumps)), not jumps and bool(kinks), note


def _crossing_records(files: RunFiles, case: str) -> list[dict[str, Any]]:
    """The singularity crossings of ``case`` (crossings.csv), one record per crossing letter."""
    path = RunPaths(files.folder).crossings
    crossings = pd.read_csv(path, dtype={"crossing": str, "set": str}) if path.exists() else pd.DataFrame()
    if crossings.empty or case not in set(crossings["case"]):
        raise MissingData(f"needs the singularity crossings of case {case!r}")
    return crossings[crossings["case"] == case].drop_duplicates("crossing").to_dict("records")


def _mu_shares(files: RunFiles, case: str) -> tuple[np.ndarray, list[str], np.ndarray]:
    """s (N,), the set labels and each set's share of the μ weights (N, C) along ``case`` (eq. 14's ρ_S / Σ ρ)."""
    analysis = files.analysis(case)
    columns = [column for column in analysis.columns if column.startswith("mu_")]
    weights = analysis[columns].to_numpy(dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        shares = weights / np.nansum(weights, axis=1, keepdims=True)
    return analysis["s"].to_numpy(dtype=float), [column[3:] for column in columns], shares


def _share_near(s: np.ndarray, share: np.ndarray, record: dict[str, Any], case: str, which: str) -> tuple[float, float]:
    """The least share within ±BAND_HALF_WIDTH of a crossing and the median share away from it (MissingData where the
    band or the rest holds no finite share: too coarse a path gives no verdict rather than a NaN one)."""
    band = np.abs(s - float(record["s"])) <= metrics.BAND_HALF_WIDTH
    inside, outside = share[band], share[~band]
    if not (np.isfinite(inside).any() and np.isfinite(outside).any()):
        raise MissingData(
            f"no finite μ weight share of {which} within ±{metrics.BAND_HALF_WIDTH} of crossing "
            f"{record['crossing']} (s = {float(record['s']):.4g}) or away from it on case {case!r}: sample the path finer"
        )
    return float(np.nanmin(inside)), float(np.nanmedian(outside))


STATIC_GROWTH_LIMIT = 2.0
"""'Avoids' a static singularity: the peak torque within ±BAND_HALF_WIDTH of the crossing stays within this factor of
the peak away from every crossing. A method that keeps the crossed set grows like 1 / det Γ_S there (its basic solution
alone is shown beside it in the note)."""


def _peak_rows(torques: np.ndarray) -> np.ndarray:
    """max_j |τ_j| of each row (N,), NaN where a row is not wholly answered."""
    answered = np.isfinite(torques).all(axis=1)
    return np.where(answered, np.abs(np.where(np.isfinite(torques), torques, 0.0)).max(axis=1, initial=0.0), np.nan)


def _jump_across(s: np.ndarray, torques: np.ndarray, at: float) -> float:
    """max_j |τ_j| change between the answered points just before and just after s = ``at``."""
    answered = np.isfinite(torques).all(axis=1)
    before = np.flatnonzero(answered & (s < at - 1e-12))
    after = np.flatnonzero(answered & (s > at + 1e-12))
    if before.size == 0 or after.size == 0:
        return np.nan
    return float(np.abs(torques[after[0]] - torques[before[-1]]).max())


def _mu_avoids_static(files: RunFiles) -> tuple[float, bool, str]:
    """Bounded torques at the static crossings (this can fail: a scheme that keeps the crossed set grows there), and,
    as the price, how far the μ torques jump across each (the weights of eq. 14 switch the crossed set off abruptly)."""
    found = [record for record in _crossing_records(files, PATH_2) if record["kind"] == "static"]
    if not found:
        raise MissingData(f"needs static crossings on case {PATH_2!r}")
    s = files.points(PATH_2, "mu")["s"].to_numpy(dtype=float)
    torques = files.torques(PATH_2, "mu")
    peaks = _peak_rows(torques)
    analysis = files.analysis(PATH_2)
    near_any = np.zeros(s.size, dtype=bool)
    for record in found:
        near_any |= np.abs(s - float(record["s"])) <= metrics.BAND_HALF_WIDTH
    away = float(np.nanmax(peaks[~near_any], initial=0.0))
    if away <= 0.0 or not np.isfinite(away):
        raise MissingData(f"needs answered mu torques away from the static crossings of case {PATH_2!r}")
    worst, notes = 0.0, []
    for record in found:
        band = np.abs(s - float(record["s"])) <= metrics.BAND_HALF_WIDTH
        growth = float(np.nanmax(peaks[band], initial=0.0)) / away
        worst = max(worst, growth)
        jump = _jump_across(s, torques, float(record["s"])) / float(np.nanmax(peaks))
        alone = [column for column in analysis.columns if column.startswith(f"u_{record['set']}_tau")]
        basic = _peak_rows(analysis[alone].to_numpy(dtype=float)) if alone else np.full(s.size, np.nan)
        basic_growth = float(np.nanmax(basic[band]) / np.nanmax(basic[~near_any])) if alone else np.nan
        notes.append(
            f"{record['crossing']}: peak {growth:.3g}× the peak elsewhere (set {record['set']} alone: {basic_growth:.3g}×), "
            f"a jump of {jump:.0%} of the peak across it"
        )
    note = "; ".join(notes) + ". The crossed set's μ share is 0 there by definition (μ_S = |det Γ_S|); the torques stay bounded"
    return worst, worst <= STATIC_GROWTH_LIMIT, note


KINEMATIC_SHARE_DROP = 0.1
"""'Favours' the kinematic singularity: the sets that leave out the singular chain's joints keep at most this fraction
of their usual (median) share of the μ weight near it."""


def _mu_favours_kinematic(files: RunFiles) -> tuple[float, bool, str]:
    """At a kinematic singularity the sets with the singular chain's joints grow in |det Γ_S| (its joint rates blow
    up), so μ hands them the load: the signature is that the sets without that chain lose their share."""
    found = [record for record in _crossing_records(files, PATH_1) if record["kind"] == "kinematic"]
    if not found:
        raise MissingData(f"needs kinematic crossings on case {PATH_1!r}")
    s, labels, shares = _mu_shares(files, PATH_1)
    worst, notes = 0.0, []
    for record in found:
        chain = set(str(record["set"]).replace(",", "-").split("-"))
        without = [k for k, label in enumerate(labels) if not chain & set(label.split("-"))]
        if not without:
            raise MissingData(f"every primary set of case {PATH_1!r} holds a joint of set {record['set']}")
        which = "the sets " + ", ".join(labels[k] for k in without)
        part = shares[:, without]
        summed = np.where(np.isfinite(part).any(axis=1), np.nansum(part, axis=1), np.nan)
        near, elsewhere = _share_near(s, summed, record, PATH_1, which)
        ratio = near / elsewhere if elsewhere > 0 else np.inf
        worst = max(worst, ratio)
        notes.append(f"{record['crossing']}: {which} keep {near:.2g} of the μ weight near it, {elsewhere:.2g} (median) elsewhere")
    note = "; ".join(notes) + f" (set {found[0]['set']} holds the singular chain's joints)"
    return worst, worst <= KINEMATIC_SHARE_DROP, note


FIG_4D_CROSSINGS = ("C", "D", "B")
"""Where Fig. 4(d) shows its slope breaks: the static singularities path 2 crosses."""


def _printed_eq15_draws_fig_4d(files: RunFiles) -> tuple[float, bool, str]:
    jumps, kinks = files.breaks(PATH_2, "eq15-as-printed")
    crossings = files.crossings(PATH_2)
    missing = [letter for letter in FIG_4D_CROSSINGS if letter not in crossings]
    if missing:
        raise MissingData(f"needs the crossings {', '.join(missing)} of case {PATH_2!r}")
    kinked = [letter for letter in FIG_4D_CROSSINGS if any(abs(crossings[letter] - place) <= 0.01 for place in kinks)]
    residual = float(files.points(PATH_2, "eq15-as-printed")["relative_residual"].max())
    holds = not jumps and len(kinked) == len(FIG_4D_CROSSINGS) and residual > EQUILIBRIUM_BROKEN
    note = (
        f"eq. (15) as printed: no jumps{'' if not jumps else ' except at s = ' + _named(files, PATH_2, jumps)}, kinks at "
        f"s = {_named(files, PATH_2, kinks)}, largest relative residual {residual:.3g}: continuous torques with slope "
        "breaks at C, D and B, as Fig. 4(d) draws them, from a formula that does not balance the load. Compared: where the "
        "breaks fall and whether the curve jumps, on our five-bar (docs/cases.md), not the figure's values"
    )
    return float(len(kinked)), holds, note


def _same_peak(files: RunFiles) -> tuple[float, bool, str]:
    mu, mu2 = _peak(files.torques(PATH_2, "mu")), _peak(files.torques(PATH_2, "mu2"))
    ratio = mu2 / mu
    return ratio, abs(ratio - 1) <= SAME_PEAK_TOLERANCE, f"peak |τ|: mu2 {mu2:.4g}, mu {mu:.4g}"


def _mu2_is_min_norm(files: RunFiles) -> tuple[float, bool, str]:
    worst = 0.0
    for case in (PATH_1, PATH_2):
        mu2, min_norm = files.torques(case, "mu2"), files.torques(case, "min-norm")
        both = np.isfinite(mu2).all(axis=1) & np.isfinite(min_norm).all(axis=1)
        scale = np.abs(min_norm[both]).max()
        worst = max(worst, float(np.abs(mu2[both] - min_norm[both]).max() / scale))
    return worst, worst <= IDENTITY_TOLERANCE, "largest |τ_mu2 − τ_min-norm| / max |τ_min-norm| over both paths"


def _printed_eq15(files: RunFiles) -> tuple[float, bool, str]:
    printed, signed = 0.0, 0.0
    for case in (PATH_1, PATH_2):
        printed = max(printed, float(files.points(case, "eq15-as-printed")["relative_residual"].max()))
        signed = max(signed, float(files.points(case, "mu-adjugate")["relative_residual"].max()))
    holds = printed > EQUILIBRIUM_BROKEN and signed <= EQUILIBRIUM_BROKEN
    return printed, holds, f"largest relative residual: as printed {printed:.3g}, with the sign of det Γ_S {signed:.3g}"


ONE_SIDED_TOLERANCE = 1e-4
"""Relative agreement of the value at a kinematic singularity with its one-sided limits (extrapolated from 3 points a side)."""


def _one_sided_limits(s: np.ndarray, torques: np.ndarray, at: int) -> tuple[np.ndarray, np.ndarray]:
    """The limits of τ at s[at] from the left and from the right: quadratics through the 3 nearest points on each side."""
    limits = []
    for side in (np.arange(at - 3, at), np.arange(at + 1, at + 4)):
        if side.min() < 0 or side.max() >= len(s) or not np.isfinite(torques[side]).all():
            raise MissingData("needs three answered points on each side of the singular point")
        limits.append(np.array([np.polyval(np.polyfit(s[side], torques[side, j], 2), s[at]) for j in range(torques.shape[1])]))
    return limits[0], limits[1]


def _value_at_kinematic_singularity(files: RunFiles) -> tuple[float, bool, str]:
    worst, notes = 0.0, []
    for name in ("mu", "min-norm"):
        frame = files.points(PATH_1, name)
        messages = frame["message"].to_numpy(dtype=object)
        singular = np.flatnonzero([isinstance(text, str) and text.startswith("kinematic singularity") for text in messages])
        if singular.size == 0:
            raise MissingData(f"case {PATH_1!r} has no point at a kinematic singularity")
        torques = files.torques(PATH_1, name)
        for at in singular:
            if not np.isfinite(torques[at]).all():
                return np.inf, False, f"{name}: no value at s = {frame['s'][at]:.4g} (status {frame['status'][at]})"
            left, right = _one_sided_limits(frame["s"].to_numpy(), torques, at)
            scale = float(np.nanmax(np.abs(torques)))  # the path's peak: τ(A) itself is 0 when the load lies along the arm
            if not scale > 0:
                raise MissingData(f"{name} gives τ = 0 all along case {PATH_1!r}: nothing to compare")
            worst = max(worst, float(max(np.abs(left - torques[at]).max(), np.abs(right - torques[at]).max()) / scale))
            notes.append(f"{name} at s = {frame['s'][at]:.4g}: τ = ({', '.join(f'{x:.4g}' for x in torques[at])})")
    return worst, worst <= ONE_SIDED_TOLERANCE, "; ".join(notes) + " (the force formulation τ = A f, G f = w)"


CLAIMS: list[Claim] = [
    Claim(
        "switching-r-path-1",
        "A switching scheme keeps the best r_ij above 0.3 along path 1",
        "Fig. 3(d), section IV",
        PATH_1,
        "min over s of max over sets of r_ij",
        "≥ 0.3",
        _rcond_claim(PATH_1, 0.3),
    ),
    Claim(
        "switching-r-path-2",
        "A switching scheme keeps the best r_ij above 0.33 along path 2",
        "Fig. 4(c), section IV",
        PATH_2,
        "min over s of max over sets of r_ij",
        "≥ 0.33",
        _rcond_claim(PATH_2, 0.33),
    ),
    Claim(
        "u12-preferable-to-u34",
        "Arm 1 is near a kinematic singularity, so u12 is preferable to u34 on path 1",
        "Fig. 3(b)–(c), section IV",
        PATH_1,
        "peak ‖u12‖∞ / peak ‖u34‖∞",
        "< 1",
        _u12_versus_u34,
    ),
    Claim(
        "mu-less-torque-than-r-path-1",
        "μ weighting needs less torque than r weighting",
        "Fig. 3(e)–(f), section IV",
        PATH_1,
        "peak |τ| of mu / peak |τ| of r",
        "< 1",
        _mu_versus_r(PATH_1),
    ),
    Claim(
        "mu-less-torque-than-r-path-2",
        "μ weighting needs less torque than r weighting (on path 2 too)",
        "ours, after section IV",
        PATH_2,
        "peak |τ| of mu / peak |τ| of r",
        "< 1",
        _mu_versus_r(PATH_2),
    ),
    Claim(
        "mu-smooth-path-1",
        "The μ-weighted torques vary smoothly along path 1",
        "Fig. 3(f), section IV",
        PATH_1,
        "jumps + kinks of mu, confirmed by refinement",
        "= 0",
        _mu_smooth_path1,
    ),
    Claim(
        "mu-slope-discontinuous-path-2",
        "On path 2 the μ-weighted torques are discontinuous only in the slope",
        "Fig. 4(d), section IV",
        PATH_2,
        "jumps in value of mu, confirmed by refinement",
        "= 0, with kinks",
        _mu_kind_of_discontinuity,
    ),
    Claim(
        "eq15-as-printed-draws-fig-4d",
        "Fig. 4(d) (continuous, slope breaks at C, D, B) shows eq. (15) as printed, without sign(det Γ_S)",
        "ours, explaining Fig. 4(d)",
        PATH_2,
        "the shape only, on our geometry (the paper gives no dimensions): crossings C, D, B where eq15-as-printed kinks "
        "(after refinement), no jumps, and a residual; not the figure's numbers",
        f"all 3, no jumps, and relative residual > {EQUILIBRIUM_BROKEN:g}",
        _printed_eq15_draws_fig_4d,
    ),
    Claim(
        "mu-avoids-static-singularities",
        "μ weighting avoids static singularities (B–D on path 2)",
        "section IV",
        PATH_2,
        "peak |τ| of mu within ±0.02 of each static crossing over its peak away from them",
        f"≤ {STATIC_GROWTH_LIMIT:g}",
        _mu_avoids_static,
    ),
    Claim(
        "mu-favours-kinematic-singularities",
        "μ weighting favours kinematic singularities (A on path 1)",
        "section IV",
        PATH_1,
        "least share of the μ weight of the sets without the singular chain's joints near A, over their median share",
        f"≤ {KINEMATIC_SHARE_DROP:g}",
        _mu_favours_kinematic,
    ),
    Claim(
        "mu2-smoother-path-2",
        "With ρ = μ² the torques are much smoother than with μ on path 2",
        "Fig. 4(f), section IV",
        PATH_2,
        "jumps + kinks of mu2 (and roughness) against mu",
        "fewer breaks and lower roughness",
        _mu2_smoother,
    ),
    Claim(
        "mu2-same-peak-path-2",
        "…with approximately the same maximum torque",
        "Fig. 4(f), section IV",
        PATH_2,
        "peak |τ| of mu2 / peak |τ| of mu",
        f"within ±{100 * SAME_PEAK_TOLERANCE:.0f} %",
        _same_peak,
    ),
    Claim(
        "mu-finite-at-kinematic-singularity",
        "The μ-weighted torques have a finite value at the kinematic singularity A itself: the limit from either side",
        "section IV (μ exploits kinematic singularities); ours (force formulation)",
        PATH_1,
        "largest |τ(A) − one-sided limit| / peak |τ| along the path, mu and min-norm (= μ²)",
        f"≤ {ONE_SIDED_TOLERANCE:g}",
        _value_at_kinematic_singularity,
    ),
    Claim(
        "ramps-soften-touch-down",
        "Ramping a new contact's weight or its normal-force bound over a window removes the force jump of an instant "
        "switch at touch-down and lift-off",
        "stack-of-tasks/tsid#88, loco-3d/multicontact-locomotion-planning PR #48, junhyeokahn/PnC",
        CRAWL,
        "largest per-step change of a normal force in the transition windows, socp-normal-ramp and socp-weight-ramp "
        "over socp (instant), worst over loads",
        f"≤ 1/{RAMP_FACTOR:g}, each ramp answering every instance socp answers",
        ramps_soften,
    ),
    Claim(
        "ramps-soften-regrasp",
        "…and on a hand, where a finger lets go of the object and grasps it again while three fingers hold it",
        "as ramps-soften-touch-down; ours (a regrasp on a four-finger hand)",
        REGRASP,
        "largest per-step change of a normal force in the transition windows, socp-normal-ramp and socp-weight-ramp "
        "over socp (instant), worst over loads",
        f"≤ 1/{RAMP_FACTOR:g}, each ramp answering every instance socp answers",
        ramps_soften_regrasp,
    ),
    Claim(
        "analytic-centre-continuous-at-slack",
        "The analytic centre's tensions stay continuous (and smooth) where the closed form switches regime as a cable goes slack",
        "Pott 2014 (the improved closed form, whose clamping switches regime); the analytic centre's continuity over the "
        "wrench-feasible set, as the cable-robot field states it",
        SLACK,
        "breaks (jumps and kinks confirmed by refinement) of analytic-centre within 0.05 in s of a regime switch of "
        "cable-improved-closed-form, over loads",
        "= 0 (with ≥ 1 switch, and the closed form's own breaks found there)",
        centre_continuous_at_slack,
    ),
    Claim(
        "mu2-equals-min-norm",
        "μ² weighting equals the minimum-norm solution Γ(ΓᵀΓ)⁻¹w",
        "ours (Cauchy–Binet)",
        f"{PATH_1}, {PATH_2}",
        "relative difference",
        f"≤ {IDENTITY_TOLERANCE:g}",
        _mu2_is_min_norm,
    ),
    Claim(
        "eq15-as-printed-violates-equilibrium",
        "Eq. (15) as printed (|det| in the denominator) violates equilibrium",
        "ours",
        f"{PATH_1}, {PATH_2}",
        "largest relative residual of eq15-as-printed",
        f"> {EQUILIBRIUM_BROKEN:g} (and mu-adjugate ≤ {EQUILIBRIUM_BROKEN:g})",
        _printed_eq15,
    ),
]
"""Every claim the report checks, in the order it shows them."""

CLAIM_COLUMNS = ["claim_id", "claim", "source", "case", "measure", "value", "criterion", "holds", "note"]


def evaluate_claims(folder: str | Path, *, builtin_only: bool = True) -> pd.DataFrame:
    """Measure every claim from the files of the run in ``folder``.

    ``holds`` is 'yes', 'no' or 'not measured' (the note then says what is missing). With ``builtin_only`` (the
    default) a claim is measured only on the built-in case it names; :mod:`benchmarks.analysis.variants` turns that off.
    """
    files = RunFiles(Path(folder), builtin_only)
    rows: list[dict[str, Any]] = []
    for claim in CLAIMS:
        row = {
            "claim_id": claim.claim_id,
            "claim": claim.claim,
            "source": claim.source,
            "case": claim.case,
            "measure": claim.measure_text,
            "criterion": claim.criterion,
        }
        try:
            value, holds, note = claim.measure(files)
            row.update(value=value, holds="yes" if holds else "no", note=note)
        except MissingData as missing:
            row.update(value=np.nan, holds="not measured", note=str(missing))
        rows.append(row)
    return pd.DataFrame(rows, columns=CLAIM_COLUMNS)
