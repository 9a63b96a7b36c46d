"""The harness modules' former places, kept importable (see :mod:`distributors.compat`).

``benchmarks.cases``, ``benchmarks.runner`` and the other flat modules of before issue 33 now live in ``suite/``,
``run/``, ``analysis/``, ``sweep/`` and ``perf/``; an import of a former name gives the module at its new place.
``benchmarks.sweep`` and ``benchmarks.perf`` are packages now, whose ``__init__`` hands out the former modules' names.
"""

from __future__ import annotations

from distributors.compat import install

MOVED: dict[str, str] = {
    "benchmarks.cases": "benchmarks.suite.cases",
    "benchmarks.cable_cases": "benchmarks.suite.cable_cases",
    "benchmarks.spatial_cases": "benchmarks.suite.spatial_cases",
    "benchmarks.mechanisms.spatial_chains": "benchmarks.mechanisms.urdf.chains",
    "benchmarks.mechanisms.spatial_ik": "benchmarks.mechanisms.urdf.ik",
    "benchmarks.mechanisms.spatial_robots": "benchmarks.mechanisms.urdf.robots",
    "benchmarks.case_files": "benchmarks.suite.case_files",
    "benchmarks.claims": "benchmarks.suite.claims",
    "benchmarks.runner": "benchmarks.run.runner",
    "benchmarks.pool": "benchmarks.run.pool",
    "benchmarks.prepare": "benchmarks.run.prepare",
    "benchmarks.skips": "benchmarks.run.skips",
    "benchmarks.tables": "benchmarks.run.point_files",
    "benchmarks.resume": "benchmarks.run.resume",
    "benchmarks.fingerprints": "benchmarks.run.fingerprints",
    "benchmarks.manifest": "benchmarks.run.manifest",
    "benchmarks.run_files": "benchmarks.run.reader",
    "benchmarks.run_folders": "benchmarks.run.folders",
    "benchmarks.summary": "benchmarks.analysis.summary",
    "benchmarks.metrics": "benchmarks.analysis.metrics",
    "benchmarks.continuity": "benchmarks.analysis.continuity",
    "benchmarks.workspace": "benchmarks.analysis.workspace",
    "benchmarks.singular_points": "benchmarks.analysis.singular_points",
    "benchmarks.variants": "benchmarks.analysis.variants",
    "benchmarks.task_files": "benchmarks.sweep.task_files",
    "benchmarks.cluster": "benchmarks.sweep.cluster",
    "benchmarks.perf_any_d": "benchmarks.perf.any_d",
    "benchmarks.perf_study": "benchmarks.perf.study",
    "benchmarks.latency": "benchmarks.perf.latency",
    "benchmarks.timing": "benchmarks.perf.timing",
}
"""Former module → the module that now holds its code."""

install(MOVED)
