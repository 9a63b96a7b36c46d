"""Distributors with options from the command line and from files: 'qp(solver=piqp)', 'mu(power=3)'."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import distributors
from benchmarks.cli import main
from benchmarks.run import fingerprints
from tests.conftest import well_conditioned


def test_a_spec_builds_what_the_python_call_builds(rng):
    gamma, wrench = well_conditioned(rng, 20, 4, 2)
    for spec, name, options in [
        ("mu(power=3)", "mu", {"power": 3}),
        ("qp(solver=daqp, time_limit=5)", "qp", {"solver": "daqp", "time_limit": 5}),
        ("master-slave(primary=[0, 2])", "master-slave", {"primary": (0, 2)}),
        ("smooth-qp(smoothing=0.5)", "smooth-qp", {"smoothing": 0.5}),
    ]:
        from_spec = distributors.get(spec).distribute(gamma, wrench, -3, 3)
        direct = distributors.get(name, **options).distribute(gamma, wrench, -3, 3)
        np.testing.assert_array_equal(from_spec.status, direct.status)
        np.testing.assert_allclose(from_spec.torques, direct.torques, rtol=1e-12, atol=1e-12)


def test_specs_are_named_canonically_and_hashed_apart():
    written = distributors.spec_name(*distributors.parse_spec("qp( time_limit = 5 , solver = 'daqp' )"))
    assert written == "qp(solver=daqp,time_limit=5)"
    assert distributors.parse_spec("mu") == ("mu", {})
    assert fingerprints.distributor_fingerprint("mu(power=3)") != fingerprints.distributor_fingerprint("mu")
    assert distributors.solves("qp(solver=daqp)") is None  # options may change the problem: not merged with 'QP'


@pytest.mark.parametrize(
    ("spec", "says"),
    [
        ("qp(solvr=daqp)", "unexpected keyword argument 'solvr'"),
        ("mu(power=-1)", "power must be"),
        ("nothing(a=1)", "unknown distributor"),
        ("qp(solver)", "key=value"),
        ("mu(power=1e)", "cannot read the option value"),
    ],
)
def test_a_bad_spec_is_a_usage_error_that_says_why(tmp_path, capfd, spec, says):
    code = main(["run", "paper-horizontal", "--distributors", spec, "--output", str(tmp_path), "--quiet", "--no-report"])
    assert code == 2 and says in capfd.readouterr().err
    assert not any(tmp_path.iterdir())


def test_a_run_and_a_study_with_specs(tmp_path):
    assert main(["run", "paper-horizontal", "--distributors", "mu(power=2)", "mu2", "--output", str(tmp_path), "--run-id", "r",
                 "--quiet", "--no-report", "--no-variants", "--jobs", "1"]) == 0  # fmt: skip
    summary = pd.read_csv(tmp_path / "r" / "summary.csv").set_index("distributor")
    assert summary.loc["mu(power=2)", "peak_torque"] == pytest.approx(summary.loc["mu2", "peak_torque"], rel=1e-12)
    assert (tmp_path / "r" / "points" / "paper-horizontal" / "mu(power=2).csv.gz").exists()
    assert main(["run", "--resume", "r", "--output", str(tmp_path), "--quiet", "--no-report"]) == 0
    study = tmp_path / "study.toml"
    study.write_text(
        '[study]\nname = "s"\nmechanism = "dual-arm-2r"\npath = { start = [0.5, -0.5], end = [0.5, 1.5], points = 21 }\n'
        'loads = [[1.0, 2.0]]\ndistributors = ["mu(power=2)", "min-norm"]\n[study.axes]\nlimit = [0, 1.5]\n'
    )
    assert main(["sweep", str(study), "--output", str(tmp_path), "--run-id", "s", "--quiet", "--no-report"]) == 0
    table = pd.read_csv(tmp_path / "s" / "study.csv")
    assert set(table["distributor"]) == {"mu(power=2)", "min-norm"}


def test_a_study_axis_over_a_distributor_option(tmp_path):
    """'options.mu.power' = [1, 2, 3]: each combination runs mu with that power; mu(power=2) is min-norm (Cauchy–Binet)."""
    study = tmp_path / "powers.toml"
    study.write_text(
        '[study]\nname = "powers"\nmechanism = "dual-arm-2r"\npath = { start = [0.5, -0.5], end = [0.5, 1.5], points = 51 }\n'
        'loads = [[1.0, 2.0]]\ndistributors = ["mu", "min-norm"]\n[study.axes]\n"options.mu.power" = [1, 2, 3]\n'
    )
    assert main(["sweep", str(study), "--output", str(tmp_path), "--run-id", "p", "--quiet"]) == 0
    table = pd.read_csv(tmp_path / "p" / "study.csv")
    assert set(table["distributor"]) == {"mu(power=1)", "mu(power=2)", "mu(power=3)", "min-norm"}
    second = table[table["options.mu.power"] == 2].set_index("distributor")
    assert second.loc["mu(power=2)", "peak_torque"] == pytest.approx(second.loc["min-norm", "peak_torque"], rel=1e-10)
    bad = tmp_path / "bad.toml"
    bad.write_text(study.read_text().replace('"options.mu.power"', '"options.mu.powr"'))
    assert main(["sweep", str(bad), "--output", str(tmp_path), "--quiet"]) == 2
    other = tmp_path / "other.toml"
    other.write_text(study.read_text().replace('"options.mu.power"', '"options.qp.solver"'))
    assert main(["sweep", str(other), "--output", str(tmp_path), "--quiet"]) == 2  # qp is not among the study's
