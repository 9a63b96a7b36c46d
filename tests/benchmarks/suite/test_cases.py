"""The built-in suite holds the cases the issue asks for, and the limits variants do what they claim."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import linprog

import distributors
from benchmarks.mechanisms import DualArm2R
from benchmarks.run.skips import skip_reason
from benchmarks.suite import cases


def test_the_built_in_suite():
    names = cases.case_names()
    for required in (
        "paper-horizontal",
        "paper-vertical",
        "paper-horizontal-limits",
        "paper-vertical-limits",
        "paper-workspace",
        "paper-workspace-ring",
        "platform-3rrr-path",
        "cable-robot-grid",
    ):
        assert required in names
    for name in names:
        case = cases.get_case(name)
        assert case.name == name and cases.describe_case(name)


@pytest.mark.parametrize(
    "name, start, end",
    [
        ("paper-horizontal", (-0.5, 0.1), (0.5, 0.1)),
        ("paper-vertical", (0.5, -0.5), (0.5, 1.5)),
    ],
)
def test_paper_paths(name, start, end):
    case = cases.get_case(name)
    assert case.count >= 1001 and case.layout == "path"
    np.testing.assert_allclose(case.points[0], start)
    np.testing.assert_allclose(case.points[-1], end)
    assert case.parameter[0] == 0.0 and case.parameter[-1] == 1.0
    assert np.allclose(np.diff(case.parameter), 1 / (case.count - 1))
    # the load −i − 2j of the paper, as the wrench the actuators supply
    np.testing.assert_array_equal(case.loads, [[1.0, 2.0]])


def test_workspace_grid_covers_everything_both_arms_reach():
    case = cases.get_case("paper-workspace")
    x, y = case.grid_axes
    assert x.size >= 200 and y.size >= 200 and case.count == x.size * y.size
    mechanism = DualArm2R.paper()
    # a finer, independent search: points both arms reach, from the arms' annuli
    xs, ys = np.meshgrid(np.linspace(-4, 5, 901), np.linspace(-5, 4, 901))
    reach = np.ones(xs.shape, dtype=bool)
    for chain in mechanism.chains:
        distance = np.hypot(xs - chain.base[0], ys - chain.base[1])
        first, second = chain.link_lengths
        reach &= (distance <= first + second) & (distance >= abs(first - second))
    assert xs[reach].min() >= x[0] and xs[reach].max() <= x[-1]
    assert ys[reach].min() >= y[0] and ys[reach].max() <= y[-1]
    ring = cases.get_case("paper-workspace-ring")
    assert ring.loads.shape[0] >= 8
    np.testing.assert_allclose(np.linalg.norm(ring.loads, axis=1), 1.0)
    angles = np.sort(np.mod(np.degrees(np.arctan2(ring.loads[:, 1], ring.loads[:, 0])), 360))
    np.testing.assert_allclose(np.diff(angles), 360 / ring.loads.shape[0])


def _feasible(gamma, wrench, torque_max):
    """Is there τ with Γᵀτ = w and |τᵢ| ≤ τ_max? (an LP feasibility problem, solved from scratch)."""
    result = linprog(
        np.zeros(gamma.shape[0]), A_eq=gamma.T, b_eq=wrench, bounds=[(-torque_max, torque_max)] * gamma.shape[0], method="highs"
    )
    return result.status == 0


@pytest.mark.parametrize("name", ["paper-horizontal-limits", "paper-vertical-limits"])
def test_limits_are_active_somewhere_and_infeasible_elsewhere(name):
    case = cases.get_case(name)
    torque_max = float(case.upper[0])
    np.testing.assert_array_equal(case.lower, -case.upper)
    kinematics = case.mechanism.gamma(case.points[::5], ordered=False if "vertical" in name else True)
    wrench = case.loads[0]
    active = infeasible = 0
    for gamma in kinematics.gamma[kinematics.valid]:
        min_norm = np.linalg.lstsq(gamma.T, wrench, rcond=None)[0]
        if not _feasible(gamma, wrench, torque_max):
            infeasible += 1
        elif np.abs(min_norm).max() > torque_max:
            active += 1
    assert active > 0 and infeasible > 0


def test_case_validation_names_the_problem():
    base = cases.get_case("paper-horizontal")
    with pytest.raises(ValueError, match="loads must have shape"):
        cases.Case(
            name="x",
            description="",
            mechanism=base.mechanism,
            points=base.points,
            layout="path",
            loads=np.ones((1, 3)),
            load_labels=("a",),
        )
    with pytest.raises(ValueError, match="exceed upper"):
        cases.Case(
            name="x",
            description="",
            mechanism=base.mechanism,
            points=base.points,
            layout="path",
            loads=np.ones((1, 2)),
            load_labels=("a",),
            lower=np.ones(4),
            upper=np.zeros(4),
        )
    with pytest.raises(cases.UnknownCaseError, match="paper-horizontal"):
        cases.get_case("no-such-case")


def test_user_registered_case():
    cases.register_case(
        "tiny-user-case", lambda: dataclasses.replace(cases.paper_horizontal(11), name="tiny-user-case"), "eleven points"
    )
    try:
        assert cases.get_case("tiny-user-case").count == 11
        with pytest.raises(ValueError, match="already registered"):
            cases.register_case("tiny-user-case", cases.paper_horizontal, "again")
    finally:
        cases.unregister_case("tiny-user-case")
    assert "tiny-user-case" not in cases.case_names()


def test_what_each_case_skips_and_why():
    names = distributors.names()
    capabilities = {name: distributors.capabilities(name) for name in names}
    slow = {name for name in names if capabilities[name].cost == "slow"}
    ordered = {name for name in names if capabilities[name].needs_ordered_batch}
    bounded_only = {name for name in names if capabilities[name].needs_bounds}
    generic_qp = {"qp-osqp", "qp-clarabel", "qp-cvxpy"}
    cone_methods = {name for name in names if capabilities[name].honours_cones}
    remedies = {name for name in names if capabilities[name].needs_transitions}
    assert remedies == {"socp-normal-ramp", "socp-weight-ramp", "socp-smooth"}
    assert cone_methods == {"socp", "socp-cvxpy", "min-max-socp", "qp-cones", "min-max-cones"} | remedies
    assert slow == generic_qp | {"socp-cvxpy", "qp-cones", "min-max-cones"}  # the generic per-instance paths, 0.2–5 ms each
    assert ordered == {"smooth-qp", "socp-smooth"}
    assert bounded_only == {n for n in names if n.startswith("cable-")} | {"analytic-centre", "p-norm"}
    for name in cases.case_names():
        case = cases.get_case(name)
        reasons = {distributor: skip_reason(case, distributor, names) for distributor in names}
        skipped = {distributor for distributor, reason in reasons.items() if reason is not None}
        mechanism = case.mechanism
        expected = set(case.skip)
        if case.layout == "grid":
            expected |= ordered
        if case.schedule is None:
            expected |= remedies  # contacts that do not change: the remedies would be socp
        if case.count * len(case.loads) > 20_000:
            expected |= slow
        if not (
            case.lower is not None and case.upper is not None and np.isfinite(case.lower).all() and np.isfinite(case.upper).all()
        ):
            expected |= bounded_only
        if not any(getattr(chain, "contact", None) in ("point", "soft") for chain in getattr(mechanism, "chains", ())):
            expected |= cone_methods  # no point contacts: no cones to keep to
        redundancy = mechanism.n_actuators - mechanism.task_dim
        expected |= {n for n in names if capabilities[n].max_redundancy is not None and redundancy > capabilities[n].max_redundancy}
        assert skipped == expected, name
        if case.layout == "grid":
            assert "ordered" in reasons["smooth-qp"]
        for distributor in expected & generic_qp - set(case.skip):
            assert f"{case.count * len(case.loads):,} instances" in reasons[distributor]
            assert "the same QP runs here through qp, qp-quadprog, qp-daqp and qp-batched" in reasons[distributor]
        for distributor in expected & bounded_only - slow:
            assert "limits" in reasons[distributor] or "r − d" in reasons[distributor]
