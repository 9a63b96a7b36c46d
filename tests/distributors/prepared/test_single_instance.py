"""The single-instance path (distributors.prepared.call): ``prepare(r, d, lower, upper)`` gives the answers and statuses of
``distribute``, takes its fast path where it can certify an OK answer, and hands everything else to ``distribute``."""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors import InvalidProblemError, Status
from distributors.kernels import instance as kernels
from distributors.prepared.call import FAST, GENERAL
from tests.conftest import fits, no_limits, well_conditioned

NAMES = distributors.names()


def _peak_and_norm(gamma: np.ndarray, wrench: np.ndarray) -> tuple[float, float]:
    """The least peak any τ can have (min-max, an independent LP) and the peak of the minimum-norm τ."""
    from scipy.optimize import linprog

    n_actuators = gamma.shape[0]
    cost = np.r_[np.zeros(n_actuators), 1.0]
    eye = np.eye(n_actuators)
    rows = np.block([[eye, -np.ones((n_actuators, 1))], [-eye, -np.ones((n_actuators, 1))]])
    equality = np.hstack([gamma.T, np.zeros((gamma.shape[1], 1))])
    bounds = [(None, None)] * n_actuators + [(0, None)]
    lp = linprog(cost, A_ub=rows, b_ub=np.zeros(2 * n_actuators), A_eq=equality, b_eq=wrench, bounds=bounds)
    return float(lp.x[-1]), float(np.abs(np.linalg.pinv(gamma.T) @ wrench).max())


def _active_limit(gamma: np.ndarray, wrench: np.ndarray) -> float:
    """A symmetric limit between the least possible peak and the min-norm peak: feasible, and active for the QP."""
    least, norm_peak = _peak_and_norm(gamma, wrench)
    return 0.5 * (least + norm_peak)


def assert_same(answer, reference, capabilities) -> None:
    """The prepared answer against distribute's for the same instance."""
    assert answer.status == Status(int(reference.status)), (answer.messages, str(reference.messages))
    if answer.answered_by == FAST and answer.status == Status.INFEASIBLE:  # proven by the fast path's own solver
        assert answer.messages.startswith("limits cannot balance the wrench (a Farkas certificate; solver status: ")
    else:
        assert answer.messages == str(reference.messages[()])
    if answer.status not in (Status.OK, Status.UNBALANCED):  # UNBALANCED keeps its τ (eq. 15 as printed)
        assert np.isnan(answer.torques).all()
        return
    scale = max(1.0, float(np.abs(reference.torques).max()))
    if capabilities.unique_solution:
        np.testing.assert_allclose(answer.torques, reference.torques, rtol=0, atol=1e-8 * scale)
    assert answer.relative_residual <= capabilities.equilibrium_rtol or not capabilities.balances_wrench
    assert answer.limit_violation == pytest.approx(float(reference.limit_violation), abs=1e-8 * scale)
    for key in ("peak", "objective"):
        if key in reference.info:
            assert answer.info[key] == pytest.approx(float(reference.info[key]), rel=1e-9)


def _cases(rng, shape, count):
    gammas, wrenches = well_conditioned(rng, count, *shape)
    return list(zip(gammas, wrenches))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("shape", [(4, 2), (6, 3)])
def test_prepared_call_matches_distribute_without_and_with_active_limits(name, shape, rng):
    if not fits(name, shape):
        pytest.skip(f"{name} does not handle r − d = {shape[0] - shape[1]}")
    method = distributors.get(name)
    capabilities = method.capabilities
    count = 6 if capabilities.cost != "slow" else 2
    for gamma, wrench in _cases(rng, shape, count):
        limits = no_limits(name)
        free = method.prepare(*shape, **limits)
        assert_same(free(gamma, wrench), method.distribute(gamma, wrench, **limits), capabilities)
        limit = _active_limit(gamma, wrench)
        bounded = method.prepare(*shape, -limit, limit)
        assert_same(bounded(gamma, wrench), method.distribute(gamma, wrench, -limit, limit), capabilities)


@pytest.mark.parametrize(
    "name, shape",
    [
        ("mu", (4, 2)),
        ("mu2", (3, 2)),
        ("r", (4, 2)),
        ("switch-mu", (4, 2)),
        ("master-slave", (4, 2)),
        ("min-norm", (5, 2)),
        ("qp", (4, 2)),
        ("qp-daqp", (4, 2)),
        ("qp-daqp", (9, 6)),
        ("qp-quadprog", (12, 6)),
        ("min-max", (4, 2)),
        ("min-max", (9, 6)),
    ],
)
def test_the_fast_path_answers_regular_instances_and_hands_the_rest_to_distribute(name, shape, rng):
    method = distributors.get(name)
    (gamma, wrench), *_ = _cases(rng, shape, 1)
    limit = _active_limit(gamma, wrench)
    call = method.prepare(*shape, -limit, limit)
    assert call.has_fast_path
    assert call(gamma, wrench).answered_by == FAST

    broken = gamma.copy()
    broken[0, 0] = np.nan
    answer = call(broken, wrench)
    assert (answer.answered_by, answer.status) == (GENERAL, Status.INVALID)
    assert_same(answer, method.distribute(broken, wrench, -limit, limit), method.capabilities)

    parallel = np.outer(np.arange(1.0, shape[0] + 1.0), np.ones(shape[1]))  # rank 1
    answer = call(parallel, wrench)
    assert answer.answered_by == GENERAL
    assert_same(answer, method.distribute(parallel, wrench, -limit, limit), method.capabilities)

    tight = method.prepare(*shape, -0.5 * _peak_and_norm(gamma, wrench)[0], 0.5 * _peak_and_norm(gamma, wrench)[0])
    answer = tight(gamma, wrench)
    reference = method.distribute(gamma, wrench, *(np.array([-1.0, 1.0]) * 0.5 * _peak_and_norm(gamma, wrench)[0]))
    assert_same(answer, reference, method.capabilities)
    if method.capabilities.honours_limits:  # the warm daqp model's infeasible verdict is proven on the fast path
        proves = getattr(method, "prepared_backend", None) == "daqp"
        assert (answer.answered_by, answer.status) == (FAST if proves else GENERAL, Status.INFEASIBLE)


@pytest.mark.parametrize("name, path", [("mu", FAST), ("qp-daqp", GENERAL), ("qp-quadprog", GENERAL), ("min-max", GENERAL)])
def test_a_gamma_near_rank_deficiency_is_left_to_distribute(name, path):
    """σ_min/σ_max = 1e-9: far above the rank threshold (r·eps), below what the solvers' certificate proves (≈1e-5).
    The closed forms' kernels make the rank test of distribute itself, so they answer it."""
    rotation = np.linalg.qr(np.random.default_rng(3).normal(size=(4, 4)))[0]
    gamma = rotation[:, :2] @ np.diag([1.0, 1e-9])
    wrench = gamma.T @ np.array([0.3, -0.2, 0.1, 0.4])  # balanced by a τ of unit size
    method = distributors.get(name)
    call = method.prepare(4, 2, -10.0, 10.0)
    answer = call(gamma, wrench)
    assert answer.answered_by == path
    assert_same(answer, method.distribute(gamma, wrench, -10.0, 10.0), method.capabilities)


@pytest.mark.parametrize("name", ["mu", "qp-daqp", "qp-quadprog", "min-max"])
def test_each_call_returns_its_own_arrays(name, rng):
    (first_gamma, first_wrench), (second_gamma, second_wrench) = _cases(rng, (4, 2), 2)
    call = distributors.get(name).prepare(4, 2, -50.0, 50.0)
    first = call(first_gamma, first_wrench)
    kept = first.torques.copy()
    call(second_gamma, second_wrench)
    np.testing.assert_array_equal(first.torques, kept)


@pytest.mark.parametrize("name", ["mu", "min-max", "qp-daqp"])
def test_inputs_of_any_layout_and_type_give_the_answer_of_a_native_array(name, rng):
    """Lists, integers, float32, big-endian float64 and strided views are taken as the float64 array they hold: the
    same answer as for a native contiguous array (only that one skips the conversion)."""
    ((gamma, wrench),) = _cases(rng, (4, 2), 1)
    call = distributors.get(name).prepare(4, 2, -50.0, 50.0)
    native = call(gamma, wrench)
    wide = np.zeros((4, 4))
    wide[:, ::2] = gamma  # every other column: a view that is not contiguous
    for other_gamma, other_wrench in (
        (gamma.tolist(), wrench.tolist()),
        (gamma.astype(">f8"), wrench.astype(">f8")),
        (wide[:, ::2], np.repeat(wrench, 2)[::2]),
    ):
        answer = call(other_gamma, other_wrench)
        np.testing.assert_array_equal(answer.torques, native.torques)
        assert answer.status == native.status and answer.residual == native.residual
    integers = call(np.round(gamma * 8), np.round(wrench * 8).astype(np.int64))
    np.testing.assert_array_equal(integers.torques, call(np.round(gamma * 8), np.round(wrench * 8)).torques)
    single = call(gamma.astype(np.float32), wrench.astype(np.float32))
    np.testing.assert_array_equal(
        single.torques, call(gamma.astype(np.float32).astype(np.float64), wrench.astype(np.float32).astype(np.float64)).torques
    )


@pytest.mark.parametrize("name, shape", [("qp-daqp", (4, 2)), ("qp-daqp", (9, 6)), ("min-max", (9, 6)), ("qp-quadprog", (4, 2))])
def test_warm_started_calls_along_a_path_agree_with_cold_distribute(name, shape, rng):
    """Consecutive calls on a smoothly changing Γ(s) (daqp and HiGHS start from the last call's active set or basis)."""
    (start, wrench), (end, _) = _cases(rng, shape, 2)
    path = [start + 0.02 * s * (end - start) for s in np.linspace(0.0, 1.0, 40)]
    least, norm_peak = np.array([_peak_and_norm(gamma, wrench) for gamma in path]).T
    assert least.max() < norm_peak.min()  # one limit in between is feasible and active all along the path
    limit = 0.5 * (least.max() + norm_peak.min())
    method = distributors.get(name)
    call = method.prepare(*shape, -limit, limit)
    answered = []
    for gamma in path:
        answer = call(gamma, wrench)
        answered.append(answer.answered_by)
        assert_same(answer, method.distribute(gamma, wrench, -limit, limit), method.capabilities)
    assert answered.count(FAST) >= 30  # the path stays regular: the fast path answers nearly all of it


def test_the_kkt_check_with_the_backends_multipliers_refutes_a_feasible_point_that_is_not_optimal(rng):
    """At the QP's optimum (independent solve: daqp on the same data) the check passes; moved along the null space of
    Γᵀ (still balanced, still within the limits), the same multipliers no longer prove stationarity."""
    import daqp

    (gamma, wrench), *_ = _cases(rng, (6, 2), 1)
    limit = _active_limit(gamma, wrench)
    n_actuators = 6
    sense = np.r_[np.zeros(n_actuators), np.full(2, 5)].astype(np.intc)
    high, low = np.r_[np.full(n_actuators, limit), wrench], np.r_[np.full(n_actuators, -limit), wrench]
    x, _, flag, info = daqp.solve(np.eye(n_actuators), np.zeros(n_actuators), np.ascontiguousarray(gamma.T), high, low, sense)
    assert flag > 0
    lower, upper = np.full(n_actuators, -limit), np.full(n_actuators, limit)
    none = np.zeros(0, dtype=np.int64)
    weights = np.ones(n_actuators)

    def passes(point):
        return kernels.qp_multipliers_pass(
            gamma, lower, upper, point, info["lam"], kernels.DAQP_MULTIPLIERS, none, none, 1.0, 1.0, weights, 1e-6
        )

    assert passes(x)
    free = np.abs(x) < limit - 1e-6
    fixed = np.vstack((gamma.T, np.eye(n_actuators)[~free]))  # moves that keep Γᵀτ and the active limits
    assert np.linalg.matrix_rank(fixed) < n_actuators
    null = np.linalg.svd(fixed)[2][-1]
    step = 0.5 * (limit - np.abs(x[free])).min() / np.abs(null).max()
    moved = x + step * null
    assert np.abs(gamma.T @ moved - wrench).max() < 1e-12 and np.abs(moved).max() <= limit
    assert not passes(moved)


def test_the_rank_certificate_against_the_singular_values(rng):
    """Certified ⇒ σ_min/σ_max ≥ 1e-5/√d (an independent SVD); random Γ with a planted condition number either way."""
    work = np.empty((3, 3))
    for exponent in np.linspace(0, 8, 33):
        u = np.linalg.qr(rng.normal(size=(7, 3)))[0]
        v = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        gamma = u @ np.diag([1.0, 0.5, 10.0**-exponent]) @ v.T * 2.0 ** rng.integers(-40, 40)
        scale, _ = kernels.unit_scale_certified(gamma, np.ones(3), 7 * np.finfo(float).eps, work)
        sigma = np.linalg.svd(gamma, compute_uv=False)
        if scale:
            assert sigma[-1] / sigma[0] >= 1e-5 / np.sqrt(3)
        if sigma[-1] / sigma[0] > 1e-3:
            assert scale, "a well-conditioned Γ must be certified"


def test_a_time_limit_the_fast_path_exceeds_goes_to_distribute():
    method = distributors.get("qp-daqp", time_limit=1e-12)
    gamma, wrench = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.array([1.0, 2.0])
    answer = method.prepare(3, 2, -5.0, 5.0)(gamma, wrench)
    assert answer.answered_by == GENERAL
    assert answer.status == Status.FAILED and "timeout" in answer.messages


def test_bad_preparations_and_calls_raise_naming_the_value():
    method = distributors.get("qp-daqp")
    with pytest.raises(InvalidProblemError, match="r >= d"):
        method.prepare(2, 3)
    with pytest.raises(InvalidProblemError, match="n_actuators.*2.5"):
        method.prepare(2.5, 2)
    with pytest.raises(InvalidProblemError, match="task_dim.*True"):
        method.prepare(3, True)
    with pytest.raises(InvalidProblemError, match="lower"):
        method.prepare(3, 2, lower=[0.0, 2.0, 0.0], upper=[1.0, 1.0, 1.0])
    with pytest.raises(InvalidProblemError):
        method.prepare(3, 2, lower=[0.0, 0.0])
    if "cable-barycentre" in NAMES:
        with pytest.raises(InvalidProblemError, match="r − d"):
            distributors.get("cable-barycentre").prepare(6, 2, 0.0, 1.0)
    call = method.prepare(3, 2, -1.0, 1.0)
    with pytest.raises(InvalidProblemError, match=r"\(3, 2\).*got gamma \(2, 3\)"):
        call(np.ones((2, 3)), np.ones(2))
    with pytest.raises(InvalidProblemError, match="wrench"):
        call(np.ones((3, 2)), np.ones(3))
    with pytest.raises(InvalidProblemError, match="complex"):
        call(np.ones((3, 2)) * 1j, np.ones(2))
    answer = call([[1, 0], [0, 1], [1, 1]], [0.5, 0.5])  # lists and integers are converted
    assert answer.ok and answer.answered_by == FAST


def test_nan_limits_make_every_call_invalid_through_distribute():
    call = distributors.get("mu").prepare(3, 2, lower=[np.nan, -1.0, -1.0], upper=1.0)
    assert not call.has_fast_path
    answer = call(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.array([0.1, 0.2]))
    assert answer.status == Status.INVALID and answer.answered_by == GENERAL


def test_a_wrong_backend_answer_is_never_returned_by_the_fast_path(monkeypatch):
    """A daqp that returns its optimum moved off equilibrium: the fast path's checks reject it, distribute decides."""
    import daqp

    real = daqp.Model

    class Perturbed:
        def __init__(self):
            self.model = real()

        def setup(self, *args):
            return self.model.setup(*args)

        def update(self, **data):
            return self.model.update(**data)

        def solve(self):
            x, value, flag, info = self.model.solve()
            return x + 1e-3, value, flag, info

    monkeypatch.setattr(daqp, "Model", Perturbed)
    gamma, wrench = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.array([1.0, 2.0])
    method = distributors.get("qp-daqp")
    answer = method.prepare(3, 2, -5.0, 5.0)(gamma, wrench)
    assert answer.answered_by == GENERAL and answer.ok
    assert_same(answer, method.distribute(gamma, wrench, -5.0, 5.0), method.capabilities)


@pytest.mark.parametrize("name", ["qp-daqp", "min-max"])
def test_a_time_limit_the_warm_batch_stage_exceeds_leaves_the_block_to_the_next_stage(name):
    """A batch's warm daqp stage keeps the time limit by the block: with a limit no solve meets, it settles nothing
    (no instance has its solver status) and the next stage decides, as distribute does with the limit."""
    from distributors.methods.baselines.min_max import WARM_LP_STATUS
    from distributors.methods.baselines.qp_prepared import WARM_STATUS

    rng = np.random.default_rng(5)
    gamma, wrench = rng.normal(size=(30, 9, 6)), rng.normal(size=(30, 6))
    warm = {"qp-daqp": WARM_STATUS, "min-max": WARM_LP_STATUS}[name]
    settled = distributors.get(name).distribute(gamma, wrench, -50.0, 50.0)
    assert settled.ok.all() and (np.asarray(settled.solver.solver_status) == warm).all()
    strict = distributors.get(name, time_limit=1e-12).distribute(gamma, wrench, -50.0, 50.0)
    assert not (np.asarray(strict.solver.solver_status) == warm).any()
