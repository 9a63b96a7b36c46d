"""The cvxopt backend: CVXOPT (interior point); through qpsolvers."""

from distributors.backends import Backend

BACKEND = Backend(
    name="cvxopt",
    install_hint="pip install cvxopt",
    settings={},
    rtol=1e-9,
    time_limit_key=None,
    registered=False,
)
