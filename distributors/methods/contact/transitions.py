"""The field's remedies for contacts that are made or broken, on the exact friction cones of :mod:`socp`.

When a contact is made, the minimum-norm answer moves part of the load onto it at once: the forces jump
(stack-of-tasks/tsid#88). Each remedy here is :class:`~distributors.methods.contact.socp.ConeSOCP`'s problem

    min ½ τᵀPτ + qᵀτ   subject to   Γᵀτ = w (eq. 7),   lower ≤ τ ≤ upper,   every contact in its exact cone,

with what it changes while a contact's activation a_k (:attr:`FrictionCones.activation`: 0 lifted or just touching,
1 made) is below 1:

- :class:`NormalForceRamp` (``socp-normal-ramp``): the contact's largest normal force ramped with its activation,
  f_n ≤ max(a_k F, f_min), so that it takes the load over the window. The
  ``MaxNormalForceTrajectoryManager`` of junhyeokahn/PnC ramps this bound over a window (about 1 s) at touch-down.
- :class:`ContactWeightRamp` (``socp-weight-ramp``): a weight on the new contact's force, P = I + Σ ρ_k A_kᵀA_k,
  q = Σ ρ_k A_kᵀb_k, ρ_k = c (1 − a_k) / (a_k ‖A_k‖₂²) (the force f_k = A_k τ + b_k), ramped down as it is made:
  the remedy of loco-3d/multicontact-locomotion-planning PR #48 for TSID's force regularisation.
- :class:`SmoothSOCP` (``socp-smooth``): a penalty on the change of τ between consecutive instances, P = (1 + λ) I,
  q = −λ τ_{k−1}: :class:`~distributors.methods.baselines.smooth_qp.SmoothQuadraticProgram`'s idea with the cones.

An instant switch (``socp`` itself, which ignores the activation) is the baseline. A lifted contact (its force map
zero, f_min = f_max = 0) carries nothing for every method alike.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from distributors.core.capabilities import Needs
from distributors.core.distributor import Capabilities, SolveOutput
from distributors.core.problem import Array, ForceProblem, rank_threshold
from distributors.geometry.cones import FrictionCones
from distributors.methods.contact.socp import ConeSOCP, conic_answer, each_at_unit_scale, socp_fast


def _remedy_capabilities(ordered: bool = False) -> Capabilities:
    """socp's promises, without its bound (a remedy's τ is not the least 2-norm), for cases whose contacts change."""
    base = ConeSOCP.capabilities
    guarantees = replace(base.guarantees, lower_bound_of=None)
    return replace(base, needs=Needs(needs_ordered_batch=ordered, needs_transitions=True), guarantees=guarantees,
                   family="transition")  # fmt: skip


class _NoConeFastPath:
    """A remedy's prepared calls with cones go through ``distribute``: socp's warm solver knows none of its changes."""

    def _instance_fast_cones(self, n_actuators: int, task_dim: int, limits, cones):
        return None


ACTIVATION_FLOOR = 1e-6
"""An activation below this counts as 0: the contact carries nothing. Above it the weight ramp's ρ_k‖A_k‖₂² stays
below 10⁶ c; beyond, P is too ill-conditioned for the interior-point solver, whose answer passes every check but is far
from the optimum (a contact made at a = 7e-16, the rounding of (s − s₁)/W at s = s₁, cost ½‖τ‖² ten times socp's)."""


def _activations(cones: FrictionCones) -> Array:
    """a_k (N, K): the cones' activations, 1 where they give none, 0 below :data:`ACTIVATION_FLOOR`."""
    count = cones.force_maps.shape[0]
    if cones.activation is None:
        return np.ones((count, cones.count))
    activation = np.broadcast_to(cones.activation, (count, cones.count))
    return np.where(activation < ACTIVATION_FLOOR, 0.0, activation)


def _with_normal_bounds(cones: FrictionCones, least: Array, most: Array) -> FrictionCones:
    """``cones`` (already checked) with the least and largest normal forces ``least`` and ``most`` (N, K)."""
    return FrictionCones.checked_already(
        cones.force_maps, cones.normals, cones.friction, least, cones.offsets, cones.torsion, most, cones.activation
    )


class NormalForceRamp(ConeSOCP):
    """Minimum-norm torques in the exact cones, a contact's normal force bounded by a_k F while it is made.

    Registered as ``socp-normal-ramp``. With every activation 1 it is ``socp``.

    Parameters
    ----------
    force : float, optional
        F (N, in the problem's units): what the bound reaches as the contact is fully made (it is lifted at a_k = 1).
        Default: the instance's equal share, ‖w‖₂ over the number of contacts whose force map is not zero, so that the
        bound binds over the whole window (a larger F lets the contact take its share early in it).
    rcond : float, optional
        Rank threshold of Γ.

    Notes
    -----
    The junhyeokahn/PnC controllers ramp the maximum normal force of a touching-down foot from 0 to its maximum over
    a window (``MaxNormalForceTrajectoryManager``). The bound never goes below the contact's least normal force f_min
    (a schedule ramps that one with the activation, :mod:`benchmarks.suite.schedules`: at a_k = 0, f = 0).
    """

    capabilities = _remedy_capabilities()

    def __init__(self, force: float | None = None, *, rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        if force is not None and not (np.isfinite(force) and force > 0):
            raise ValueError(f"force must be a number > 0 (N); got {force!r}")
        self.force = None if force is None else float(force)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        cones = problem.cones
        if cones is None or cones.activation is None:
            return super()._solve(problem)
        return super()._solve(replace(problem, cones=self.ramped(cones, problem.wrench)))

    def ramped(self, cones: FrictionCones, wrench: Array) -> FrictionCones:
        """``cones`` with f_n ≤ max(a_k F, f_min) while a contact is made (a_k < 1), F per instance of ``wrench``
        (N, d); the cones' own f_max, if any, still bounds it."""
        activation = _activations(cones)
        if self.force is None:  # the equal share of the load among the contacts that can carry some
            carrying = np.maximum((np.abs(cones.force_maps).max(axis=(2, 3)) > 0).sum(axis=1), 1)
            force = (np.linalg.norm(wrench, axis=1) / carrying)[:, None]
        else:
            force = np.full((len(activation), 1), self.force)
        least = np.broadcast_to(cones.min_normal, activation.shape)
        most = np.where(activation < 1, activation * force, np.inf)
        if cones.max_normal is not None:
            most = np.minimum(most, np.broadcast_to(cones.max_normal, activation.shape))
        return _with_normal_bounds(cones, least, np.maximum(most, least))

    def _instance_fast_cones(self, n_actuators: int, task_dim: int, limits, cones: FrictionCones):
        """One instance per call: its ramped bounds (:meth:`ramped`), then socp's kept Clarabel solver, whose rows
        take each instance's f_min and f_max (:func:`~distributors.methods.contact.socp.socp_fast`)."""
        capabilities = self.capabilities
        template = self.ramped(cones, np.zeros((1, task_dim)))
        inner = socp_fast(
            n_actuators, task_dim, limits, template, rcond=rank_threshold(n_actuators, task_dim, self.rcond),
            equilibrium_rtol=capabilities.equilibrium_rtol, limit_atol=capabilities.limit_atol,
        )  # fmt: skip

        def fast(gamma: Array, wrench: Array, instance_cones: FrictionCones):
            return inner(gamma, wrench, self.ramped(instance_cones, wrench[None]))

        fast.normal_bounds = True  # type: ignore[attr-defined]
        return fast


class ContactWeightRamp(ConeSOCP):
    """Torques in the exact cones minimising ½‖τ‖² + ½ Σ ρ_k ‖f_k‖², ρ_k = c (1 − a_k) / (a_k ‖A_k‖₂²).

    Registered as ``socp-weight-ramp``. With every activation 1 it is ``socp``; at a_k = 0 (ρ_k infinite) the
    contact carries nothing (f_max = 0).

    Parameters
    ----------
    weight : float
        c > 0 (default 1), per unit of ‖A_k‖₂² (which makes it free of units). Where the contacts' forces are the
        torques themselves (A_k = [0 … I … 0]) and the load is shared equally, the stationarity conditions give the new
        contact f_k = ν / (1 + ρ_k) against ν for the others: with c = 1, a_k times their share, growing linearly.
    rcond : float, optional
        Rank threshold of Γ.

    Notes
    -----
    TSID regularises each contact force toward a reference with a weight; ramping that weight over the contact's first
    instants (loco-3d/multicontact-locomotion-planning PR #48, the remedy for stack-of-tasks/tsid#88) moves the load
    onto the new contact gradually instead of in one iteration.
    """

    capabilities = _remedy_capabilities()

    def __init__(self, weight: float = 1.0, *, rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        if not (np.isfinite(weight) and weight > 0):
            raise ValueError(f"weight must be a finite number > 0; got {weight!r}")
        self.weight = float(weight)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        cones = problem.cones
        if cones is None or cones.activation is None:
            return super()._solve(problem)
        return each_at_unit_scale(replace(problem, cones=self.carrying(cones)), self._weighted, self.capabilities.limit_atol)

    @staticmethod
    def carrying(cones: FrictionCones) -> FrictionCones:
        """``cones`` with f_min = f_max = 0 where a contact's activation is 0 (ρ = ∞: it carries nothing); as they are
        where none is."""
        activation = _activations(cones)
        least = np.where(activation == 0, 0.0, np.broadcast_to(cones.min_normal, activation.shape))
        most = np.inf if cones.max_normal is None else np.broadcast_to(cones.max_normal, activation.shape)
        return _with_normal_bounds(cones, least, np.where(activation == 0, 0.0, most))

    def objective(self, cones: FrictionCones, ratio: float = 1.0) -> tuple[Array, Array]:
        """(P, q) of ½xᵀPx + qᵀx for instance 0 of ``cones`` at the scale x = τ·``ratio``: P = I + Σ ρ_k A_kᵀA_k and
        q = Σ ρ_k A_kᵀ b_k·ratio, over the contacts being made or broken (0 < a_k < 1)."""
        maps, offsets = cones.force_maps[0], cones.offset_rows(0) * ratio
        n_actuators = maps.shape[-1]
        hessian, linear = np.eye(n_actuators), np.zeros(n_actuators)
        for k, activation in enumerate(_activations(cones)[0]):
            size = float(np.linalg.norm(maps[k], 2))
            if activation >= 1 or activation == 0 or size == 0:
                continue
            rho = self.weight * (1.0 - activation) / (activation * size**2)
            hessian += rho * maps[k].T @ maps[k]
            linear += rho * maps[k].T @ offsets[k]
        return hessian, linear

    def _weighted(self, single: ForceProblem) -> tuple[Array | None, int, str, Array | None]:
        return conic_answer(single, *self.objective(single.cones))

    def _instance_fast_cones(self, n_actuators: int, task_dim: int, limits, cones: FrictionCones):
        """One instance per call: its carrying bounds (:meth:`carrying`) and its objective (:meth:`objective`), on
        socp's kept Clarabel solver, which takes P, q and the rows at each call
        (:func:`~distributors.methods.contact.socp.socp_fast`)."""
        capabilities = self.capabilities
        inner = socp_fast(
            n_actuators, task_dim, limits, self.carrying(cones), rcond=rank_threshold(n_actuators, task_dim, self.rcond),
            equilibrium_rtol=capabilities.equilibrium_rtol, limit_atol=capabilities.limit_atol, objective=self.objective,
        )  # fmt: skip

        def fast(gamma: Array, wrench: Array, instance_cones: FrictionCones):
            return inner(gamma, wrench, self.carrying(instance_cones))

        fast.normal_bounds = True  # type: ignore[attr-defined]
        return fast


class SmoothSOCP(_NoConeFastPath, ConeSOCP):
    """Torques in the exact cones minimising ½‖τ_k‖² + ½λ‖τ_k − τ_{k−1}‖² along an ordered batch.

    Registered as ``socp-smooth``. The last batch axis is the trajectory (other leading axes are independent ones);
    τ_{k−1} is the previous instance's answer (none for the first, or after an instance without one, which restarts
    the trajectory). With λ = 0 every step is ``socp``.

    Parameters
    ----------
    smoothing : float
        λ ≥ 0 (default 1).
    rcond : float, optional
        Rank threshold of Γ.
    """

    capabilities = _remedy_capabilities(ordered=True)

    def __init__(self, smoothing: float = 1.0, *, rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        if not (np.isfinite(smoothing) and smoothing >= 0):
            raise ValueError(f"smoothing must be a finite number >= 0; got {smoothing!r}")
        self.smoothing = float(smoothing)

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        length = problem.batch_shape[-1] if problem.batch_shape else 1
        trajectory = problem.flat_index // max(length, 1)
        state = {"k": 0, "previous": None, "trajectory": None}
        n_actuators = problem.n_actuators

        def one(single: ForceProblem, factor: float):
            k = state["k"]
            state["k"] += 1
            if trajectory[k] != state["trajectory"]:
                state.update(previous=None, trajectory=trajectory[k])
            previous = state["previous"]
            if previous is None:
                found = conic_answer(single)
            else:  # τ_{k−1} in this instance's unit scale (τ = factor · τ')
                hessian = (1.0 + self.smoothing) * np.eye(n_actuators)
                found = conic_answer(single, hessian, -self.smoothing * previous / factor)
            state["previous"] = None if found[0] is None else np.asarray(found[0]) * factor
            return found

        return each_at_unit_scale(problem, one, self.capabilities.limit_atol, with_factor=True)
