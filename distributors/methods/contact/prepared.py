"""What the contact methods' prepared calls share: one instance per call, with its own friction cones at every call.

A controller of a hand or a legged robot solves one contact problem per
cycle, and its force maps A_k, normals n_k (and sometimes μ_k, f_min,k) change
from cycle to cycle. :meth:`Distributor.prepare <distributors.core.distributor.Distributor.prepare>`
takes them at each call (``solve(gamma, wrench, cones)``), with the instance's own
least and largest normal forces (a contact schedule's: a lifted contact has f_min = f_max = 0); each method keeps
one warm solver per contact layout and updates it in place (``socp``:
:func:`~distributors.methods.contact.socp.socp_fast`, ``qp-cones``:
:func:`~distributors.methods.contact.pyramid.pyramid_qp_fast`, ``min-max-cones``:
:func:`~distributors.methods.contact.pyramid.pyramid_peak_fast`).

Each call does what ``distribute`` does for an instance its solver settles, on
the same numbers: the finite test, the unit scale by powers of two with the
rank certificate (:func:`~distributors.kernels.instance.unit_scale_certified`;
both fused with the solver's data in
:func:`~distributors.kernels.contact.conic_inputs` and
:func:`~distributors.kernels.contact.pyramid_inputs`), the solve, τ scaled
back, and every check of ``distribute`` (:class:`InstanceChecks`: equilibrium
and limits by :func:`~distributors.kernels.instance.answer_checks`, the exact
cones by :func:`~distributors.kernels.contact.cone_excess`, the compiled twin
of :func:`~distributors.geometry.cones.cone_violations`). An infeasible
instance is settled only by a certificate checked from the data
(:func:`infeasible_answer`). Whatever a path cannot certify returns None, and
``distribute`` decides.
"""

from __future__ import annotations

import numpy as np

from distributors.core.distribution import Status
from distributors.core.problem import Array
from distributors.geometry.cones import CONE_RTOL, FrictionCones, cone_scale, cone_violations
from distributors.kernels import contact as contact_kernels
from distributors.kernels import instance as kernels
from distributors.prepared.call import InstanceLimits, InstanceResult


class InstanceChecks:
    """The checks of ``distribute`` on one scaled-back answer: equilibrium, limits and the exact cones, in one compiled
    call (:func:`~distributors.kernels.contact.contact_answer_passes`) at point contacts."""

    def __init__(self, n_actuators: int, count: int, limits: InstanceLimits, equilibrium_rtol: float, limit_atol: float) -> None:
        self.lower, self.upper = np.array(limits.lower), np.array(limits.upper)
        self.torques, self.numbers = np.empty(n_actuators), np.empty(6)
        self.equilibrium_rtol, self.limit_atol = equilibrium_rtol, limit_atol
        self.no_offsets = np.zeros((count, 3))
        self.no_offsets.flags.writeable = False

    def offsets(self, cones: FrictionCones) -> Array:
        """b_k of the one instance (K, 3), zeros where the cones have none."""
        return cones.offsets[0] if cones.offsets is not None else self.no_offsets

    def point_contacts_ok(self, torques: Array, numbers: Array) -> InstanceResult:
        """The OK answer of a compiled check that passed (``numbers``: finite, residual, relative, violation,
        relative violation, cone violation)."""
        _, residual, relative, violation, _, cone = numbers.tolist()
        return InstanceResult(torques.copy(), Status.OK, residual, relative, violation, cone_violation=cone)

    def ok(self, gamma: Array, wrench: Array, answer: Array, torque_scale: float, cones: FrictionCones) -> InstanceResult | None:
        """The OK answer τ = answer·``torque_scale``, or None where a check does not pass."""
        numbers, torques = self.numbers, self.torques
        if cones.torsion is None:
            passes = contact_kernels.contact_answer_passes(
                gamma, wrench, self.lower, self.upper, answer, torque_scale, torques, numbers, cones.force_maps[0],
                cones.normals[0], self.offsets(cones), cones.friction, cones.least_normal(0), self.equilibrium_rtol,
                self.limit_atol, CONE_RTOL,
            )  # fmt: skip
            return self.within_ceilings(self.point_contacts_ok(torques, numbers), cones) if passes else None
        # soft fingers: the numpy reference of the cones, which adds |m_n| ≤ γ f_n (and f_n ≤ f_max)
        kernels.answer_checks(gamma, wrench, self.lower, self.upper, answer, torque_scale, torques, numbers)
        finite, residual, relative, violation, relative_violation, _ = numbers.tolist()
        if not (finite == 1.0 and relative <= self.equilibrium_rtol and relative_violation <= self.limit_atol):
            return None
        row = torques[None]
        cone, size = float(cone_violations(cones, row)[0]), float(cone_scale(cones, row)[0])
        if not cone <= CONE_RTOL * max(size, 1e-300):
            return None
        return InstanceResult(torques.copy(), Status.OK, residual, relative, violation, cone_violation=max(cone, 0.0))

    def within_ceilings(self, answer: InstanceResult, cones: FrictionCones) -> InstanceResult | None:
        """``answer`` (one that passed the compiled checks at point contacts) if the cones have no largest normal
        forces or it keeps them, its cone violation then the larger of the two, as
        :func:`~distributors.geometry.cones.cone_violations` counts it (compiled:
        :func:`~distributors.kernels.contact.ceiling_excess`); else None."""
        most = cones.largest_normal(0)
        if most is None:
            return answer
        excess, size = contact_kernels.ceiling_excess(
            cones.force_maps[0], cones.normals[0], self.offsets(cones), cones.least_normal(0), most, answer.torques
        )
        cone = max(answer.cone_violation or 0.0, excess, 0.0)
        if not cone <= CONE_RTOL * max(size, 1e-300):
            return None
        answer.cone_violation = cone
        return answer


def original_certificate(certificate: Array, task_dim: int, scales: tuple[float, float]) -> Array | None:
    """A Farkas certificate z of the unit-scaled conic data as one of the instance itself, or None if it overflows.

    Each row of the scaled data is a positive multiple of the original's (1/b for the d equilibrium rows, a/b for the
    limits and cones), so z ⊙ those multiples proves the original infeasible too, and stays in the dual cone (each
    cone's rows share one multiple)."""
    gamma_scale, wrench_scale = scales
    multiples = np.full(certificate.size, gamma_scale / wrench_scale)
    multiples[:task_dim] = 1.0 / wrench_scale
    with np.errstate(over="ignore", invalid="ignore"):
        original = certificate * multiples
    return original if np.isfinite(original).all() else None


def infeasible_answer(
    certificate: Array, message: str, task_dim: int, gamma_scale: float, wrench_scale: float, n_actuators: int
) -> InstanceResult | None:
    """The INFEASIBLE answer with the certificate of the instance as given (:func:`original_certificate`)."""
    original = original_certificate(certificate, task_dim, (gamma_scale, wrench_scale))
    if original is None:
        return None
    nan = float("nan")
    return InstanceResult(
        np.full(n_actuators, nan),
        Status.INFEASIBLE,
        nan,
        nan,
        nan,
        message,
        {"certificate": original},
        cone_violation=nan,
    )
