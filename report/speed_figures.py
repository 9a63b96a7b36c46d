"""The figures of a ``bench perf`` run: time per instance of every batched measurement, and per-call latency."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from report.figures import OKABE_ITO, to_data_uri
from report.panel_layout import plain_log_labels

LATENCY = "latency"
"""The group of the per-call latency rows (:mod:`benchmarks.perf.latency`)."""

TRAJECTORY_LATENCY = "trajectory latency"
"""The group of the rows along the shipped trajectories (:mod:`benchmarks.perf.trajectories`)."""

MAX_DRAWN_CALLS = 4000
"""Calls drawn per series along a path (evenly spaced, the slowest ones kept): a denser cloud hides nothing more."""


def speed_bars(perf: pd.DataFrame) -> str:
    """Nanoseconds per instance of every timed method but the per-call latencies, log scale, one colour per group."""
    rows = perf[np.isfinite(perf["ns_median"].to_numpy(dtype=float))].reset_index(drop=True)
    rows = rows[~rows["method"].str.contains("speedup") & ~rows["group"].isin([LATENCY, TRAJECTORY_LATENCY])]
    rows = rows.drop_duplicates(["group", "method", "shape"]).reset_index(drop=True)  # one bar per timing, not per baseline
    figure, axis = plt.subplots(figsize=(9, 0.28 * max(len(rows), 4) + 1))
    groups = list(dict.fromkeys(rows["group"]))
    colours = {group: OKABE_ITO[index % len(OKABE_ITO)] for index, group in enumerate(groups)}
    positions = np.arange(len(rows))[::-1]
    axis.barh(
        positions,
        rows["ns_median"],
        color=[colours[group] for group in rows["group"]],
        xerr=[rows["ns_median"] - rows["ns_q1"], rows["ns_q3"] - rows["ns_median"]],
        capsize=2,
    )
    axis.set_yticks(positions, [f"{method} {shape}" for method, shape in zip(rows["method"], rows["shape"])], fontsize=7)
    axis.set_xscale("log")
    plain_log_labels(axis.xaxis)
    axis.set_xlabel("ns per instance (median; bars: quartiles)")
    for group in groups:
        axis.barh([], [], color=colours[group], label=group)
    axis.legend(fontsize=7, loc="lower right")
    axis.grid(alpha=0.3, axis="x", which="both")
    figure.tight_layout()
    return to_data_uri(figure)


def latency_panels(perf: pd.DataFrame) -> str | None:
    """One panel per (r, d): each method's per-call median (bar), 99th percentile (tick) and slowest call (dot), log
    scale; None without latency rows."""
    rows = perf[(perf["group"] == LATENCY) & np.isfinite(perf["ns_median"].to_numpy(dtype=float))]
    if rows.empty or "ns_p99" not in rows:
        return None
    shapes = list(dict.fromkeys(rows["shape"]))
    height = 0.2 * max(len(rows[rows["shape"] == shape]) for shape in shapes) + 1.2
    figure, axes = plt.subplots(1, len(shapes), figsize=(4.2 * len(shapes), height), squeeze=False)
    for axis, shape in zip(axes[0], shapes):
        panel = rows[rows["shape"] == shape].reset_index(drop=True)
        positions = np.arange(len(panel))[::-1]
        axis.barh(positions, panel["ns_median"] / 1e3, color=OKABE_ITO[5], label="median")
        axis.plot(panel["ns_p99"] / 1e3, positions, "|", color=OKABE_ITO[6], markersize=8, label="99th percentile")
        axis.plot(panel["ns_max"] / 1e3, positions, ".", color="black", markersize=3, label="slowest call")
        axis.axvline(1000.0, color="grey", linewidth=0.8, linestyle="--")  # 1 ms: the period of a 1 kHz controller
        axis.set_yticks(positions, panel["method"], fontsize=6)
        axis.set_xscale("log")
        plain_log_labels(axis.xaxis)
        axis.set_xlabel("µs per call")
        axis.set_title(f"(r, d) = {shape}", fontsize=9, y=1.0)
        axis.grid(alpha=0.3, axis="x", which="both")
    axes[0][0].legend(fontsize=6, loc="lower right")
    figure.tight_layout()
    return to_data_uri(figure)


def trajectory_latency(samples: pd.DataFrame) -> str | None:
    """One panel per shipped trajectory: each call's µs against the path point it solved (log scale), the prepared
    calls beside the raw solver timed with them, so that where along the path the slow calls fall can be seen; None
    without samples."""
    if samples is None or samples.empty:
        return None
    cases = list(dict.fromkeys(samples["case"]))
    columns = min(2, len(cases))
    rows = -(-len(cases) // columns)
    figure, axes = plt.subplots(rows, columns, figsize=(6.2 * columns, 3.2 * rows), squeeze=False)
    for axis, case in zip(axes.flat, cases):
        part = samples[samples["case"] == case]
        for index, (method, series) in enumerate(part.groupby("method", sort=False)):
            keep = _drawn(series)
            axis.plot(keep["point"], keep["ns"] / 1e3, ".", markersize=1.5, alpha=0.5, color=OKABE_ITO[index % len(OKABE_ITO)],
                      label=f"{method} (median {series['ns'].median() / 1e3:.3g} µs)")  # fmt: skip
        axis.axhline(1000.0, color="grey", linewidth=0.8, linestyle="--")
        axis.set_yscale("log")
        plain_log_labels(axis.yaxis)
        axis.set_xlabel("path point")
        axis.set_ylabel("µs per call")
        axis.set_title(case, fontsize=9)
        axis.grid(alpha=0.3, which="both")
        axis.legend(fontsize=6, loc="upper right", markerscale=6)
    for axis in list(axes.flat)[len(cases) :]:
        axis.set_visible(False)
    figure.tight_layout()
    return to_data_uri(figure)


def _drawn(series: pd.DataFrame) -> pd.DataFrame:
    """At most :data:`MAX_DRAWN_CALLS` calls of a series: evenly spaced ones, and the slowest 1 % always."""
    if len(series) <= MAX_DRAWN_CALLS:
        return series
    step = len(series) // MAX_DRAWN_CALLS + 1
    slow = series["ns"] >= series["ns"].quantile(0.99)
    return series[(np.arange(len(series)) % step == 0) | slow.to_numpy()]
