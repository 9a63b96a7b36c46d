"""The result files of a study's tasks: one npz per task, written once, atomically, and read back checked.

A task file holds the task's arrays (:data:`RESULT_FIELDS`) and the fingerprint of its inputs, and nothing
pickled. A file that cannot be read, lacks a field, has the wrong shapes or another fingerprint is damaged, and
its task is run again (resume).
"""

from __future__ import annotations

import io
import sys
import zipfile
import zlib
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from benchmarks.run.point_files import DamagedPairError
from distributors import Status
from run_format import RunPaths, write_atomically

if TYPE_CHECKING:
    from benchmarks.sweep.study import Task

RESULT_FIELDS = ("peak", "norm2", "violation", "status", "static_distance", "kinematic_distance")
"""The arrays of a task's result: per load and point (peak, 2-norm, limit violation, status), and per point the
distances to the nearest static and kinematic singularity."""


class KeptResults:
    """The arrays of the tasks just written, by task key, up to :data:`BUDGET` bytes in all (the rest are read back
    from their files): a study's summary needs every task's arrays once more, right after they are written."""

    BUDGET = 256 * 2**20

    def __init__(self) -> None:
        self._arrays: dict[str, dict[str, np.ndarray]] = {}
        self._bytes = 0

    def add(self, key: str, arrays: dict[str, np.ndarray]) -> None:
        size = sum(array.nbytes for array in arrays.values())
        if self._bytes + size <= self.BUDGET:
            self._arrays[key] = arrays
            self._bytes += size

    def get(self, key: str) -> dict[str, np.ndarray] | None:
        return self._arrays.get(key)


def task_path(folder: Path, task: Task) -> Path:
    """Where the result of ``task`` is written (:meth:`run_format.RunPaths.task`)."""
    return RunPaths(folder).task(task.combination.label, task.distributor, task.chunk_index)


def write_task(folder: Path, task: Task, result: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Write one task's arrays and its fingerprint atomically (numpy's npz, no pickled objects); return the arrays
    written (those :func:`read_task` gives back)."""
    arrays = {field: np.asarray(result[field]) for field in RESULT_FIELDS}

    def write(temporary: Path) -> None:
        buffer = io.BytesIO()
        np.savez(buffer, **arrays, fingerprint=np.array(task.fingerprint))
        temporary.write_bytes(buffer.getvalue())

    write_atomically(task_path(folder, task), write)
    return arrays


def read_task(folder: Path, task: Task) -> dict[str, np.ndarray]:
    """The arrays of a finished task (loaded without pickle), checked against the task.

    Raises
    ------
    DamagedPairError
        The file cannot be read, lacks a field, has the wrong shapes, or was
        computed from other inputs than ``task``'s.
    """
    path = task_path(folder, task)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {field: data[field] for field in (*RESULT_FIELDS, "fingerprint")}
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error) as error:
        raise DamagedPairError(path, f"the task file cannot be read ({type(error).__name__}: {error})") from None
    if str(arrays.pop("fingerprint")) != task.fingerprint:
        raise DamagedPairError(path, "it was computed from other inputs (the study, the distributor or the code changed)")
    points = task.stop - task.start
    peak = arrays["peak"]
    shapes_ok = peak.ndim == 2 and peak.shape[1] == points and arrays["norm2"].shape == arrays["violation"].shape == peak.shape
    shapes_ok = shapes_ok and arrays["status"].shape == peak.shape
    shapes_ok = shapes_ok and all(arrays[field].shape == (points,) for field in ("static_distance", "kinematic_distance"))
    if not shapes_ok:
        raise DamagedPairError(path, f"its arrays do not have the shapes of a task of {points} points")
    if not np.isin(arrays["status"], [int(member) for member in Status]).all():
        raise DamagedPairError(path, "it holds unknown status codes")
    return arrays


def unfinished(tasks: Iterable[Task], folder: Path, kept: KeptResults | None = None) -> list[Task]:
    """The tasks without a usable result file; a damaged or stale one gets a line on stderr and is recomputed. The
    arrays of the usable ones go into ``kept``, if given (the summary needs them next)."""
    pending = []
    for task in tasks:
        if not task_path(folder, task).exists():
            pending.append(task)
            continue
        try:
            arrays = read_task(folder, task)
        except DamagedPairError as error:
            print(f"resume: recomputing task {task.key}: {error}", file=sys.stderr)
            pending.append(task)
            continue
        if kept is not None:
            kept.add(task.key, arrays)
    return pending
