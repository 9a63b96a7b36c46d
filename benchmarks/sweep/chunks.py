"""How many points one task of a study holds: the study file's ``chunk``, or ``chunk = "auto"``, sized from a timed probe.

A task is one combination's chunk of grid points with all its distributors (one job, :func:`~benchmarks.sweep.study.
execute`). Too small a chunk and the fixed costs of a job (building the case, Γ and its singularity analysis, the
batch set-up of each method, Dask's scheduling) dominate; too large and two workers get unequal shares at the end of
the study, and a lost worker costs a long task again. Dask's array best practices put the scheduler's overhead at up to
1 ms a task and ask for tasks of about 100 ms or more; the suite aims at :data:`TARGET_SECONDS`, within the 0.2–2 s a
task should take here.

``auto`` times the study's own work: the first grid combination's first points, all its distributors, once to warm
up (imports, compiled kernels, first-call caches) and once timed, with more points when the first probe is too short
to time. The size chosen is written into the run's manifest, so that a resumed study plans the same tasks.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

TARGET_SECONDS = 0.5
"""The work of one task that ``auto`` aims at (on the machine that sizes it)."""

PROBE_POINTS = (64, 1024)
"""The probe's points: the first count, then the second where the first took less than :data:`SHORT_PROBE`."""

SHORT_PROBE = 0.05
"""s: a probe shorter than this is too short to time against the machine's noise."""

MIN_CHUNK = 100
"""The least chunk ``auto`` gives, whatever the probe says (the fixed costs of a job)."""


def nice(count: int) -> int:
    """``count`` rounded down to two significant figures (8,734 → 8,700), so that similar probes give the same chunk."""
    if count < 100:
        return max(1, count)
    scale = 10 ** (int(math.log10(count)) - 1)
    return count // scale * scale


def sized_chunk(count: int, work: Callable[[int], None], target: float | None = None) -> tuple[int, float]:
    """The chunk of a grid of ``count`` points whose task takes about ``target`` seconds (default
    :data:`TARGET_SECONDS`), and the probe's seconds per point; ``work(n)`` does the task's work on the first ``n``
    points.

    The chunk lies in [min(MIN_CHUNK, count), count]: a grid smaller than one target's work is one task.
    """
    target = TARGET_SECONDS if target is None else target
    if count < 1:
        raise ValueError(f"a grid to size chunks for needs points; got {count!r}")
    if not (math.isfinite(target) and target > 0):
        raise ValueError(f"the target work of a task must be a number of seconds > 0; got {target!r}")
    probe = min(count, PROBE_POINTS[0])
    work(probe)  # warm-up: imports, compiled kernels and first calls, which a task on a warm worker does not pay
    elapsed = _timed(work, probe)
    if elapsed < SHORT_PROBE and count > probe:
        probe = min(count, PROBE_POINTS[1])
        elapsed = _timed(work, probe)
    per_point = elapsed / probe
    chunk = count if per_point <= 0 else nice(int(target / per_point))
    return max(min(MIN_CHUNK, count), min(count, chunk)), per_point


def _timed(work: Callable[[int], None], points: int) -> float:
    start = time.perf_counter()
    work(points)
    return time.perf_counter() - start
