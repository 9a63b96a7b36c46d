"""The piqp backend: PIQP (proximal interior point); through qpsolvers."""

from distributors.backends import Backend

BACKEND = Backend(
    name="piqp",
    install_hint="pip install piqp",
    settings={"eps_abs": 1e-10, "eps_rel": 1e-10},
    rtol=1e-8,
    time_limit_key=None,
    registered=False,
)
