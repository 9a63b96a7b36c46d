"""The cases' problems as a solver test set (``bench export``): QPs for qpbenchmark, exact-cone SOCPs as conic data.

No benchmark of QP solvers holds contact-force, cable-tension or exact friction-cone problems, or sequences of
related problems along a trajectory (qpsolvers/qpbenchmark#12, #101). This writes every reachable point of each case,
for each of its loads, as

- ``problems.parquet``: quadratic programs in the format of qpbenchmark's ``ParquetTestSet`` (its ``ProblemList``
  columns P, q, G, h, A, b, lb, ub, name; matrices flattened row by row): for each instance the limits QP
  (``<case>/qp/…``: min ½τᵀτ s.t. Γᵀτ = w, lower ≤ τ ≤ upper, eq. 7) and, where the case has friction cones, the
  same QP within the inscribed pyramids (``<case>/qp-pyramid/…``: G τ ≤ h of
  :func:`~distributors.geometry.cones.pyramid_rows`, the offsets of the chains' weight folded into h);
- ``conic.parquet``: with cones, the exact-cone SOCP (``<case>/socp/…``) as Clarabel takes it: P, q, A (dense,
  flattened), b, its cones as JSON (``[["zero", d], ["nonnegative", m], ["soc", 3], …]``), with the sizes n and m;
- ``solutions.parquet``: the suite's own answer of each problem: the status of ``qp``, ``qp-cones`` and ``socp`` by
  name, τ where OK and its objective ½‖τ‖² (the optimal cost), re-checked by :meth:`Distributor.distribute`;
- ``sequences.json``: for path cases, the problem names in path order, per case, kind and load: warm-start studies
  solve them in that order, each from the last answer;
- ``closed_chain_forces.py``: the qpbenchmark test set (``qpbenchmark closed_chain_forces.py run``), and
  ``README.md``, which says how to run it.

A grid's points are thinned evenly to at most ``max_instances`` per case and load; a path's are kept in order up to
that many.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

import distributors
from benchmarks.suite.cases import Case
from distributors.core.distribution import STATUS_NAMES

MAX_INSTANCES = 2000
"""Default cap on the instances of one case and load."""

FACETS = 4
"""Side facets of the exported pyramids (those of ``qp-cones``)."""

SET_NAME = "closed_chain_forces"
"""The test set's module; qpbenchmark's loader names its class ``ClosedChainForces`` from it."""

KEYS = ("P", "q", "G", "h", "A", "b", "lb", "ub", "name")
"""The columns of qpbenchmark's ``ProblemList`` (``qpbenchmark/problem_list.py``)."""

TEST_SET_SOURCE = '''"""Force distribution in redundantly actuated closed chains, as exported by `bench export`.

Run: qpbenchmark --results-path results.csv {name}.py run --author YOU, then the same with report (README.md).
"""

from pathlib import Path

from qpbenchmark.parquet_test_set import ParquetTestSet


class ClosedChainForces(ParquetTestSet):
    """The limits QPs and friction-pyramid QPs of the cases: {cases}."""

    description = (
        "Contact-force and actuator-torque distribution: min 1/2 |tau|^2 s.t. Gamma^T tau = w, torque limits "
        "and, with contacts, inscribed friction pyramids. Cases: {cases}."
    )
    title = "Closed-chain force distribution ({count} problems)"
    sparse_only = False

    def __init__(self):
        super().__init__(Path(__file__).with_name("problems.parquet"))
'''

README = """# Solver test set: force distribution in redundantly actuated closed chains

Written by `bench export` ({count} QPs, {conic} SOCPs) from the cases {cases}.

- `problems.parquet`: the QPs, in qpbenchmark's Parquet format; `closed_chain_forces.py` is its test set.
- `conic.parquet`: the exact-cone SOCPs as Clarabel's P, q, A, b and cones.
- `solutions.parquet`: the suite's answer of each problem (status, tau, objective 1/2 |tau|^2).
- `sequences.json`: the problem names of each path in path order (for warm-start studies).

Run qpbenchmark on the QPs (it is on PyPI: `pip install qpbenchmark`), every solver and settings, then its report
(`closed_chain_forces.md`):

    qpbenchmark --results-path results.csv closed_chain_forces.py run --author YOU
    qpbenchmark --results-path results.csv closed_chain_forces.py report --author YOU

`--solver daqp` (or any installed one) runs one solver; its report needs every settings it knows, so run without
`--settings`. Problems whose suite status is INFEASIBLE have no solution: a solver that finds one is wrong. The
instances of a path are consecutive problems of one sequence (`sequences.json`), the order in which a controller
meets them; qpbenchmark solves each from scratch.
"""


def _points(case: Case, valid: np.ndarray, max_instances: int) -> np.ndarray:
    """The reachable points exported: all of a path's up to the cap, in order; a grid's thinned evenly to the cap."""
    if valid.size <= max_instances:
        return valid
    if case.layout == "path":
        return valid[:max_instances]
    return valid[np.unique(np.linspace(0, valid.size - 1, max_instances).round().astype(int))]


def _limits(case: Case, points: np.ndarray, n_actuators: int) -> tuple[np.ndarray, np.ndarray]:
    low = (
        np.full((case.count, n_actuators), -np.inf)
        if case.lower is None
        else np.broadcast_to(case.lower, (case.count, n_actuators))
    )
    high = (
        np.full((case.count, n_actuators), np.inf) if case.upper is None else np.broadcast_to(case.upper, (case.count, n_actuators))
    )
    return np.asarray(low, dtype=float)[points], np.asarray(high, dtype=float)[points]


def case_problems(case: Case, *, max_instances: int = MAX_INSTANCES) -> dict[str, list[dict[str, Any]]]:
    """The rows of one case: 'qp' (qpbenchmark problems), 'conic', 'solutions' and 'sequences' (name lists)."""
    from benchmarks.run.prepare import prepare_case
    from distributors.geometry.cones import pyramid_rows
    from distributors.methods.contact.socp import conic_data

    prepared = prepare_case(case)
    kinematics = prepared.kinematics
    points = _points(case, np.flatnonzero(kinematics.valid), max_instances)
    n_actuators, task_dim = kinematics.gamma.shape[-2:]
    gamma = kinematics.gamma[points]
    lower, upper = _limits(case, points, n_actuators)
    out: dict[str, list[Any]] = {"qp": [], "conic": [], "solutions": [], "sequences": []}
    for load in range(len(case.loads)):
        wrench = np.broadcast_to(case.wrench(load, kinematics=kinematics), (case.count, task_dim))[points]
        all_cones = prepared.cones_for(load)
        cones = None if all_cones is None else all_cones.subset(points)
        kinds = [("qp", "qp")] + ([] if cones is None else [("qp-pyramid", "qp-cones"), ("socp", "socp")])
        rows = None if cones is None else pyramid_rows(cones, FACETS)
        for kind, method in kinds:
            answer = distributors.get(method).distribute(gamma, wrench, lower, upper, cones=None if kind == "qp" else cones)
            names = [f"{case.name}/{kind}/load{load}/{index:05d}" for index in range(points.size)]
            for k, name in enumerate(names):
                ok = answer.status[k] == distributors.Status.OK
                tau = answer.torques[k]
                out["solutions"].append({
                    "name": name, "case": case.name, "kind": kind, "method": method, "load": load, "point": int(points[k]),
                    "status": STATUS_NAMES[int(answer.status[k])], "objective": 0.5 * float(tau @ tau) if ok else np.nan,
                    "tau": tau.astype(float),
                })  # fmt: skip
                if kind == "socp":
                    matrix, right, cone_kinds = conic_data(gamma, wrench, lower, upper, cones, k)
                    out["conic"].append({
                        "name": name, "P": np.eye(n_actuators).ravel(), "q": np.zeros(n_actuators), "A": matrix.ravel(),
                        "b": right, "cones": json.dumps(cone_kinds), "n": n_actuators, "m": int(matrix.shape[0]),
                    })  # fmt: skip
                else:
                    pyramid = kind == "qp-pyramid"
                    out["qp"].append({
                        "P": np.eye(n_actuators).ravel(), "q": np.zeros(n_actuators),
                        "G": rows[0][k].ravel() if pyramid else None, "h": rows[1][k].copy() if pyramid else None,
                        "A": np.ascontiguousarray(gamma[k].T).ravel(), "b": wrench[k].astype(float),
                        "lb": lower[k].copy(), "ub": upper[k].copy(), "name": name,
                    })  # fmt: skip
            if case.layout == "path":
                out["sequences"].append({"case": case.name, "kind": kind, "load": load, "names": names})
    return out


def export_cases(
    cases: Sequence[Case],
    folder: str | Path,
    *,
    max_instances: int = MAX_INSTANCES,
    log: Callable[[str], None] | None = None,
) -> Path:
    """Write the test set of ``cases`` into ``folder`` (created; see the module docstring) and return it."""
    if max_instances < 1:
        raise ValueError(f"max_instances must be at least 1; got {max_instances}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    gathered: dict[str, list[Any]] = {"qp": [], "conic": [], "solutions": [], "sequences": []}
    for case in cases:
        if log is not None:
            log(f"export: {case.name}")
        for key, rows in case_problems(case, max_instances=max_instances).items():
            gathered[key].extend(rows)
    pd.DataFrame(gathered["qp"], columns=list(KEYS)).to_parquet(folder / "problems.parquet", engine="pyarrow", index=False)
    conic_columns = ["name", "P", "q", "A", "b", "cones", "n", "m"]
    pd.DataFrame(gathered["conic"], columns=conic_columns).to_parquet(folder / "conic.parquet", engine="pyarrow", index=False)
    pd.DataFrame(gathered["solutions"]).to_parquet(folder / "solutions.parquet", engine="pyarrow", index=False)
    sequences: dict[str, dict[str, dict[str, list[str]]]] = {}
    for entry in gathered["sequences"]:
        sequences.setdefault(entry["case"], {}).setdefault(entry["kind"], {})[f"load{entry['load']}"] = entry["names"]
    (folder / "sequences.json").write_text(json.dumps(sequences, indent=1), encoding="utf-8")
    names = ", ".join(case.name for case in cases)
    (folder / f"{SET_NAME}.py").write_text(
        TEST_SET_SOURCE.format(name=SET_NAME, cases=names, count=len(gathered["qp"])), encoding="utf-8"
    )
    (folder / "README.md").write_text(
        README.format(count=len(gathered["qp"]), conic=len(gathered["conic"]), cases=names), encoding="utf-8"
    )
    return folder
