"""The μ-weighted averages at kinematic singularities themselves, where Γ is unbounded.

At such a point every distributor sees a non-finite Γ and says INVALID. The
methods that are eq. (14) with ρ_S = μ_S^p (``mu``, ``mu2``, ``mu-adjugate``,
``min-norm``; :meth:`distributors.Distributor.force_form_power`) have a finite
value there all the same: in the chains' forces the determinants' common
factor 1/det K cancels (:mod:`distributors.methods.paper.force_form`). The runner puts that
value in place of INVALID, with a message that says how it was found.
"""

from __future__ import annotations

import numpy as np

import distributors
from benchmarks.mechanisms.base import Kinematics, Mechanism
from distributors.core.problem import Array
from distributors.methods.paper.force_form import force_form_average

FORCE_FORM_MESSAGE = (
    "kinematic singularity: Γ is unbounded here; τ is eq. (14) evaluated in the chains' forces (τ = A f, G f = w), "
    "the limit from either side"
)
"""The message of a point whose τ comes from the force formulation."""

FORCE_FORM_JUMP_MESSAGE = (
    "kinematic singularity: Γ is unbounded here; τ is eq. (14) evaluated in the chains' forces (τ = A f, G f = w); "
    "a primary set is also statically singular here, so τ jumps (that set contributes nothing at the point)"
)
"""The message where the one-sided limits differ from the value (p = 1 and some M_S singular at the point)."""

CONTINUOUS = 1e-9
"""A one-sided jump bound at or below this times max |τ| counts as none."""


def evaluate_at_singularities(
    kinematics: Kinematics,
    mechanism: Mechanism,
    distributor: distributors.Distributor,
    result: distributors.Distribution,
    wrench: Array,
    lower: Array | None,
    upper: Array | None,
) -> int:
    """Replace INVALID at kinematic singularities by the force-formulation value, where the method has one.

    Parameters
    ----------
    kinematics : Kinematics
        Of the case's points (``reachable``, ``kinematic_singular``).
    mechanism : Mechanism
        Provides :meth:`~benchmarks.mechanisms.base.Mechanism.force_maps`.
    distributor, result
        The method and its answer on the case's points; ``result`` is updated in place.
    wrench : Array, shape (d,) or (N, d)
    lower, upper : Array, optional

    Returns
    -------
    int
        How many points were evaluated.
    """
    power = distributor.force_form_power()
    status = np.asarray(result.status)
    at = np.flatnonzero(kinematics.reachable & kinematics.kinematic_singular & (status == distributors.Status.INVALID))
    if power is None or status.ndim != 1 or at.size == 0:
        return 0
    try:
        maps = mechanism.force_maps(kinematics, at)
    except NotImplementedError:
        return 0
    load = np.broadcast_to(np.asarray(wrench, dtype=np.float64), (status.shape[0], maps[2].shape[1]))[at]
    bounds = [None if bound is None else np.broadcast_to(bound, result.torques.shape)[at] for bound in (lower, upper)]
    found = force_form_average(*maps, load, power=power, lower=bounds[0], upper=bounds[1])
    solved = found.status == distributors.Status.OK
    index = at[solved]
    result.torques[index] = found.torques[solved]
    result.status[index] = distributors.Status.OK
    result.residual[index] = found.residual[solved]
    result.relative_residual[index] = found.relative_residual[solved]
    result.limit_violation[index] = found.limit_violation[solved]
    jumps = found.info["one_sided_jump"][solved] > CONTINUOUS * np.abs(found.torques[solved]).max(axis=1)
    result.messages[index] = np.where(jumps, FORCE_FORM_JUMP_MESSAGE, FORCE_FORM_MESSAGE)
    return int(index.size)
