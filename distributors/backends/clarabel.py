"""The clarabel backend: Clarabel (interior point, conic); through qpsolvers."""

from distributors.backends import Backend

BACKEND = Backend(
    name="clarabel",
    install_hint="pip install clarabel",
    settings={"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    rtol=1e-8,
    time_limit_key="time_limit",
    registered=True,
    cvxpy_settings={"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
)
