"""The proxqp backend: ProxQP (proximal augmented Lagrangian, from proxsuite); through qpsolvers."""

from distributors.backends import Backend

BACKEND = Backend(
    name="proxqp",
    install_hint="pip install proxsuite",
    settings={"eps_abs": 1e-10, "eps_rel": 0.0},
    rtol=1e-8,
    time_limit_key=None,
    registered=False,
)
