"""Every QP backend is one record, and the registry follows the records."""

from __future__ import annotations

import pytest

import distributors
from distributors.backends import BACKENDS, MODULES, backend, require_qpsolvers_backend
from distributors.methods.baselines.qp import QuadraticProgram


def test_one_record_per_module_named_as_its_module():
    assert list(BACKENDS) == list(MODULES)
    for name, record in BACKENDS.items():
        assert record.name == name and record.install_hint.startswith("pip install")
        assert record.cost in ("per-instance", "slow") and record.rtol > 0


def test_the_registered_qp_distributors_are_the_registered_records():
    registered = {f"qp-{name}" for name, record in BACKENDS.items() if record.registered}
    qp_names = {
        name for name in distributors.names() if name.startswith("qp-") and isinstance(distributors.get(name), QuadraticProgram)
    }
    assert qp_names == registered
    for name in qp_names:
        distributor = distributors.get(name)
        record = BACKENDS[distributor.solver]
        assert distributor.capabilities.equilibrium_rtol == record.rtol
        assert distributors.solves(name) == "QP"


def test_a_missing_backend_names_the_installed_ones_and_the_hint(monkeypatch):
    import qpsolvers

    monkeypatch.setattr(qpsolvers, "available_solvers", ["quadprog"])
    with pytest.raises(distributors.SolverNotAvailableError, match="Installed backends: quadprog. To install it: pip install piqp"):
        require_qpsolvers_backend("piqp")
    assert backend("unknown-solver").install_hint == "pip install 'qpsolvers[unknown-solver]'"
