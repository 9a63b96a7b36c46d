"""Speed, measured side by side (``bench perf``): every target a ratio of two timings taken in one process.

The targets are :mod:`benchmarks.perf.targets`, with :mod:`~benchmarks.perf.any_d` (closed forms at d ≥ 3),
:mod:`~benchmarks.perf.study` (a Dask study), :mod:`~benchmarks.perf.latency` (prepared calls) and
:mod:`~benchmarks.perf.timing` (how things are timed). ``from benchmarks.perf import X`` of the former module still works.
"""

import importlib


def __getattr__(name: str):
    """The names of the former module ``benchmarks.perf``, now in :mod:`benchmarks.perf.targets`."""
    targets = importlib.import_module("benchmarks.perf.targets")  # on first use only: the submodules load without it

    try:
        return getattr(targets, name)
    except AttributeError:
        raise AttributeError(f"module 'benchmarks.perf' has no attribute {name!r}") from None
