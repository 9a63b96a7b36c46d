"""The least peak torque within the limits and the exact friction cones: an SOCP in (τ, t), through Clarabel.

    min t   subject to   Γᵀτ = w (eq. 7),   lower ≤ τ ≤ upper,   −t ≤ τᵢ ≤ t,
                         n_k·f_k ≥ f_min,k,   ‖(t₁, t₂)ᵀ f_k‖ ≤ μ_k n_k·f_k,   f_k = A_k τ + b_k   for each contact k.

Registered as ``min-max-socp``. It is the peak's lower bound on a case with friction cones: ``min-max`` (the LP)
ignores the cones, and ``min-max-cones`` keeps the inscribed pyramids, whose optimum is an upper bound on this one.
The constraints are those of :mod:`~distributors.methods.contact.socp` (:func:`conic_data`), with a column for t and
the 2r rows of |τᵢ| ≤ t added. t is free, so the problem is infeasible exactly when the SOCP's constraints are; that
verdict needs the re-checked Farkas certificate of the constraints themselves (:func:`exact_certificate`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from distributors.core.distribution import Status
from distributors.core.distributor import Distributor, SolveOutput
from distributors.core.problem import Array, ForceProblem
from distributors.methods.contact.socp import (
    INFEASIBLE_MESSAGE,
    ConeSOCP,
    clarabel_cones,
    clarabel_module,
    clarabel_settings,
    conic_data,
    dense_to_csc,
    each_at_unit_scale,
    exact_certificate,
)


def peak_data(matrix: Array, right: Array, kinds: list[tuple[str, int]], n_actuators: int):
    """The SOCP's A, b and cones in x = (τ, t): :func:`conic_data`'s rows with a zero column for t, then
    τᵢ − t ≤ 0 and −τᵢ − t ≤ 0 as one more nonnegative cone."""
    eye = np.eye(n_actuators)
    peak_rows = np.block([[eye, -np.ones((n_actuators, 1))], [-eye, -np.ones((n_actuators, 1))]])
    extended = np.vstack([np.hstack([matrix, np.zeros((matrix.shape[0], 1))]), peak_rows])
    return extended, np.concatenate([right, np.zeros(2 * n_actuators)]), [*kinds, ("nonnegative", 2 * n_actuators)]


class ConeMinPeak(Distributor):
    """The least peak |τ| within the limits and the exact friction cones, one Clarabel solve per instance.

    The peak's lower bound where the cones apply (``lower_bound_of='peak'`` with ``honours_cones``), so that the
    benchmark measures the gap of every cone-honouring method against a bound with the same constraints. Like
    ``min-max``, its τ need not be unique (only the peak, ``info['peak']`` = ``info['objective']``, is). ``OK``
    answers are re-checked for equilibrium, limits and cones by :meth:`Distributor.distribute`; ``INFEASIBLE``
    carries a re-checked Farkas certificate. Each instance is solved at unit scale.

    Parameters
    ----------
    rcond : float, optional
        Rank threshold of Γ (see :class:`Distributor`).
    """

    capabilities = replace(
        ConeSOCP.capabilities,  # the same constraints, checks and tolerances; a bound on the peak, not a unique τ
        guarantees=replace(ConeSOCP.capabilities.guarantees, lower_bound_of="peak", unique_solution=False),
    )

    def _solve(self, problem: ForceProblem) -> SolveOutput:
        output = each_at_unit_scale(problem, self._one, self.capabilities.limit_atol)
        peak = np.abs(output.torques).max(axis=1, initial=0.0)  # = t at the optimum; NaN where there is no answer
        output.per_instance.update(peak=peak, objective=peak.copy())
        return output

    def _one(self, single: ForceProblem) -> tuple[Array | None, int, str, Array | None]:
        from scipy import sparse

        n_actuators = single.n_actuators
        base, right, kinds = conic_data(single.gamma, single.wrench, single.lower, single.upper, single.cones, 0)
        matrix, right, kinds = peak_data(base, right, kinds, n_actuators)
        cost = np.zeros(n_actuators + 1)
        cost[-1] = 1.0
        solver = clarabel_module().DefaultSolver(
            sparse.csc_matrix((n_actuators + 1, n_actuators + 1)), cost, dense_to_csc(matrix), right,
            clarabel_cones(kinds), clarabel_settings(),
        )  # fmt: skip
        solution = solver.solve()
        said = str(solution.status)
        if said in ("Solved", "AlmostSolved"):
            return np.asarray(solution.x)[:n_actuators], Status.OK, "", None
        if "Infeasible" in said:  # t is free: the constraints on τ alone are what is infeasible
            certificate = exact_certificate(single.gamma, single.wrench, single.lower, single.upper, single.cones, 0)
            if certificate is not None:
                return None, Status.INFEASIBLE, INFEASIBLE_MESSAGE, certificate
            return None, Status.FAILED, f"clarabel: {said} (no certificate of the constraints checks)", None
        return None, Status.FAILED, f"clarabel: {said}", None
