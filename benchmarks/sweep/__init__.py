"""Design studies: the product of parameter axes, run as tasks in-process or on a Dask cluster.

The study itself is :mod:`benchmarks.sweep.study`; its tasks' files are :mod:`benchmarks.sweep.task_files` and the
local cluster :mod:`benchmarks.sweep.cluster`. ``from benchmarks.sweep import X`` of the former module still works.
"""

import importlib


def __getattr__(name: str):
    """The names of the former module ``benchmarks.sweep``, now in :mod:`benchmarks.sweep.study`."""
    study = importlib.import_module("benchmarks.sweep.study")  # on first use only: the submodules load without it

    try:
        return getattr(study, name)
    except AttributeError:
        raise AttributeError(f"module 'benchmarks.sweep' has no attribute {name!r}") from None
