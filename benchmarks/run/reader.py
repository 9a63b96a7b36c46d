"""Read access to one run's files for the claims: per-point tables, the summary, crossings and the analysis.

A claim about the paper is measured only on the built-in case it names:
:meth:`RunFiles.require_builtin` refuses a user case that shares a built-in
case's name but poses another problem (mechanism, loads, limits or path).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.suite.cases import case_names, get_case
from run_format import RunPaths, read_table
from run_format.files import read_json


class MissingData(LookupError):
    """The run lacks a case or distributor that a claim needs."""


@functools.cache
def _builtin_problem(case: str) -> str | None:
    """What the paper's claims on the built-in case ``case`` rest on: its mechanism, loads, limits and path ends."""
    return _problem_of(get_case(case)) if case in case_names() else None


def _problem_of(case: Any) -> str:
    limits = [None if bound is None else np.asarray(bound).tolist() for bound in (case.lower, case.upper)]
    ends = np.asarray(case.points)[[0, -1]].round(12).tolist()
    return repr((type(case.mechanism).__name__, case.mechanism.describe(), np.asarray(case.loads).tolist(), limits, ends))


@dataclass(frozen=True)
class RunFiles:
    """Reads the per-point and analysis tables of a run folder (``builtin_only``: only for the built-in problems)."""

    folder: Path
    builtin_only: bool = True
    _checked: set[str] = field(default_factory=set, compare=False, repr=False)
    """The cases already found to be the built-in problem (each claim reads several files of the same case)."""

    @functools.cached_property
    def _summary(self) -> pd.DataFrame:
        path = RunPaths(self.folder).summary
        return read_table(path, ("case", "distributor", "jumps_at", "kinks_at")) if path.exists() else pd.DataFrame()

    def require_builtin(self, case: str) -> None:
        """MissingData unless the run's ``case`` poses the built-in case's problem (mechanism, loads, limits, path).

        The sampling may differ (a test runs the paper's paths at 201 points); another mechanism or load may not.
        """
        if case in self._checked:
            return
        path = RunPaths(self.folder).case_metadata(case)
        if not path.exists():
            raise MissingData(f"needs case {case!r} in the run")
        if not self.builtin_only:  # a variant of the built-in problem, measured on purpose (benchmarks.analysis.variants)
            return
        meta = read_json(path)
        built_in = _builtin_problem(case)
        limits = [meta.get("lower"), meta.get("upper")]
        ends = np.asarray(meta.get("ends", [[np.nan], [np.nan]]), dtype=float).round(12).tolist()
        here = repr((meta.get("mechanism_type"), meta.get("mechanism"), meta.get("loads"), limits, ends))
        if built_in is None or here != built_in:
            raise MissingData(f"case {case!r} of this run is not the built-in case: the paper's claims are not measured on it")
        self._checked.add(case)

    def points(self, case: str, distributor: str, load: int = 0) -> pd.DataFrame:
        """The per-point rows of one distributor on one case and load (MissingData if not in the run)."""
        self.require_builtin(case)
        path = RunPaths(self.folder).points(case, distributor)
        if not path.exists():
            raise MissingData(f"needs distributor {distributor!r} on case {case!r} in the run")
        frame = pd.read_csv(path)
        return frame[frame["load"] == load].reset_index(drop=True)

    def torques(self, case: str, distributor: str) -> np.ndarray:
        """τ (N, r) of the first load, NaN where the status is not OK."""
        frame = self.points(case, distributor)
        columns = [column for column in frame.columns if column.startswith("tau_")]
        torques = frame[columns].to_numpy(dtype=np.float64, copy=True)
        torques[frame["status"].to_numpy() != "OK"] = np.nan
        return torques

    def load_count(self, case: str) -> int:
        """How many loads the run's summary has for ``case`` (MissingData if none)."""
        self.require_builtin(case)
        frame = self._summary
        loads = frame[frame["case"] == case]["load"].unique() if not frame.empty else []
        if not len(loads):
            raise MissingData(f"needs case {case!r} in the run's summary")
        return int(len(loads))

    def case_metadata(self, case: str) -> dict[str, Any]:
        """``cases/<case>.json`` (MissingData if the case is not in the run)."""
        self.require_builtin(case)
        path = RunPaths(self.folder).case_metadata(case)
        if not path.exists():
            raise MissingData(f"needs case {case!r} in the run")
        return read_json(path)

    def summary_row(self, case: str, distributor: str, load: int = 0) -> pd.Series:
        """The summary row of one case × distributor × load (MissingData if the run has none, or it did not run)."""
        self.require_builtin(case)
        frame = self._summary
        if frame.empty:
            raise MissingData(f"needs distributor {distributor!r} on case {case!r} in the run")
        rows = frame[(frame["case"] == case) & (frame["distributor"] == distributor) & (frame["load"] == load)]
        if rows.empty or rows["run_status"].iloc[0] != "ran":
            raise MissingData(f"needs distributor {distributor!r} on case {case!r} in the run")
        return rows.iloc[0]

    def breaks(self, case: str, distributor: str, load: int = 0) -> tuple[list[float], list[float]]:
        """Where the torques of ``distributor`` jump and where they kink on ``case`` under ``load``, confirmed by
        refinement (``jumps_at`` and ``kinks_at`` of summary.csv)."""
        row = self.summary_row(case, distributor, load)

        def places(text: object) -> list[float]:
            return [float(part) for part in str(text or "").split(";") if part.strip()]

        return places(row["jumps_at"]), places(row["kinks_at"])

    def crossings(self, case: str) -> dict[str, float]:
        """The s of each singularity crossing of a path, by its Table I letter (MissingData if there are none)."""
        self.require_builtin(case)
        path = RunPaths(self.folder).crossings
        frame = pd.read_csv(path, dtype={"crossing": str}) if path.exists() else pd.DataFrame()
        here = frame[frame["case"] == case] if not frame.empty else frame
        if here.empty:
            raise MissingData(f"needs the singularity crossings of case {case!r}")
        return {str(letter): float(s) for letter, s in here.groupby("crossing")["s"].first().items()}

    def analysis(self, case: str) -> pd.DataFrame:
        """The singularity analysis of one case (MissingData if not in the run)."""
        self.require_builtin(case)
        path = RunPaths(self.folder).analysis(case)
        if not path.exists():
            raise MissingData(f"needs case {case!r} in the run")
        return pd.read_csv(path)
