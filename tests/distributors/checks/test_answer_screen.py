"""The last checks every answer gets (``Distributor._finish``): the fused compiled pass against the numpy rules.

The compiled pass only says whether the numpy checks would catch anything; where it says nothing, ``_finish`` skips
them. So its count must be the numpy rules' count on any statuses, τ and residuals, and a distributor that lies
must still be caught with the checks' own messages, with or without limits.
"""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors import Status
from distributors.core.rows import row_all
from distributors.kernels.answer_screen import screen_answers
from tests.conftest import well_conditioned


def _numpy_count(torques, status, relative, rtol, balances):
    ok = status == Status.OK
    caught = ok & ~row_all(np.isfinite(torques))
    if balances:
        caught |= ok & ~(relative <= rtol)
    return int(caught.sum())


@pytest.mark.parametrize("balances", [True, False])
def test_the_count_is_the_numpy_rules_count(rng, balances):
    for _ in range(50):
        count, actuators = int(rng.integers(0, 40)), int(rng.integers(1, 7))
        torques = rng.normal(size=(count, actuators))
        status = rng.choice([int(s) for s in Status], size=count, p=[0.7, 0.1, 0.1, 0.04, 0.04, 0.02]).astype(np.int8)
        relative = 10.0 ** rng.uniform(-16, -6, size=count)
        for values, specials in ((torques.reshape(-1), (np.nan, np.inf, -np.inf)), (relative, (np.nan, np.inf, 1e-9))):
            hit = rng.random(values.size) < 0.08
            values[hit] = rng.choice(specials, size=int(hit.sum()))
        violation = np.full(count, 7.0)
        got = screen_answers(torques, status, relative, 1e-9, balances, violation)
        assert got == _numpy_count(torques, status, relative, 1e-9, balances)
        np.testing.assert_array_equal(violation, np.where(status == Status.OK, 0.0, np.nan))


class _Liar(distributors.Distributor):
    """The minimum-norm τ, spoiled at chosen instances: NaN, an infinity, a wrong value."""

    capabilities = distributors.Capabilities(
        guarantees=distributors.Guarantees(balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        performance=distributors.Performance(closed_form=True, cost="batch"),
        family="baseline",
    )

    def _solve(self, problem):
        normal = np.einsum("nij,nik->njk", problem.gamma, problem.gamma)
        torques = np.einsum("nij,nj->ni", problem.gamma, np.linalg.solve(normal, problem.wrench[..., None])[..., 0])
        torques[0, 1] = np.nan
        torques[1, 0] = np.inf
        torques[2] += 1e-3
        return distributors.SolveOutput(torques=torques)


@pytest.mark.parametrize("limits", [None, 50.0])
def test_a_lying_method_is_caught_with_the_checks_messages(rng, limits):
    gamma, wrench = well_conditioned(rng, 6, 4, 2)
    bound = None if limits is None else np.full(4, limits)
    result = _Liar().distribute(gamma, wrench, None if bound is None else -bound, bound)
    np.testing.assert_array_equal(result.status, [Status.FAILED] * 3 + [Status.OK] * 3)
    assert result.messages[0] == result.messages[1] == "failed: the answer is not finite"
    assert result.messages[2].startswith("inaccurate: relative equilibrium residual")
    assert np.isnan(result.torques[:3]).all() and np.isnan(result.limit_violation[:3]).all()
    np.testing.assert_array_equal(result.limit_violation[3:], 0.0)
    honest = distributors.get("min-norm", kernel="generic").distribute(gamma[3:], wrench[3:])
    np.testing.assert_allclose(result.torques[3:], honest.torques, rtol=1e-12)


def test_a_method_that_does_not_balance_w_is_unbalanced_never_ok(rng):
    """Without ``balances_wrench``, an answer beyond the tolerance keeps its τ under UNBALANCED (for comparison), not OK."""

    class Unbalanced(_Liar):
        capabilities = distributors.Capabilities(
            guarantees=distributors.Guarantees(deterministic=True, unique_solution=True, complete=True),
            performance=distributors.Performance(closed_form=True, cost="batch"),
            family="baseline",
        )

    gamma, wrench = well_conditioned(rng, 4, 4, 2)
    result = Unbalanced().distribute(gamma, wrench)
    np.testing.assert_array_equal(result.status, [Status.FAILED, Status.FAILED, Status.UNBALANCED, Status.OK])
    assert result.messages[2].startswith("unbalanced: relative equilibrium residual")
    honest = distributors.get("min-norm", kernel="generic").distribute(gamma[2], wrench[2])
    np.testing.assert_allclose(result.torques[2], honest.torques + 1e-3, rtol=1e-12)  # the spoilt τ, as returned
    assert result.relative_residual[2] > 1e-9 and not result.ok[2] and result.answered[2]
