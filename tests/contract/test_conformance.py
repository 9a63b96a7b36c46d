"""Conformance suite: every registered distributor through every check of :mod:`distributors.contract` that its
declared capabilities select, and the suite itself against methods that break the contract on purpose."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors.contract import CHECKS, ContractError, applicable_checks, check_distributor

NAMES = distributors.names()
CASES = [(name, check) for name in NAMES for check in applicable_checks(distributors.get(name))]


@pytest.mark.parametrize("name, check", CASES, ids=[f"{name}-{check.__name__}" for name, check in CASES])
def test_registered_distributor_keeps_the_contract(name, check):
    check(distributors.get(name))


def test_checks_follow_the_capabilities():
    bounded = distributors.get("cable-closed-form")
    assert distributors.contract.check_needs_bounds in applicable_checks(bounded)
    assert distributors.contract.check_needs_bounds not in applicable_checks(distributors.get("mu"))
    assert distributors.contract.check_batch_equals_single_calls not in applicable_checks(distributors.get("smooth-qp"))
    assert set(applicable_checks(distributors.get("mu"))) <= set(CHECKS)


class _Unbalanced(distributors.Distributor):
    """Claims to balance the wrench and returns half of the minimum-norm torques."""

    capabilities = distributors.Capabilities(
        guarantees=distributors.Guarantees(balances_wrench=True, deterministic=True, unique_solution=True)
    )

    def _solve(self, problem):
        pseudo = np.linalg.pinv(np.swapaxes(problem.gamma, 1, 2))
        return distributors.SolveOutput(torques=0.5 * np.einsum("nrd,nd->nr", pseudo, problem.wrench))


class _Mutating(distributors.Distributor):
    """min-norm, which then moves the caller's w by one ulp: every check passes but the one that guards the inputs."""

    capabilities = distributors.get("min-norm").capabilities

    def distribute(self, gamma, wrench, lower=None, upper=None, *, cones=None):
        result = distributors.get("min-norm").distribute(gamma, wrench, lower, upper)
        if isinstance(wrench, np.ndarray) and wrench.flags.writeable:
            wrench[...] = np.nextafter(wrench, np.inf)
        return result

    def _solve(self, problem):  # never called: distribute is its own
        raise NotImplementedError


def test_the_suite_catches_a_method_that_does_not_balance_what_it_claims():
    with pytest.raises(ContractError, match=r"(?s)check_equilibrium: .*relative equilibrium residual 0\.3"):
        check_distributor(_Unbalanced())


def test_the_suite_catches_a_method_that_writes_into_its_inputs():
    with pytest.raises(ContractError, match=r"(?s)check_inputs_untouched_and_determinism: .*wrote into wrench") as caught:
        check_distributor(_Mutating())
    assert "check_equilibrium" not in str(caught.value) and "check_limits" not in str(caught.value)


def test_expected_failures_are_data_and_a_stale_one_is_reported():
    expected = {
        "check_inputs_untouched_and_determinism": "nudges w on purpose",
        "check_broadcasting": "the nudge reaches the broadcast view of w",
    }
    ran = check_distributor(_Mutating(), expected_failures=expected)
    assert "check_inputs_untouched_and_determinism" in ran and "check_limits" in ran
    with pytest.raises(ContractError, match="passed, but is declared to fail"):
        check_distributor("mu", expected_failures={"check_equilibrium": "not really"})
    with pytest.raises(ValueError, match="unknown checks"):
        check_distributor("mu", expected_failures={"check_nothing": "?"})
