"""The per-point files: written from Arrow arrays, they hold the bytes a pandas DataFrame of the same columns gives,
and read back into the same distributions."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import distributors
from benchmarks.run.point_files import STATUS_NAMES, contact_columns, read_outcomes, tau_columns, write_outcomes
from benchmarks.run.prepare import coordinate_frame, prepare_case
from benchmarks.run.runner import distribute_case
from benchmarks.suite.cases import get_case
from run_format import RunPaths, write_csv


def _frame_by_pandas(prepared, name, load_index, result) -> pd.DataFrame:
    """The per-point columns as a DataFrame, built independently of :func:`benchmarks.run.point_files.point_table`."""
    case = prepared.case
    columns = {"case": case.name, "distributor": name, "load": load_index, "load_label": case.load_labels[load_index]}
    columns.update(coordinate_frame(case))
    columns.update(dict(zip(tau_columns(result.torques.shape[1]), result.torques.T)))
    columns["status"] = STATUS_NAMES[result.status]
    columns.update(residual=result.residual, relative_residual=result.relative_residual, limit_violation=result.limit_violation)
    columns["cone_violation"] = np.full(case.count, np.nan) if result.cone_violation is None else result.cone_violation
    columns.update(contact_columns(prepared, result))
    gravity = prepared.kinematics.gravity_torques
    if gravity is not None:  # the chains' weight: g(q) per actuator and the task wrench per point
        columns.update({f"g_{k + 1}": gravity[:, k] for k in range(gravity.shape[1])})
        wrench = np.broadcast_to(case.task_wrench(load_index), (case.count, 6))
        columns.update({f"w_{k + 1}": wrench[:, k] for k in range(6)})
    claimed = result.solver.claimed_solved if result.solver is not None else None
    columns["solver_claimed"] = [""] * case.count if claimed is None else np.where(claimed, "yes", "no")
    columns["message"] = result.messages
    return pd.DataFrame(columns)


@pytest.fixture(scope="module")
def finger():
    return prepare_case(get_case("trifinger-cube-path"))


@pytest.mark.parametrize("name", ["mu", "qp-cones"])
def test_point_files_hold_the_bytes_of_a_dataframe_of_the_same_columns(name, finger, tmp_path):
    """With contacts, solver claims or none, NaN, non-OK statuses and messages (one Γ made non-finite): the file
    written from Arrow arrays equals, byte for byte, the file pandas' frame of the same columns gives."""
    distributor = distributors.get(name)
    outcomes = [distribute_case(finger, distributor, load) for load in range(len(finger.case.loads))]
    paths = RunPaths(tmp_path / "run")
    broken = outcomes[0].distribution
    broken.status[:3] = distributors.Status.INVALID
    broken.torques[:3] = np.nan
    broken.messages[:3] = 'a "quoted", text'
    write_outcomes(paths, finger, name, outcomes)
    frame = pd.concat([_frame_by_pandas(finger, name, k, o.distribution) for k, o in enumerate(outcomes)], ignore_index=True)
    write_csv(frame, tmp_path / "by-pandas.csv.gz")
    statuses = set(frame["status"])
    assert len(statuses) >= 2 and "INVALID" in statuses and frame.isna().any().any()
    assert (tmp_path / "by-pandas.csv.gz").read_bytes() == paths.points(finger.case.name, name).read_bytes()
    back = read_outcomes(paths, finger, name)
    for written, read in zip(outcomes, back):
        np.testing.assert_array_equal(read.distribution.torques, written.distribution.torques)
        np.testing.assert_array_equal(read.distribution.status, written.distribution.status)
        np.testing.assert_array_equal(read.distribution.messages, written.distribution.messages)
