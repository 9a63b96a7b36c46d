"""The highs backend: HiGHS (its QP solver, an active set method); through qpsolvers."""

from distributors.backends import Backend

BACKEND = Backend(
    name="highs",
    install_hint="pip install highspy",
    settings={"output_flag": False},
    rtol=1e-8,
    time_limit_key="time_limit",
    registered=False,
)
