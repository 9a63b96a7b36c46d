"""The osqp backend: OSQP (ADMM, sparse), through qpsolvers.

Its defaults are off by about 1e-2 on these problems, hence the tight
tolerances and polishing; its answers are held to 1e-8.
"""

from distributors.backends import Backend

BACKEND = Backend(
    name="osqp",
    install_hint="pip install osqp",
    settings={
        "eps_abs": 1e-10,
        "eps_rel": 1e-10,
        "eps_prim_inf": 1e-12,
        "eps_dual_inf": 1e-12,
        "polishing": True,
        "max_iter": 200_000,
    },
    rtol=1e-8,
    time_limit_key="time_limit",
    registered=True,
    cvxpy_settings={"eps_abs": 1e-10, "eps_rel": 1e-10, "polish": True, "max_iter": 200_000},
)
