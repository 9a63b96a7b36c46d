"""How robust each verdict on the paper's claims is: the claims measured again on nearby geometries and other loads.

The paper gives no dimensions for its example, so our geometry is one choice
among many that show the same singularities. Each verdict is measured again
on :func:`claim_variants`:

- every link length of the dual arm made 3 % longer and 3 % shorter, one at a
  time (8 geometries), with the paper's load w = (1, 2);
- our geometry under each of the 8 unit loads of the ring (8 loads).

The claims table then says in how many of these 16 variants each claim
holds (``holds_in_variants``), and ``claim_variants.csv`` has every verdict.
"""

from __future__ import annotations

import contextlib
import dataclasses
import tempfile
from collections.abc import Callable
from concurrent.futures import as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.mechanisms import DualArm2R
from benchmarks.run.pool import forked_pool
from benchmarks.suite import cases
from benchmarks.suite.claims import evaluate_claims
from distributors.kernels.warmup import Scope
from run_format import RunPaths, worker_count, write_csv

VARIANT_POINTS = 501
"""Points per path in a variant (the claims rest on refinement, not on the sampling)."""

PERTURBATION = 0.03
"""Relative change of one link length in a geometry variant."""

VARIANT_DISTRIBUTORS = ["mu", "mu2", "r", "min-norm", "mu-adjugate", "eq15-as-printed"]
"""What the claims read."""

VARIANT_SCOPE = Scope(frozenset({(DualArm2R.paper().n_actuators, DualArm2R.paper().task_dim)}), prepared_calls=False)
"""The compiled kernels the variants' runs need: the dual arm's batches."""


def claim_variants() -> list[tuple[str, Callable[[], list[cases.Case]]]]:
    """(label, builder of the two paper paths) for every variant."""
    paper = DualArm2R.paper()
    variants = []
    for link in range(4):
        for sign in (+1, -1):
            lengths = list(paper.lengths)
            lengths[link] *= 1 + sign * PERTURBATION
            label = f"l{link + 1} {'+' if sign > 0 else '−'}{100 * PERTURBATION:g} %"
            mechanism = DualArm2R(lengths=tuple(lengths), name=f"dual-arm-2R ({label})")
            variants.append((label, _paths(mechanism=mechanism)))
    loads, labels = cases.load_ring(8)
    for load, label in zip(loads, labels):
        variants.append((f"w = {label}", _paths(load=load)))
    return variants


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
    label, build = claim_variants()[index]
    with tempfile.TemporaryDirectory(prefix="claim-variant-") as scratch:
        done = run_cases(build(), VARIANT_DISTRIBUTORS, output_root=Path(scratch), run_id=f"v{index:02d}", progress=False, jobs=1)
        claims = evaluate_claims(done.folder, builtin_only=False)
    return [
        {"claim_id": record["claim_id"], "variant": label, "holds": record["holds"], "value": record["value"]}
        for record in claims.to_dict("records")
    ]


def measure_variants(run_cases: RunCases, log: Callable[[str], None] | None = None, jobs: int | None = 1) -> pd.DataFrame:
    """Every claim's verdict on every variant: columns ``claim_id``, ``variant``, ``holds``, ``value``.

    ``jobs`` forked workers (None: one per core) measure the variants, each
    whole; the table is in the variants' order whatever their number. A
    variant whose worker dies is measured again in this process.
    """
    labels = [label for label, _ in claim_variants()]
    verdicts: dict[int, list[dict[str, object]]] = {}

    def done(index: int) -> None:
        if log is not None:
            log(f"claim variants: {len(verdicts)}/{len(labels)} measured, the last {labels[index]}")

    workers = worker_count(jobs, len(labels))
    if workers > 1:
        with forked_pool(workers, VARIANT_SCOPE) as pool:
            futures = {pool.submit(_variant_verdicts, index, run_cases): index for index in range(len(labels))}
            for future in as_completed(futures):
                with contextlib.suppress(BrokenProcessPool):  # measured again below
                    verdicts[futures[future]] = future.result()
                    done(futures[future])
    for index in range(len(labels)):
        if index not in verdicts:
            verdicts[index] = _variant_verdicts(index, run_cases)
            done(index)
    rows = [row for index in range(len(labels)) for row in verdicts[index]]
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
    verdicts = measure_variants(run_cases, log, jobs)
    write_csv(verdicts, paths.claim_variants)
    counts = holds_in_variants(verdicts)
    return claims.assign(holds_in_variants=[counts.get(claim_id, "not measured") for claim_id in claims["claim_id"]])
