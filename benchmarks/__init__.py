"""Benchmark harness: mechanisms, cases, runs, their analysis, studies, speed measurements and the ``bench`` CLI.

- :mod:`benchmarks.mechanisms`: chain geometry to Γ (eq. 4), limits and cones; :mod:`benchmarks.robots` the URDFs;
- :mod:`benchmarks.suite`: the built-in cases, user case files and the paper's claims;
- :mod:`benchmarks.run`: a run of cases × distributors into one folder;
- :mod:`benchmarks.analysis`: the summary's metrics, continuity, workspaces and the claims' variants;
- :mod:`benchmarks.sweep`: design studies on a Dask cluster; :mod:`benchmarks.perf`: ``bench perf``;
- :mod:`benchmarks.cli`: the ``bench`` command.
"""

from benchmarks import compat  # noqa: F401 - the modules' former places stay importable
