"""How many worker processes a ``jobs`` option asks for (shared by ``bench run`` and the report)."""

from __future__ import annotations

import multiprocessing
import os


def available_cores() -> int:
    """The cores this process may run on (its affinity where the system reports one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def worker_count(jobs: int | None, tasks: int | None = None) -> int:
    """Worker processes for ``jobs`` (None: one per available core), at most ``tasks``, 1 without ``fork``.

    Raises
    ------
    ValueError
        ``jobs`` is not a positive integer or None; the message names it.
    """
    if jobs is None:
        jobs = available_cores()
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be a positive number of processes or None; got {jobs!r}")
    if "fork" not in multiprocessing.get_all_start_methods():
        return 1
    return max(1, jobs if tasks is None else min(jobs, tasks))
