"""Every path inside a run folder ``<output>/<run-id>/``, in one place.

- ``manifest.json``: command, versions, machine, commit, inputs, start and end time;
- ``summary.csv``: one row per case × distributor × load;
- ``summary_columns.json``: the columns of ``summary.csv`` with their headings, aggregation and direction;
- ``distributors.json``: per distributor in the run, its description and declared capabilities;
- ``crossings.csv``: peak torque near each singularity crossing of a path;
- ``claims.csv``: the paper's claims next to our measurements;
- ``cases/<case>.json``: what the report needs to draw a case;
- ``analysis/<case>.csv.gz``: per point, the singularity analysis of every primary set and chain;
- ``points/<case>/<distributor>.csv.gz``: per point and load, τ, status, residuals, messages;
- ``points/<case>/<distributor>.done.json``: the pair is finished (wall times and failure messages);
- ``perf.csv`` and ``latency_path.csv`` (``bench perf``), ``study.csv`` and ``tasks/`` (``bench sweep``);
- ``report.html``: the rendered report, and ``report_figures/`` its figures.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class RunPaths:
    """The paths of one run folder."""

    folder: Path

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        object.__setattr__(self, "folder", Path(folder))

    @property
    def manifest(self) -> Path:
        """``manifest.json``."""
        return self.folder / "manifest.json"

    @property
    def summary(self) -> Path:
        """``summary.csv``."""
        return self.folder / "summary.csv"

    @property
    def summary_columns(self) -> Path:
        """``summary_columns.json``: the schema of ``summary.csv`` as this run wrote it."""
        return self.folder / "summary_columns.json"

    @property
    def distributors(self) -> Path:
        """``distributors.json``: description and capabilities of each distributor of the run."""
        return self.folder / "distributors.json"

    @property
    def crossings(self) -> Path:
        """``crossings.csv``."""
        return self.folder / "crossings.csv"

    @property
    def claims(self) -> Path:
        """``claims.csv``."""
        return self.folder / "claims.csv"

    @property
    def claim_variants(self) -> Path:
        """``claim_variants.csv``: every claim's verdict on each nearby variant (:mod:`benchmarks.analysis.variants`)."""
        return self.folder / "claim_variants.csv"

    @property
    def perf(self) -> Path:
        """``perf.csv`` (``bench perf``)."""
        return self.folder / "perf.csv"

    @property
    def latency_path(self) -> Path:
        """``latency_path.csv`` (``bench perf``): each call's time along the shipped trajectories."""
        return self.folder / "latency_path.csv"

    @property
    def study(self) -> Path:
        """``study.csv`` (``bench sweep``)."""
        return self.folder / "study.csv"

    @property
    def report(self) -> Path:
        """``report.html``."""
        return self.folder / "report.html"

    @property
    def report_figures(self) -> Path:
        """``report_figures/``: the page's figures, one PNG each, beside ``report.html``."""
        return self.folder / "report_figures"

    def case_metadata(self, case: str) -> Path:
        """``cases/<case>.json``."""
        return self.folder / "cases" / f"{case}.json"

    def analysis(self, case: str) -> Path:
        """``analysis/<case>.csv.gz``."""
        return self.folder / "analysis" / f"{case}.csv.gz"

    def points(self, case: str, distributor: str) -> Path:
        """``points/<case>/<distributor>.csv.gz``."""
        return self.folder / "points" / case / f"{distributor}.csv.gz"

    def done_marker(self, case: str, distributor: str) -> Path:
        """``points/<case>/<distributor>.done.json``: written after the per-point file, so its presence means done."""
        return self.folder / "points" / case / f"{distributor}.done.json"

    def task(self, combination: str, distributor: str, chunk: int) -> Path:
        """``tasks/<combination>/<distributor>/<chunk>.npz`` of a study."""
        return self.folder / "tasks" / combination / distributor / f"{chunk:05d}.npz"
