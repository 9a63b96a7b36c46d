"""The gurobi backend: Gurobi (commercial; needs a licence); through qpsolvers."""

from distributors.backends import Backend

BACKEND = Backend(
    name="gurobi",
    install_hint="pip install gurobipy",
    settings={},
    rtol=1e-9,
    time_limit_key=None,
    registered=False,
)
