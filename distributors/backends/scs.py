"""The scs backend: SCS (splitting conic solver): first order, held to 1e-6; through qpsolvers."""

from distributors.backends import Backend

BACKEND = Backend(
    name="scs",
    install_hint="pip install scs",
    settings={"eps_abs": 1e-9, "eps_rel": 1e-9},
    rtol=1e-6,
    time_limit_key=None,
    registered=False,
)
