"""A short demonstration until the full harness lands: the paper's two paths, every distributor.

Run with ``python -m benchmarks.demo``. It prints, per path and distributor, the
peak |τ|, the largest equilibrium residual and the status counts, and the
singularity crossings met along each path.
"""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd

import distributors
from benchmarks.mechanisms import DualArm2R, analyse_singularities, crossings

WRENCH = np.array([1.0, 2.0])
"""The paper's load −i − 2j; w is what the actuators must supply, i.e. minus the load."""


def paper_paths(count: int = 1001) -> dict[str, tuple[np.ndarray, bool]]:
    """The horizontal path of Fig. 3 (branch followed) and the vertical path of Fig. 4 (branch fixed)."""
    s = np.linspace(0.0, 1.0, count)
    horizontal = np.stack([-0.5 + s, np.full(count, 0.1)], axis=1)
    vertical = np.stack([np.full(count, 0.5), -0.5 + 2.0 * s], axis=1)
    return {"paper-horizontal": (horizontal, True), "paper-vertical": (vertical, False)}


def main() -> int:
    mechanism = DualArm2R.paper()
    rows = []
    for case, (points, ordered) in paper_paths().items():
        kinematics = mechanism.gamma(points, ordered=ordered)
        analysis = analyse_singularities(mechanism, kinematics)
        met = ", ".join(f"{c.case} ({c.kind}) at s = {c.position / (len(points) - 1):.3f}" for c in crossings(mechanism, analysis))
        print(f"{case}: {mechanism.describe()}\n  singularities met: {met or 'none'}")
        for name in distributors.names():
            result = distributors.get(name).distribute(kinematics.gamma, WRENCH)
            counts = result.status_counts()
            rows.append({
                "case": case,
                "distributor": name,
                "peak |tau|": float(np.nanmax(np.abs(result.torques))),
                "max residual": float(np.nanmax(result.residual)),
                **{status: count for status, count in counts.items() if count},
            })
    table = pd.DataFrame(rows).fillna(0)
    with pd.option_context("display.width", 160, "display.max_rows", 200):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
