"""A local Dask cluster for ``bench sweep --workers N``, whose workers start with everything already loaded.

Where the time of a study on local workers goes (measured on this 2-core
machine, a 161² study of four distributors, 52 jobs): with Dask's default
``spawn`` start, each worker process imports numpy, scipy, pandas, numba and
this package again (1.4–1.7 s) and loads the compiled kernels from the cache
(0.5 s) before its first task, and the cluster takes 0.7 s to come up; the
tasks themselves run as fast as in-process, and the client's writes of the
results (0.5 s for 52 jobs) and the scheduler share the two cores. The
results are ~130 kB per job, serialised in milliseconds.

So the workers here are **forked** from this process after it has imported
the package and compiled every kernel (:func:`~distributors.kernels.compile_all`):
they start in about 0.1 s with the modules and the kernels in memory. Where
``fork`` does not exist (not POSIX), Dask's default start is kept.
"""

from __future__ import annotations

import multiprocessing
from typing import Any

WORKER_TIMEOUT = 60.0
"""Seconds without a heartbeat after which the scheduler takes a worker for lost and gives its tasks to the others
(Dask's ``worker-ttl``, 5 minutes by default: a stopped, hung worker held a study for about 10 minutes)."""


def local_cluster(workers: int, worker_timeout: float = WORKER_TIMEOUT) -> tuple[Any, Any]:
    """(client, cluster): ``workers`` worker processes of one thread each on loopback, forked from this process; a
    worker silent for ``worker_timeout`` s is replaced (its tasks run elsewhere)."""
    import dask
    from distributed import Client, LocalCluster

    import benchmarks.sweep.study  # noqa: F401 - imported before the workers fork, so that they inherit it
    from distributors.kernels import compile_all

    method = (
        "fork"
        if "fork" in multiprocessing.get_all_start_methods()
        else dask.config.get("distributed.worker.multiprocessing-method")
    )
    if method == "fork":
        compile_all()
    # only while the workers start: a worker the nanny restarts after a crash starts Dask's default way (slower, the same)
    settings = {"distributed.worker.multiprocessing-method": method, "distributed.scheduler.worker-ttl": f"{worker_timeout}s"}
    with dask.config.set(settings):
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
            scheduler_kwargs={"worker_ttl": worker_timeout},
        )  # fmt: skip
    return Client(cluster), cluster
