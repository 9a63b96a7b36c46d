"""``bench export``: the problems as qpbenchmark reads them, solved again by other solvers, give the suite's answers."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pandas as pd
import pytest

from benchmarks.cli import main
from benchmarks.export.solver_sets import SET_NAME

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("solver-set")
    assert (
        main(["export", "trifinger-cube-path", "paper-horizontal-limits", "--per-case", "30", "--output", str(folder), "--quiet"])
        == 0
    )
    return folder


def test_qpbenchmark_reads_the_set_and_daqp_gives_the_suites_answers(exported):
    import qpsolvers

    spec = importlib.util.spec_from_file_location(SET_NAME, exported / f"{SET_NAME}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    test_set = module.ClosedChainForces()  # the class name qpbenchmark's loader derives from the file name
    solutions = pd.read_parquet(exported / "solutions.parquet").set_index("name")
    kinds = set()
    for problem in test_set:
        expected = solutions.loc[problem.name]
        kinds.add(expected["kind"])
        found = qpsolvers.solve_problem(problem, solver="daqp")
        if expected["status"] == "OK":
            assert found.found, problem.name
            np.testing.assert_allclose(found.x, expected["tau"], atol=1e-7 * max(1.0, np.abs(expected["tau"]).max()))
            assert 0.5 * found.x @ found.x == pytest.approx(expected["objective"], rel=1e-7, abs=1e-12)
        elif expected["status"] == "INFEASIBLE":
            assert not found.found, problem.name
    assert kinds == {"qp", "qp-pyramid"}
    statuses = set(solutions["status"])
    assert {"OK", "INFEASIBLE"} <= statuses  # the paper's limits case has loads out of reach


def test_the_exact_cone_problems_solve_to_the_suites_answers_in_clarabel(exported):
    import clarabel
    from scipy import sparse

    conic = pd.read_parquet(exported / "conic.parquet")
    solutions = pd.read_parquet(exported / "solutions.parquet").set_index("name")
    make = {"zero": clarabel.ZeroConeT, "nonnegative": clarabel.NonnegativeConeT, "soc": clarabel.SecondOrderConeT}
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    from benchmarks.suite.cases import get_case

    assert len(conic) == 30 * len(get_case("trifinger-cube-path").loads)  # every load of the one case with cones
    for row in conic.itertuples():
        n, m = int(row.n), int(row.m)
        matrix = sparse.csc_matrix(np.asarray(row.A).reshape(m, n))
        cones = [make[kind](size) for kind, size in json.loads(row.cones) if size > 0]
        solution = clarabel.DefaultSolver(sparse.csc_matrix(np.asarray(row.P).reshape(n, n)), np.asarray(row.q), matrix,
                                          np.asarray(row.b), cones, settings).solve()  # fmt: skip
        expected = solutions.loc[row.name]
        if expected["status"] == "OK":
            assert str(solution.status) == "Solved"
            np.testing.assert_allclose(solution.x, expected["tau"], atol=1e-5 * max(1.0, np.abs(expected["tau"]).max()))


def test_sequences_list_a_paths_problems_in_path_order(exported):
    sequences = json.loads((exported / "sequences.json").read_text())
    solutions = pd.read_parquet(exported / "solutions.parquet").set_index("name")
    names = sequences["trifinger-cube-path"]["qp"]["load0"]
    assert len(names) == 30
    points = solutions.loc[names, "point"].to_numpy()
    assert (np.diff(points) > 0).all()
    assert set(sequences["trifinger-cube-path"]) == {"qp", "qp-pyramid", "socp"}


def test_a_bad_size_is_a_usage_error(tmp_path, capsys):
    assert main(["export", "paper-horizontal", "--per-case", "0", "--output", str(tmp_path / "x")]) == 2
    assert "--per-case must be at least 1" in capsys.readouterr().err
