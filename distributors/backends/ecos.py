"""The ecos backend: ECOS (interior point, conic); through qpsolvers."""

from distributors.backends import Backend

BACKEND = Backend(
    name="ecos",
    install_hint="pip install ecos",
    settings={},
    rtol=1e-9,
    time_limit_key=None,
    registered=False,
)
