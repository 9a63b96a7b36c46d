"""The format of a run folder: where each file lives, every column of every table, and how files are written.

A small leaf package: it imports neither :mod:`distributors` nor
:mod:`benchmarks` nor :mod:`report`, and both ``benchmarks`` (which writes runs)
and ``report`` (which only reads them) import it, so that a path, a column
name or a heading is spelled once.

- :mod:`run_format.paths`: :class:`RunPaths`, every path inside a run folder;
- :mod:`run_format.columns`: :class:`Column` records for ``summary.csv``, the
  per-point files, ``crossings.csv``, ``perf.csv`` and ``study.csv``;
- :mod:`run_format.files`: atomic writes of CSV and JSON, and reading tables back;
- :mod:`run_format.workers`: how many worker processes a ``jobs`` option means.
"""

from run_format.columns import Column, Schema
from run_format.files import read_columns, read_table, write_atomically, write_csv, write_json
from run_format.paths import RunPaths
from run_format.workers import worker_count

__all__ = [
    "Column",
    "RunPaths",
    "Schema",
    "read_columns",
    "read_table",
    "worker_count",
    "write_atomically",
    "write_csv",
    "write_json",
]
