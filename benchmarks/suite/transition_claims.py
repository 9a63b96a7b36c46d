"""Our claims about contacts made and broken, and about cable tensions where a cable goes slack, measured from a run.

They are findings of the suite rather than of the paper: a ramp over the transition window against the instant switch
on the crawl (``solo12-crawl-path``) and on the hand's regrasp (``allegro-regrasp-path``), and the analytic centre
against the improved closed form's regime switches on the slack path (``ipanema2-slack-path``).
:data:`benchmarks.suite.claims.CLAIMS` lists them with the paper's.
"""

from __future__ import annotations

import numpy as np

from benchmarks.run.reader import MissingData, RunFiles

CRAWL = "solo12-crawl-path"
RAMP_FACTOR = 1.5
"""A ramp softens a switch when the largest per-step change of a contact's normal force in the transition windows is at
least this many times smaller than the instant switch's (socp), at every load."""


REGRASP = "allegro-regrasp-path"


def ramps_soften(files: RunFiles, case: str = CRAWL) -> tuple[float, bool, str]:
    """The worst ratio, over loads and both ramps, of a ramp's ``force_step_in_windows`` to socp's on ``case``; the
    claim also needs each ramp to answer (OK) every instance the instant switch answers: a step bridged across
    instances a ramp leaves unanswered is no softer switch."""
    ratios, short = {}, {}
    for remedy in ("socp-normal-ramp", "socp-weight-ramp"):
        loads = range(files.load_count(case))
        rows = [(files.summary_row(case, remedy, load), files.summary_row(case, "socp", load)) for load in loads]
        ratios[remedy] = max(float(own["force_step_in_windows"]) / float(instant["force_step_in_windows"]) for own, instant in rows)
        missing = max(int(instant["OK"]) - int(own["OK"]) for own, instant in rows)
        if missing > 0:
            short[remedy] = (missing, int(rows[0][1]["points"]))
    value = max(ratios.values())
    parts = [f"{name}: {ratio:.2f} of the instant switch's largest step (worst load)" for name, ratio in ratios.items()]
    parts += [f"{name} leaves {count} of {size} instances unanswered that socp answers" for name, (count, size) in short.items()]
    return value, value <= 1 / RAMP_FACTOR and not short, "; ".join(parts)


def ramps_soften_regrasp(files: RunFiles) -> tuple[float, bool, str]:
    """:func:`ramps_soften` on the hand's regrasp, where the index finger lets go and grasps again."""
    return ramps_soften(files, REGRASP)


SLACK = "ipanema2-slack-path"
SWITCH_REACH = 0.05
"""A break of the tensions belongs to a regime switch of the closed form when it lies within this much s of it."""

AT_BOUND = 1e-9
"""A tension within this share of the tension range of a bound is at it (the improved closed form sets it exactly)."""


def clamp_switches(files: RunFiles, case: str, name: str, load: int) -> list[float]:
    """The s (midway) of each step between consecutive OK points across which the set of tensions of ``name`` at a
    bound changes: where a closed form switches regime."""
    frame = files.points(case, name, load)
    frame = frame[frame["status"] == "OK"]
    meta = files.case_metadata(case)
    lower, upper = np.asarray(meta["lower"], dtype=float), np.asarray(meta["upper"], dtype=float)
    tensions = frame[[column for column in frame.columns if column.startswith("tau_")]].to_numpy(dtype=float)
    tolerance = AT_BOUND * float(np.max(upper - lower))
    clamped = (np.abs(tensions - lower) <= tolerance) | (np.abs(tensions - upper) <= tolerance)
    changed = np.flatnonzero((clamped[1:] != clamped[:-1]).any(axis=1))
    s = frame["s"].to_numpy(dtype=float)
    return [float((s[index] + s[index + 1]) / 2) for index in changed]


def centre_continuous_at_slack(files: RunFiles) -> tuple[float, bool, str]:
    """Breaks (confirmed jumps and kinks) of the analytic centre's tensions near the improved closed form's regime
    switches, over loads; the claim needs switches, and the closed form's own breaks there to show that the measure
    sees them."""
    switches: list[float] = []
    near = {"analytic-centre": 0, "cable-improved-closed-form": 0, "p-norm": 0}
    for load in range(files.load_count(SLACK)):
        here = clamp_switches(files, SLACK, "cable-improved-closed-form", load)
        switches += here
        for name in near:
            jumps, kinks = files.breaks(SLACK, name, load)
            near[name] += sum(any(abs(place - switch) <= SWITCH_REACH for switch in here) for place in jumps + kinks)
    if not switches:  # a claim about the switches says nothing on a path without one
        raise MissingData(f"needs a regime switch of cable-improved-closed-form on {SLACK!r}; this path has none")
    closed = files.points(SLACK, "cable-closed-form", 0)
    held = int((closed["status"] == "OK").sum())
    value = float(near["analytic-centre"])
    holds = near["cable-improved-closed-form"] > 0 and value == 0
    where = ", ".join(f"{place:.3f}" for place in sorted(set(np.round(switches, 3)))) or "none"
    note = (
        f"{len(switches)} regime switches of cable-improved-closed-form over the loads (s = {where}); breaks confirmed by "
        f"refinement within {SWITCH_REACH:g} of them: cable-improved-closed-form {near['cable-improved-closed-form']}, "
        f"p-norm {near['p-norm']}, analytic-centre {near['analytic-centre']}; cable-closed-form within its bounds at "
        f"{held} of {len(closed)} points ({files.case_metadata(SLACK)['load_labels'][0]})"
    )
    return value, holds, note
