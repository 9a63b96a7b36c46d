"""The transition remedies and the cones' per-instance normal-force bounds, on a point mass held by four feet.

Each foot k pushes with f_k = τ_k (three torques per foot, A_k = [0 … I … 0]), and Γᵀτ = Σ f_k = w (d = 3): the
minimum-norm answer shares the weight equally among the feet in contact. Every expected force below is derived by
hand from the stationarity conditions of the problem it names (in the test's docstring), not from the code.
"""

from __future__ import annotations

import numpy as np
import pytest

import distributors
from distributors.core.errors import InvalidProblemError
from distributors.geometry.cones import FrictionCones, cone_violations, force_parts

WEIGHT = 12.0
WRENCH = np.array([0.0, 0.0, WEIGHT])


def stance(feet: tuple[bool, ...], activation=None, min_normal=0.0, max_normal=None):
    """Γ (12, 3) and the cones of four feet (a lifted foot: zero rows, zero map, f_min = f_max = 0)."""
    gamma = np.zeros((12, 3))
    maps = np.zeros((4, 3, 12))
    for k, down in enumerate(feet):
        if down:
            gamma[3 * k : 3 * k + 3] = np.eye(3)
            maps[k, :, 3 * k : 3 * k + 3] = np.eye(3)
    least = np.where(feet, min_normal, 0.0)
    most = None if max_normal is None else np.where(feet, max_normal, 0.0)
    if max_normal is None and not all(feet):
        most = np.where(feet, np.inf, 0.0)
    cones = FrictionCones(maps, np.tile([0.0, 0.0, 1.0], (4, 1)), 0.5, least, max_normal=most, activation=activation)
    return gamma, cones


def normals(name: str, gamma, cones, **options):
    result = distributors.get(name, **options).distribute(gamma[None], WRENCH[None], cones=cones)
    assert distributors.Status(int(result.status[0])) == distributors.Status.OK, result.messages[0]
    normal, _ = force_parts(cones, result.torques)
    assert cone_violations(cones, result.torques)[0] <= 1e-7
    np.testing.assert_allclose(gamma.T @ result.torques[0], WRENCH, atol=1e-7)
    return normal[0]


@pytest.mark.parametrize("name", ["socp", "qp-cones", "min-max-cones", "socp-normal-ramp", "socp-weight-ramp"])
def test_a_lifted_foot_carries_nothing(name):
    """Three feet down and one lifted: the lifted foot's force is zero whatever the method, the three carry the weight."""
    gamma, cones = stance((True, True, False, True), min_normal=0.1)
    normal = normals(name, gamma, cones)
    assert normal[2] == pytest.approx(0.0, abs=1e-9)
    assert normal.sum() == pytest.approx(WEIGHT, rel=1e-7)


def test_the_largest_normal_force_is_a_constraint():
    """f_max = 2 on foot 1 (min-norm would give it 3): socp gives it 2 and the rest 10/3 each; a τ above the bound is
    a cone violation of its excess."""
    gamma, cones = stance((True,) * 4, max_normal=np.array([2.0, np.inf, np.inf, np.inf]))
    np.testing.assert_allclose(normals("socp", gamma, cones), [2.0, 10 / 3, 10 / 3, 10 / 3], rtol=1e-6)
    np.testing.assert_allclose(normals("qp-cones", gamma, cones), [2.0, 10 / 3, 10 / 3, 10 / 3], rtol=1e-6)
    equal = np.tile([0.0, 0.0, 3.0], 4)[None]
    assert cone_violations(cones, equal)[0] == pytest.approx(1.0)


@pytest.mark.parametrize(("activation", "expected_new"), [(0.0, 0.0), (0.1, 1.2), (0.5, 3.0), (1.0, 3.0)])
def test_normal_ramp_bounds_the_new_contact(activation, expected_new):
    """socp-normal-ramp with F = 12: the new foot's f_n ≤ a F. Unbounded, min-norm gives every foot 3; below 3 the bound
    is active and the other three share the rest equally."""
    gamma, cones = stance((True,) * 4, activation=np.array([1.0, 1.0, 1.0, activation]))
    normal = normals("socp-normal-ramp", gamma, cones, force=WEIGHT)
    assert normal[3] == pytest.approx(expected_new, abs=1e-6)
    np.testing.assert_allclose(normal[:3], (WEIGHT - expected_new) / 3, rtol=1e-6)


@pytest.mark.parametrize("activation", [0.0, 0.25, 0.5, 0.9])
def test_normal_ramp_reaches_the_equal_share_by_default(activation):
    """Default F = ‖w‖ / 4 = 3 (four feet can carry): below a = 1 the new foot's bound 3a binds (min-norm's share is 3),
    so it carries 3a and the others (12 − 3a)/3."""
    gamma, cones = stance((True,) * 4, activation=np.array([1.0, 1.0, 1.0, activation]))
    normal = normals("socp-normal-ramp", gamma, cones)
    np.testing.assert_allclose(normal, [(12 - 3 * activation) / 3] * 3 + [3 * activation], rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("activation", [0.0, 0.3, 0.9, 1.0])
def test_weight_ramp_matches_its_stationarity(activation):
    """min ½Σ‖f_k‖² + ½ρ‖f_4‖², ρ = c(1 − a)/a (‖A_4‖₂ = 1), Σ f = w: f_k = ν for the three, f_4 = ν / (1 + ρ), so
    ν = W / (3 + 1 / (1 + ρ)); with c = 1, f_4 = a ν. At a = 0, f_4 = 0 and ν = W/3."""
    gamma, cones = stance((True,) * 4, activation=np.array([1.0, 1.0, 1.0, activation]))
    share = activation  # 1 / (1 + ρ) with c = 1
    nu = WEIGHT / (3 + share)
    np.testing.assert_allclose(normals("socp-weight-ramp", gamma, cones), [nu, nu, nu, share * nu], rtol=1e-6, atol=1e-8)


def test_smooth_socp_follows_its_stationarity_across_a_touch_down():
    """Step 1: three feet (4 lifted), f = W/3 each. Step 2: four feet, min ½‖f‖² + ½λ‖f − f₁‖²: (1 + λ) f_k − λ f₁,k = ν
    and Σ f = W give ν = W/4, so f_k = (W/4 + λ f₁,k)/(1 + λ)."""
    smoothing = 3.0
    lifted, down = stance((True, True, True, False)), stance((True,) * 4)
    gamma = np.stack([lifted[0], down[0]])
    cones = FrictionCones(
        np.concatenate([lifted[1].force_maps, down[1].force_maps]), np.tile([0.0, 0.0, 1.0], (2, 4, 1)), 0.5,
        np.zeros((2, 4)), max_normal=np.array([[np.inf] * 3 + [0.0], [np.inf] * 4]),
    )  # fmt: skip
    result = distributors.get("socp-smooth", smoothing=smoothing).distribute(gamma, np.tile(WRENCH, (2, 1)), cones=cones)
    assert (result.status == distributors.Status.OK).all()
    normal, _ = force_parts(cones, result.torques)
    np.testing.assert_allclose(normal[0], [4.0, 4.0, 4.0, 0.0], atol=1e-6)
    old, new = (3.0 + smoothing * 4.0) / (1 + smoothing), 3.0 / (1 + smoothing)
    np.testing.assert_allclose(normal[1], [old, old, old, new], rtol=1e-6)


@pytest.mark.parametrize(
    ("name", "feet", "activation", "most", "expected"),
    [("socp", (True,) * 4, None, [2.0, np.inf, np.inf, np.inf], [2.0, 10 / 3, 10 / 3, 10 / 3]),
     ("qp-cones", (True,) * 4, None, [2.0, np.inf, np.inf, np.inf], [2.0, 10 / 3, 10 / 3, 10 / 3]),
     ("socp", (True, True, False, True), None, None, [4.0, 4.0, 0.0, 4.0]),
     ("qp-cones", (True, True, False, True), None, None, [4.0, 4.0, 0.0, 4.0]),
     ("min-max-cones", (True, True, False, True), None, None, None),
     ("socp-normal-ramp", (True,) * 4, [1.0, 1.0, 1.0, 0.5], None, [3.5, 3.5, 3.5, 1.5]),
     ("socp-weight-ramp", (True,) * 4, [1.0, 1.0, 1.0, 0.3], None, [12 / 3.3] * 3 + [0.3 * 12 / 3.3]),
     ("socp-weight-ramp", (True,) * 4, [1.0, 1.0, 1.0, 0.0], None, [4.0, 4.0, 4.0, 0.0])],
)  # fmt: skip
def test_prepared_calls_take_each_instances_normal_bounds_on_their_fast_path(name, feet, activation, most, expected):
    """The prepared call of one instance with its own f_min and f_max (a bound that binds, a lifted foot, a ramp at
    a = 0.5) answers on its fast path, with the forces derived above (f_max = 2: 2 and 10/3; three feet: 4 each; the
    normal ramp's default F = 3: 3a and (12 − 3a)/3; the weight ramp's ν = W/(3 + a), a ν; at a = 0 nothing);
    min-max-cones' τ is not unique, its lifted foot carries nothing."""
    gamma, cones = stance(feet, activation=None if activation is None else np.array(activation), max_normal=most)
    call = distributors.get(name).prepare(12, 3)
    answer = call(gamma, WRENCH, cones)
    assert answer.answered_by == distributors.prepared.call.FAST and answer.ok, answer.messages
    normal, _ = force_parts(cones, answer.torques[None])
    if expected is not None:
        np.testing.assert_allclose(normal[0], expected, rtol=1e-6, atol=1e-8)
    assert normal[0][~np.array(feet)] == pytest.approx(0.0, abs=1e-9)
    assert normal[0].sum() == pytest.approx(WEIGHT, rel=1e-7)


def test_the_prepared_weight_ramp_answers_as_distribute():
    """Along a touch-down (a = 0 → 1), one prepared weight-ramp call gives distribute's answer at every step, on its
    fast path (its P and q change with the activation)."""
    call = distributors.get("socp-weight-ramp").prepare(12, 3)
    for activation in (0.0, 0.05, 0.2, 0.6, 0.95, 1.0):
        gamma, cones = stance((True,) * 4, activation=np.array([1.0, 1.0, 1.0, activation]))
        answer = call(gamma, WRENCH, cones)
        expected = distributors.get("socp-weight-ramp").distribute(gamma[None], WRENCH[None], cones=cones)
        assert answer.answered_by == distributors.prepared.call.FAST
        np.testing.assert_allclose(answer.torques, expected.torques[0], atol=1e-7)


def test_bad_normal_bounds_and_activations_are_named():
    maps, up = np.zeros((2, 3, 6)), np.tile([0.0, 0.0, 1.0], (2, 1))
    with pytest.raises(InvalidProblemError, match="max_normal"):
        FrictionCones(maps, up, 0.5, [1.0, 1.0], max_normal=[0.5, 2.0])
    with pytest.raises(InvalidProblemError, match="activation"):
        FrictionCones(maps, up, 0.5, activation=[1.5, 0.0])
    with pytest.raises(InvalidProblemError, match="min_normal"):
        FrictionCones(maps[None].repeat(3, 0), up[None].repeat(3, 0), 0.5, np.zeros((2, 2)))
