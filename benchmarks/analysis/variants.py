"""How robust each verdict on the claims is: the claims measured again on nearby geometries, loads and settings.

The paper gives no dimensions for its example, so our geometry is one choice
among many that show the same singularities. Each verdict is measured again
on :func:`claim_variants`:

- the paper's claims: every link length of the dual arm made 3 % longer and 3 % shorter, one at a time (8 geometries),
  with the paper's load w = (1, 2); our geometry under each of the 8 unit loads of the ring (8 loads);
- the transition claim (``ramps-soften-touch-down``): the crawl with half and twice the ramp's length, with μ = 0.4 and
  1.0 at the feet, and with the body 2 cm lower and higher and circling 1 cm less and more (8 variants);
- the cable continuity claim (``analytic-centre-continuous-at-slack``): the slack path toward another corner, 0.5 m
  lower and higher, and turning by 0.2 rad about z on the way (4 variants).

A variant is measured only when the run measured a claim on a case it varies (a run of the paper's paths measures the
16 paper variants, not the crawl's). The claims table then says in how many of the variants each claim holds
(``holds_in_variants``), and ``claim_variants.csv`` has every verdict.
"""

from __future__ import annotations

import contextlib
import dataclasses
import tempfile
from collections.abc import Callable
from concurrent.futures import as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.mechanisms import DualArm2R
from benchmarks.run.pool import forked_pool
from benchmarks.suite import cases
from benchmarks.suite.cable_cases import SLACK_END, ipanema_slack_path
from benchmarks.suite.claims import evaluate_claims
from benchmarks.suite.transition_cases import CRAWL_HEIGHT, CRAWL_RADIUS, CRAWL_WINDOW, solo12_crawl_path
from distributors.kernels.warmup import Scope
from run_format import RunPaths, worker_count, write_csv

VARIANT_POINTS = 501
"""Points per path in a variant (the claims rest on refinement, not on the sampling)."""

PERTURBATION = 0.03
"""Relative change of one link length in a geometry variant."""

PAPER_DISTRIBUTORS = ("mu", "mu2", "r", "min-norm", "mu-adjugate", "eq15-as-printed")
"""What the paper's claims read."""

CRAWL_DISTRIBUTORS = ("socp", "socp-normal-ramp", "socp-weight-ramp")
"""What the transition claim reads."""

SLACK_DISTRIBUTORS = ("cable-closed-form", "cable-improved-closed-form", "analytic-centre", "p-norm")
"""What the cable continuity claim reads."""

VARIANT_SCOPE = Scope(
    frozenset({(DualArm2R.paper().n_actuators, DualArm2R.paper().task_dim), (12, 6), (8, 6)}), prepared_calls=False
)
"""The compiled kernels the variants' runs need: the dual arm's, the crawl's and the cable robot's batches."""


@dataclass(frozen=True)
class Variant:
    """A variant: its label, a builder of the cases it varies (named as the built-in ones), what runs on them, and
    the built-in cases it varies (it is measured when the run measured a claim on one of them)."""

    label: str
    build: Callable[[], list[cases.Case]]
    distributors: tuple[str, ...]
    varies: tuple[str, ...]


def claim_variants() -> list[Variant]:
    """Every variant: the paper's 16, the crawl's 8, the slack path's 4 (module docstring)."""
    paper = DualArm2R.paper()
    variants = []
    papers = ("paper-horizontal", "paper-vertical")
    for link in range(4):
        for sign in (+1, -1):
            lengths = list(paper.lengths)
            lengths[link] *= 1 + sign * PERTURBATION
            label = f"l{link + 1} {'+' if sign > 0 else '−'}{100 * PERTURBATION:g} %"
            mechanism = DualArm2R(lengths=tuple(lengths), name=f"dual-arm-2R ({label})")
            variants.append(Variant(label, _paths(mechanism=mechanism), PAPER_DISTRIBUTORS, papers))
    loads, labels = cases.load_ring(8)
    for load, label in zip(loads, labels):
        variants.append(Variant(f"w = {label}", _paths(load=load), PAPER_DISTRIBUTORS, papers))
    crawl = (
        ("ramp ×0.5", {"window": CRAWL_WINDOW / 2}),
        ("ramp ×2", {"window": CRAWL_WINDOW * 2}),
        ("μ = 0.4", {"friction": 0.4}),
        ("μ = 1.0", {"friction": 1.0}),
        ("body −2 cm", {"height": CRAWL_HEIGHT - 0.02}),
        ("body +2 cm", {"height": CRAWL_HEIGHT + 0.02}),
        ("circle −1 cm", {"radius": CRAWL_RADIUS - 0.01}),
        ("circle +1 cm", {"radius": CRAWL_RADIUS + 0.01}),
    )
    for label, changes in crawl:
        variants.append(Variant(f"crawl {label}", _built(solo12_crawl_path, **changes), CRAWL_DISTRIBUTORS, ("solo12-crawl-path",)))
    x, y, z = SLACK_END[:3]
    slack = (
        ("toward (−x, −y)", (-x, -y, z, 0.0, 0.0, 0.0)),
        ("z −0.5 m", (x, y, z - 0.5, 0.0, 0.0, 0.0)),
        ("z +0.5 m", (x, y, z + 0.5, 0.0, 0.0, 0.0)),
        ("yaw 0.2 rad", (x, y, z, 0.0, 0.0, 0.2)),
    )
    for label, end in slack:
        variants.append(Variant(f"slack {label}", _built(ipanema_slack_path, end), SLACK_DISTRIBUTORS, ("ipanema2-slack-path",)))
    return variants


def _built(factory: Callable[..., cases.Case], *arguments: Any, **changes: Any) -> Callable[[], list[cases.Case]]:
    def build() -> list[cases.Case]:
        return [factory(*arguments, **changes)]

    return build


def _paths(mechanism: DualArm2R | None = None, load: np.ndarray | None = None) -> Callable[[], list[cases.Case]]:
    def build() -> list[cases.Case]:
        built = []
        for path in (cases.paper_horizontal(VARIANT_POINTS), cases.paper_vertical(VARIANT_POINTS)):
            changes: dict = {}
            if mechanism is not None:
                changes["mechanism"] = mechanism
            if load is not None:
                changes.update(loads=np.asarray(load, dtype=float)[None, :], load_labels=(cases.wrench_label(load),))
            built.append(dataclasses.replace(path, **changes))
        return built

    return build


RunCases = Callable[..., Any]
"""The runner's ``run(cases, distributors, *, output_root, run_id, progress, jobs)``
(:func:`benchmarks.run.runner.run`), handed in by the runner itself, which measures the variants at the end of a run."""


def _variant_verdicts(index: int, run_cases: RunCases) -> list[dict[str, object]]:
    """The claims measured on variant ``index`` of :func:`claim_variants` (its run in a scratch folder)."""
    variant = claim_variants()[index]
    with tempfile.TemporaryDirectory(prefix="claim-variant-") as scratch:
        done = run_cases(
            variant.build(), list(variant.distributors), output_root=Path(scratch), run_id=f"v{index:02d}", progress=False, jobs=1
        )
        claims = evaluate_claims(done.folder, builtin_only=False)
    return [
        {"claim_id": record["claim_id"], "variant": variant.label, "holds": record["holds"], "value": record["value"]}
        for record in claims.to_dict("records")
    ]


def measured_cases(claims: pd.DataFrame) -> set[str]:
    """The cases on which ``claims`` (a claims table) measured something: a claim's ``case`` names one or more."""
    measured = claims[claims["holds"] != "not measured"]
    return {name.strip() for text in measured["case"] for name in str(text).split(",") if name.strip()}


def variants_of(variants: list[Variant], cases_measured: set[str] | None) -> list[int]:
    """The indices of the ``variants`` that vary one of ``cases_measured`` (None: every one)."""
    return [index for index, variant in enumerate(variants) if cases_measured is None or set(variant.varies) & cases_measured]


def measure_variants(
    run_cases: RunCases, log: Callable[[str], None] | None = None, jobs: int | None = 1, cases_measured: set[str] | None = None
) -> pd.DataFrame:
    """Every claim's verdict on every variant: columns ``claim_id``, ``variant``, ``holds``, ``value``.

    Only the variants of ``cases_measured`` are measured (None: every variant). ``jobs`` forked workers (None: one per
    core) measure the variants, each whole; the table is in the variants' order whatever their number. A variant whose
    worker dies is measured again in this process.
    """
    everything = claim_variants()
    chosen = variants_of(everything, cases_measured)
    labels = {index: everything[index].label for index in chosen}
    verdicts: dict[int, list[dict[str, object]]] = {}

    def done(index: int) -> None:
        if log is not None:
            log(f"claim variants: {len(verdicts)}/{len(labels)} measured, the last {labels[index]}")

    workers = worker_count(jobs, len(labels))
    if workers > 1:
        with forked_pool(workers, VARIANT_SCOPE) as pool:
            futures = {pool.submit(_variant_verdicts, index, run_cases): index for index in chosen}
            for future in as_completed(futures):
                with contextlib.suppress(BrokenProcessPool):  # measured again below
                    verdicts[futures[future]] = future.result()
                    done(futures[future])
    for index in chosen:
        if index not in verdicts:
            verdicts[index] = _variant_verdicts(index, run_cases)
            done(index)
    rows = [row for index in chosen for row in verdicts[index]]
    return pd.DataFrame(rows, columns=["claim_id", "variant", "holds", "value"])


def holds_in_variants(variants: pd.DataFrame) -> dict[str, str]:
    """Per claim, 'k of n' variants where it holds (n counts the variants where it was measured)."""
    summary = {}
    for claim_id, group in variants.groupby("claim_id", sort=False):
        measured = group[group["holds"] != "not measured"]
        held = int((measured["holds"] == "yes").sum())
        summary[str(claim_id)] = f"{held} of {len(measured)}" if len(measured) else "not measured"
    return summary


def with_variants(
    paths: RunPaths, claims: pd.DataFrame, run_cases: RunCases, log: Callable[[str], None] | None = None, jobs: int | None = 1
) -> pd.DataFrame:
    """``claims`` with how many of the variants each holds in (``holds_in_variants``); every verdict is written to
    ``claim_variants.csv``. ``jobs`` as :func:`measure_variants`'s."""
    verdicts = measure_variants(run_cases, log, jobs, measured_cases(claims))
    write_csv(verdicts, paths.claim_variants)
    counts = holds_in_variants(verdicts)
    return claims.assign(holds_in_variants=[counts.get(claim_id, "not measured") for claim_id in claims["claim_id"]])
