"""Design studies: the product of parameter axes, run as tasks in-process or on a Dask cluster.

The study itself is :mod:`benchmarks.sweep.study`; its tasks' files are :mod:`benchmarks.sweep.task_files` and the
local cluster :mod:`benchmarks.sweep.cluster`. ``from benchmarks.sweep import X`` of the former module still works.
"""

from distributors.compat import forwarded_names

__getattr__ = forwarded_names("benchmarks.sweep", "benchmarks.sweep.study")
