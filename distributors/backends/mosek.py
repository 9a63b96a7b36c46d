"""The mosek backend: MOSEK (commercial; needs a licence); through qpsolvers."""

from distributors.backends import Backend

BACKEND = Backend(
    name="mosek",
    install_hint="pip install mosek",
    settings={},
    rtol=1e-9,
    time_limit_key=None,
    registered=False,
)
