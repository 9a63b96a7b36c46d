"""The conformance suite every distributor must pass, public so that a method of your own can run it in its tests.

As scikit-learn's ``check_estimator``, the checks pick themselves from what the distributor declares
(:class:`~distributors.core.capabilities.Capabilities`): equilibrium within ``equilibrium_rtol`` where it
``balances_wrench``, limits where it ``honours_limits``, identical answers where it is ``deterministic``, and so
on. Every method, whatever it declares, must give a status to every instance (``SINGULAR`` for a rank-deficient Γ,
``INVALID`` for non-finite numbers) while computing the rest of the batch, broadcast leading dimensions, leave its
inputs alone, and raise :class:`~distributors.core.errors.InvalidProblemError` naming the shapes of a malformed
problem.

::

    from distributors.contract import check_distributor

    def test_my_method_keeps_the_contract():
        check_distributor(MyMethod())                   # raises ContractError naming every check that failed

    @pytest.mark.parametrize("check", applicable_checks(MyMethod()), ids=lambda check: check.__name__)
    def test_each_check(check):                         # one test per check, to see them separately
        check(MyMethod())

The problems are random but well conditioned (cond Γ ≤ 50) from a fixed seed, of shapes (4, 2), (3, 2) and
(6, 3); the lower bound on peak torque that the limits checks need comes from ``min-max``.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping

import numpy as np

from distributors.core.distribution import Status
from distributors.core.distributor import Distributor
from distributors.core.errors import InvalidProblemError
from distributors.registry import get

SEED = 20261215
"""The seed of every check's problems."""

SHAPES = ((4, 2), (3, 2), (6, 3))
"""The (r, d) of the equilibrium check."""

WIDE_BOUND = 1e3
"""The box a method that needs bounds is given where a check poses a problem without limits: it never binds."""

Check = Callable[[Distributor], None]


class ContractError(AssertionError):
    """Raised by :func:`check_distributor`: the checks that failed, each with its message."""


def well_conditioned(rng: np.random.Generator, batch: int, n_actuators: int, task_dim: int, max_cond: float = 50.0):
    """Random Γ (batch, r, d) whose every instance has cond(Γ) ≤ ``max_cond``, and w (batch, d)."""
    gammas = []
    while len(gammas) < batch:
        candidate = rng.normal(size=(n_actuators, task_dim))
        if np.linalg.cond(candidate) <= max_cond:
            gammas.append(candidate)
    return np.array(gammas), rng.normal(size=(batch, task_dim))


def no_limits(distributor: Distributor) -> dict:
    """No limits, or, for a method defined by its bounds (``needs_bounds``), a box that never binds on unit problems."""
    return {"lower": -WIDE_BOUND, "upper": WIDE_BOUND} if distributor.capabilities.needs_bounds else {}


def fits(distributor: Distributor, shape: tuple[int, ...]) -> bool:
    """Whether the method handles problems of this (…, r, d) (its ``max_redundancy``)."""
    most = distributor.capabilities.max_redundancy
    return most is None or shape[-2] - shape[-1] <= most


def answered(distributor: Distributor, status: np.ndarray) -> np.ndarray:
    """Where ``status`` is what a computed answer gets: OK, and, for a method that does not balance the wrench
    (``balances_wrench`` False: eq. 15 as printed), also UNBALANCED (its τ is kept, but it is never OK)."""
    status = np.asarray(status)
    if distributor.capabilities.balances_wrench:
        return status == Status.OK
    return (status == Status.OK) | (status == Status.UNBALANCED)


def _rng() -> np.random.Generator:
    return np.random.default_rng(SEED)


def check_equilibrium(distributor: Distributor) -> None:
    """Every well-conditioned instance is OK; where the method balances the wrench, within its tolerance, and the
    residual it reports is the one recomputed here."""
    capabilities = distributor.capabilities
    for shape in SHAPES:
        if not fits(distributor, shape):
            continue
        gamma, wrench = well_conditioned(_rng(), 12, *shape)
        result = distributor.distribute(gamma, wrench, **no_limits(distributor))
        assert result.torques.shape == (12, shape[0]), f"τ has shape {result.torques.shape} for 12 instances of {shape}"
        assert answered(distributor, result.status).all(), f"{shape}: an instance is not OK: {list(result.messages)}"
        if capabilities.balances_wrench:
            worst = float(result.relative_residual.max())
            bound = capabilities.equilibrium_rtol
            assert worst <= bound, f"{shape}: relative residual {worst:.3g} > {bound}"
            independent = np.abs(np.einsum("nrd,nr->nd", gamma, result.torques) - wrench).max(axis=1)
            np.testing.assert_allclose(result.residual, independent, rtol=0, atol=1e-15, err_msg=f"{shape}: reported residual")


def check_batch_equals_single_calls(distributor: Distributor) -> None:
    """A batched call answers each instance as a call on that instance alone (the optimum, where τ is not unique)."""
    capabilities = distributor.capabilities
    gamma, wrench = well_conditioned(_rng(), 6, 4, 2)
    lower, upper = -np.full(4, 5.0), np.full(4, 5.0)
    batched = distributor.distribute(gamma, wrench, lower, upper)
    for k in range(6):
        single = distributor.distribute(gamma[k], wrench[k], lower, upper)
        assert single.torques.shape == (4,), f"one instance gave τ of shape {single.torques.shape}"
        assert single.status == batched.status[k], f"instance {k}: {single.status} alone, {batched.status[k]} in the batch"
        if capabilities.unique_solution:
            np.testing.assert_allclose(single.torques, batched.torques[k], rtol=1e-12, atol=1e-12, err_msg=f"instance {k}")
        else:  # another point of the optimal face is fine; the optimum is not
            np.testing.assert_allclose(single.info["objective"], batched.info["objective"][k], rtol=1e-9, atol=1e-12)
            assert single.status != Status.OK or single.relative_residual <= capabilities.equilibrium_rtol


def check_broadcasting(distributor: Distributor) -> None:
    """Leading dimensions of Γ and w broadcast together, as if they had been broadcast beforehand."""
    rng = _rng()
    gamma, _ = well_conditioned(rng, 3, 4, 2)
    loads = rng.normal(size=(2, 2))
    result = distributor.distribute(gamma[:, None], loads[None, :], **no_limits(distributor))
    shapes = result.torques.shape, result.status.shape
    assert shapes == ((3, 2, 4), (3, 2)), f"τ and status of shapes {shapes} for a (3, 1) × (1, 2) batch"
    explicit = distributor.distribute(
        np.broadcast_to(gamma[:, None], (3, 2, 4, 2)), np.broadcast_to(loads[None, :], (3, 2, 2)), **no_limits(distributor)
    )
    np.testing.assert_array_equal(result.status, explicit.status)
    if distributor.capabilities.closed_form:
        np.testing.assert_array_equal(result.torques, explicit.torques)
    else:  # a solver warm-started by the first call may land a rounding away
        np.testing.assert_allclose(result.torques, explicit.torques, rtol=1e-12, atol=1e-12)


def check_inputs_untouched_and_determinism(distributor: Distributor) -> None:
    """The inputs are never written; a deterministic method gives the same bits twice (on two copies of it, as two
    fresh instances would: a solver's warm start may move the last bits of a second call on the same instance)."""
    twin = copy.deepcopy(distributor)
    gamma, wrench = well_conditioned(_rng(), 5, 4, 2)
    lower, upper = np.full((5, 4), -3.0), np.full((5, 4), 3.0)
    copies = [array.copy() for array in (gamma, wrench, lower, upper)]
    first = distributor.distribute(gamma, wrench, lower, upper)
    for name, original, kept in zip(("gamma", "wrench", "lower", "upper"), (gamma, wrench, lower, upper), copies):
        np.testing.assert_array_equal(original, kept, err_msg=f"distribute wrote into {name}")
    if distributor.capabilities.deterministic:
        second = twin.distribute(gamma, wrench, lower, upper)
        np.testing.assert_array_equal(first.torques, second.torques)
        np.testing.assert_array_equal(first.status, second.status)


def check_rank_deficient_instance(distributor: Distributor) -> None:
    """A rank-deficient Γ (no τ balances a generic w) is SINGULAR with NaN torques; the rest is computed."""
    rng = _rng()
    gamma, wrench = well_conditioned(rng, 3, 4, 2)
    gamma[1] = np.outer(rng.normal(size=4), [1.0, 2.0])  # every row parallel: rank 1
    result = distributor.distribute(gamma, wrench, **no_limits(distributor))
    assert result.status[1] == Status.SINGULAR and np.isnan(result.torques[1]).all(), f"rank 1: {result.status[1]}"
    assert answered(distributor, result.status[[0, 2]]).all(), f"the others: {result.status}"


def check_non_finite_instances(distributor: Distributor) -> None:
    """NaN or ±inf in Γ or w makes that instance INVALID, with NaN torques; the rest is computed."""
    for bad in (np.nan, np.inf, -np.inf):
        gamma, wrench = well_conditioned(_rng(), 4, 4, 2)
        gamma[1, 2, 0] = bad
        wrench[3, 1] = bad
        result = distributor.distribute(gamma, wrench, **no_limits(distributor))
        np.testing.assert_array_equal(result.status[[1, 3]], Status.INVALID, err_msg=f"with {bad} in Γ[1] and w[3]")
        assert answered(distributor, result.status[[0, 2]]).all(), f"with {bad} in Γ[1] and w[3]: {result.status}"
        assert np.isnan(result.torques[[1, 3]]).all() and np.isfinite(result.torques[[0, 2]]).all()


def check_nan_limit(distributor: Distributor) -> None:
    """A NaN limit makes its instance INVALID."""
    gamma, wrench = well_conditioned(_rng(), 2, 4, 2)
    lower = np.full((2, 4), -10.0)
    lower[0, 1] = np.nan
    result = distributor.distribute(gamma, wrench, lower, 10.0)
    assert result.status[0] == Status.INVALID and answered(distributor, result.status[1]), f"statuses {result.status}"


def check_limits(distributor: Distributor) -> None:
    """Limits between the least peak and the min-norm peak: honoured where declared, else the violation is reported
    exactly; a method that is not ``complete`` may miss feasible instances only as FAILED, saying they are feasible."""
    capabilities = distributor.capabilities
    gamma, wrench = well_conditioned(_rng(), 20, 4, 2)
    wrench *= 3.0
    limit = 1.05 * get("min-max").distribute(gamma, wrench).info["peak"]  # feasible, and binding for most methods
    lower, upper = -limit[:, None] * np.ones(4), limit[:, None] * np.ones(4)
    result = distributor.distribute(gamma, wrench, lower, upper)
    computed = np.ones(20, dtype=bool)
    if not capabilities.complete:
        computed = result.status == Status.OK
        assert (result.status[~computed] == Status.FAILED).all(), f"missed instances: {result.status[~computed]}"
        assert all("the problem is feasible" in message for message in result.messages[~computed])
    assert answered(distributor, result.status[computed]).all(), list(result.messages)
    torques, violation, limit = result.torques[computed], result.limit_violation[computed], limit[computed]
    if capabilities.honours_limits:
        size = np.maximum(limit, np.abs(torques).max(axis=1))  # the rule of verification.bound_scales
        assert np.all(violation <= capabilities.limit_atol * size), f"violation up to {violation.max():.3g}"
        assert np.all(np.abs(torques) <= limit[:, None] * (1 + 1e-7))
    else:
        expected = np.maximum(0, np.max(np.abs(torques) - limit[:, None], axis=1))
        np.testing.assert_allclose(violation, expected, rtol=1e-12, atol=1e-15, err_msg="reported limit violation")


def check_infeasible_limits(distributor: Distributor) -> None:
    """Limits below the least peak: INFEASIBLE where the method honours limits, else OK with the violation reported."""
    gamma, wrench = well_conditioned(_rng(), 3, 4, 2)
    peaks = get("min-max").distribute(gamma, wrench).info["peak"]
    limit = np.array([0.5, 2.0, 0.5])[:, None] * peaks[:, None] * np.ones(4)  # instances 0 and 2 are impossible
    result = distributor.distribute(gamma, wrench, -limit, limit)
    if distributor.capabilities.honours_limits:
        np.testing.assert_array_equal(result.status, [Status.INFEASIBLE, Status.OK, Status.INFEASIBLE])
        assert np.isnan(result.torques[[0, 2]]).all()
    else:
        assert answered(distributor, result.status).all(), list(result.messages)
        assert result.limit_violation[0] > 0 and result.limit_violation[2] > 0


def _raises(call: Callable[[], object], fragment: str) -> None:
    try:
        call()
    except InvalidProblemError as error:
        assert fragment in str(error), f"the message {str(error)!r} does not say {fragment!r}"
        return
    raise AssertionError(f"no InvalidProblemError (expected one that says {fragment!r})")


def check_bad_shapes(distributor: Distributor) -> None:
    """Malformed problems raise InvalidProblemError naming what is wrong."""
    _raises(lambda: distributor.distribute(np.ones((4, 3)), np.ones(2)), "(4, 3)")
    _raises(lambda: distributor.distribute(np.ones((2, 3)), np.ones(3)), "r = 2 actuators for d = 3")
    _raises(lambda: distributor.distribute(np.ones((3, 4, 2)), np.ones((5, 2))), "do not broadcast")
    _raises(lambda: distributor.distribute(np.eye(2), np.ones(2), lower=[0.0, 2.0], upper=[1.0, 1.0]), "lower = 2.0 > upper = 1.0")
    _raises(lambda: distributor.distribute(np.array([["a", "b"], ["c", "d"]]), np.ones(2)), "numeric")
    _raises(lambda: distributor.distribute(np.ones(4), np.ones(2)), "shape")


def check_needs_bounds(distributor: Distributor) -> None:
    """A method defined by its bounds makes an instance without them INVALID, naming the actuator."""
    gamma, wrench = well_conditioned(_rng(), 3, 4, 2)
    upper = np.full((3, 4), 5.0)
    upper[1, 2] = np.inf
    result = distributor.distribute(gamma, wrench, -5.0, upper)
    np.testing.assert_array_equal(result.status, [Status.OK, Status.INVALID, Status.OK])
    assert "actuator 3 has [-5, inf]" in result.messages[1], result.messages[1]
    nothing = distributor.distribute(gamma, wrench)
    assert (nothing.status == Status.INVALID).all() and "limits" in nothing.messages[0]


def check_max_redundancy(distributor: Distributor) -> None:
    """A problem beyond the method's ``max_redundancy`` raises, naming r and d."""
    most = distributor.capabilities.max_redundancy
    _raises(lambda: distributor.distribute(np.ones((most + 3, 2)), np.ones(2), -1.0, 1.0), f"r = {most + 3}, d = 2")


CHECKS: Mapping[Check, Callable[[Distributor], bool]] = {
    check_equilibrium: lambda distributor: True,
    check_batch_equals_single_calls: lambda distributor: not distributor.capabilities.needs_ordered_batch,
    check_broadcasting: lambda distributor: True,
    check_inputs_untouched_and_determinism: lambda distributor: True,
    check_rank_deficient_instance: lambda distributor: True,
    check_non_finite_instances: lambda distributor: True,
    check_nan_limit: lambda distributor: True,
    check_limits: lambda distributor: True,
    check_infeasible_limits: lambda distributor: True,
    check_bad_shapes: lambda distributor: True,
    check_needs_bounds: lambda distributor: distributor.capabilities.needs_bounds,
    check_max_redundancy: lambda distributor: distributor.capabilities.max_redundancy is not None,
}
"""Every check, with when it applies (from the distributor's capabilities)."""


def applicable_checks(distributor: Distributor) -> list[Check]:
    """The checks that apply to ``distributor``, in order."""
    return [check for check, applies in CHECKS.items() if applies(distributor)]


def check_distributor(distributor: Distributor | str, *, expected_failures: Mapping[str, str] | None = None) -> list[str]:
    """Run every applicable check on ``distributor`` (an instance, or a registered name or spec).

    Parameters
    ----------
    distributor : Distributor or str
    expected_failures : mapping of check name to reason, optional
        Checks known to fail, declared as data with the reason; they are run, and a pass is reported as an error
        (the declaration is stale).

    Returns
    -------
    list of str
        The names of the checks that ran.

    Raises
    ------
    ContractError
        Naming every check that failed (or passed against its declared expected failure), with its message.
    """
    method = get(distributor) if isinstance(distributor, str) else distributor
    if not isinstance(method, Distributor):
        raise TypeError(f"check_distributor needs a Distributor or a registered name; got {distributor!r}")
    expected = dict(expected_failures or {})
    unknown = sorted(set(expected) - {check.__name__ for check in CHECKS})
    if unknown:
        raise ValueError(f"expected_failures names unknown checks {unknown}; the checks: {[c.__name__ for c in CHECKS]}")
    failures, ran = [], []
    for check in applicable_checks(method):
        ran.append(check.__name__)
        try:
            check(copy.deepcopy(method))  # each check starts from the instance as given, whatever the last one cached
        except AssertionError as error:
            if check.__name__ not in expected:
                failures.append(f"{check.__name__}: {error}")
        else:
            if check.__name__ in expected:
                failures.append(f"{check.__name__}: passed, but is declared to fail ({expected[check.__name__]})")
    if failures:
        raise ContractError(f"{type(method).__name__} breaks the contract:\n" + "\n".join(failures))
    return ran
