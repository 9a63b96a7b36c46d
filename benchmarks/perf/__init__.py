"""Speed, measured side by side (``bench perf``): every target a ratio of two timings taken in one process.

The targets are :mod:`benchmarks.perf.targets`, with :mod:`~benchmarks.perf.any_d` (closed forms at d ≥ 3),
:mod:`~benchmarks.perf.study` (a Dask study), :mod:`~benchmarks.perf.latency` (prepared calls) and
:mod:`~benchmarks.perf.timing` (how things are timed). ``from benchmarks.perf import X`` of the former module still works.
"""

from distributors.compat import forwarded_names

__getattr__ = forwarded_names("benchmarks.perf", "benchmarks.perf.targets")
