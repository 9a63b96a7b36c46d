"""The README's speed table, generated from a ``bench perf`` run: ``python -m benchmarks.perf.speed_table RUN [PAGE…]``.

The table sits between ``<!-- speed -->`` and ``<!-- /speed -->`` in each page (default ``README.md``); it holds
the prepared calls along the shipped trajectories (:mod:`benchmarks.perf.trajectories`) beside the raw solver, with
the run's date, commit and machine from its manifest. A test checks that the committed README equals what this
writes from the committed run (``results/reference/perf``).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.perf.batches import GROUP as BATCH_GROUP
from benchmarks.perf.trajectories import GROUP

PAGES = ("README.md", "docs/performance.md")
"""The pages whose speed section is rewritten by default."""

WITH_BATCHES = ("docs/performance.md",)
"""The pages whose speed section is whole: the batch table too, and each transition path's calls split into those in
its windows and those away (the README, a guide, keeps to one line per prepared call)."""

_SECTION = re.compile(r"(<!-- speed -->\n)(?P<body>.*?)(<!-- /speed -->)", re.DOTALL)


PLACE_OPTIONS = ("--output", "--run-id")
"""Options of the run's command that name where it was written, left out of the table (they are this machine's)."""


def _command(command: list[str]) -> str:
    shown, skip = [], False
    for word in command:
        if skip:
            skip = False
        elif word in PLACE_OPTIONS:
            skip = True
        elif not word.startswith(PLACE_OPTIONS):
            shown.append(word)
    return " ".join(shown)


def _us(value: float) -> str:
    return "" if not np.isfinite(value) else f"{value / 1e3:.3g}"


def speed_markdown(folder: str | Path, *, batches: bool = True) -> str:
    """The table of the run in ``folder``: one line per prepared call held to a raw solver along a trajectory, and
    (``batches``) the calls of a transition path split in and away from its windows, and one line per batched call
    held to a plain loop of the raw solver."""
    folder = Path(folder)
    perf = pd.read_csv(folder / "perf.csv", keep_default_na=False, na_values=[""])
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    rows = perf[(perf["group"] == GROUP) & (perf["target"] == "<= 2")]
    if not batches:
        rows = rows[~rows["method"].str.contains(", calls (?:in transition windows|away from transitions)", regex=True)]
    machine = manifest.get("machine", {})
    commit = str(manifest.get("git", {}).get("commit", "unknown"))[:10]
    lines = [
        f"Measured {str(manifest.get('started', ''))[:10]} (commit {commit}; {machine.get('cpu_count', '?')} cores, "
        f"{machine.get('system', '')}, Python {machine.get('python', '')}) by `{_command(manifest.get('command', []))}`: "
        "one prepared call per control cycle along each shipped path (Γ, w and the cones change at every call), "
        "timed call by call interleaved with the raw solver on the same problem.",
        "",
        "| prepared call | (r, d) | median µs | p99 µs | max µs | raw solver | its median µs | ratio | ≤ 2 |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows.itertuples():
        lines.append(
            f"| {row.method} | {row.shape} | {_us(row.ns_median)} | {_us(row.ns_p99)} | {_us(row.ns_max)} | {row.baseline} | "
            f"{_us(row.baseline_ns)} | {row.ratio:.2f} | {row.meets} |"
        )
    batched = perf[(perf["group"] == BATCH_GROUP) & (perf["target"] == "<= 1.5")] if batches else perf.iloc[:0]
    if len(batched):
        lines += [
            "",
            "Batched (`distribute` on the path's points repeated in order), in rounds with plain loops of the raw "
            "solvers over the same instances:",
            "",
            "| batched call | (r, d) | instances | µs per instance | fastest raw loop | its µs | ratio | ≤ 1.5 |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for row in batched.itertuples():
            lines.append(
                f"| {row.method} | {row.shape} | {row.instances:,} | {_us(row.ns_median)} | {row.baseline} | "
                f"{_us(row.baseline_ns)} | {row.ratio:.2f} | {row.meets} |"
            )
    return "\n".join(lines) + "\n"


def with_speed_table(text: str, table: str) -> str:
    """``text`` with its speed section replaced by ``table`` (unchanged without one)."""
    return _SECTION.sub(lambda match: f"{match.group(1)}{table}{match.group(3)}", text)


def main(argv: list[str] | None = None) -> int:
    """Rewrite the speed section of each page from the run given."""
    arguments = argv if argv is not None else sys.argv[1:]
    if not arguments:
        print("usage: python -m benchmarks.perf.speed_table RUN_FOLDER [PAGE ...]", file=sys.stderr)
        return 2
    for page in arguments[1:] or PAGES:
        path = Path(page)
        table = speed_markdown(arguments[0], batches=page in WITH_BATCHES)
        path.write_text(with_speed_table(path.read_text(encoding="utf-8"), table), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
