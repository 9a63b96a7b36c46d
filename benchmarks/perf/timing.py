"""How `bench perf` times things: per-instance medians with quartiles, functions interleaved in rounds, and the memory
bound of a (r, 2) task."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np


@dataclass(frozen=True)
class Timing:
    """Seconds per instance: median and quartiles over repeats."""

    median: float
    q1: float
    q3: float


def time_per_instance(run: Callable[[], Any], instances: int, *, repeats: int = 5, warmup: int = 1) -> Timing:
    """Run ``run`` warm-up + ``repeats`` times; the per-instance median and quartiles of the timed repeats."""
    for _ in range(warmup):
        run()
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        run()
        samples.append((time.perf_counter() - started) / instances)
    q1, median, q3 = np.percentile(samples, [25, 50, 75])
    return Timing(float(median), float(q1), float(q3))


def time_interleaved(runs: dict[str, Callable[[], Any]], instances: int, *, rounds: int = 5, warmup: int = 1) -> dict[str, Timing]:
    """Time several functions side by side: each round runs every one once, in an order rotated by the round.

    A load spike on this shared machine then lands on every method's rounds alike, not on whichever one was running
    in its own block. Returns each one's per-instance median and quartiles over the rounds.
    """
    names = list(runs)
    for _ in range(warmup):
        for name in names:
            runs[name]()
    samples: dict[str, list[float]] = {name: [] for name in names}
    for round_index in range(rounds):
        shift = round_index % len(names)
        for name in names[shift:] + names[:shift]:
            started = time.perf_counter()
            runs[name]()
            samples[name].append((time.perf_counter() - started) / instances)
    timings = {}
    for name, values in samples.items():
        q1, median, q3 = np.percentile(values, [25, 50, 75])
        timings[name] = Timing(float(median), float(q1), float(q3))
    return timings


@numba.njit(cache=True)
def _task_bytes_kernel(gamma: np.ndarray, wrench: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    for k in range(gamma.shape[0]):
        for i in range(gamma.shape[1]):
            out[k, i] = gamma[k, i, 0] * wrench[k, 0] + gamma[k, i, 1] * wrench[k, 1]


def stream_task_bytes(gamma: np.ndarray, wrench: np.ndarray, out: np.ndarray) -> None:
    """The memory bound of a (r, 2) task: read Γ and w once, write τ once (112 B per instance at (4, 2)), compiled."""
    _task_bytes_kernel(gamma, wrench, out)


def measurement_row(
    group: str,
    method: str,
    shape: str,
    instances: int,
    timing: Timing,
    baseline: str = "",
    baseline_ns: float = np.nan,
    target: str = "",
    note: str = "",
) -> dict[str, Any]:
    ns = 1e9 * timing.median
    ratio = ns / baseline_ns if baseline_ns == baseline_ns and baseline_ns > 0 else np.nan
    meets = ""
    if target and ratio == ratio:
        operator, bound = target.split()
        meets = "yes" if (ratio <= float(bound) if operator == "<=" else ratio >= float(bound)) else "no"
    return {
        "group": group,
        "method": method,
        "shape": shape,
        "instances": instances,
        "ns_median": ns,
        "ns_q1": 1e9 * timing.q1,
        "ns_q3": 1e9 * timing.q3,
        "per_second": 1.0 / timing.median if timing.median > 0 else np.inf,
        "baseline": baseline,
        "baseline_ns": baseline_ns,
        "ratio": ratio,
        "target": target,
        "meets": meets,
        "note": note,
    }
