"""The force-distribution methods, one folder per family:

- :mod:`~distributors.methods.paper`: Kumar & Gardner's weighted averages (eqs. 14, 15), switching and master–slave;
- :mod:`~distributors.methods.baselines`: minimum norm, the limits QP, the minimum-peak LP, the smoothing QP;
- :mod:`~distributors.methods.tension`: the cable-robot field's tension distributions;
- :mod:`~distributors.methods.contact`: torques within friction cones (SOCP, linearised pyramids).

:data:`REGISTRATIONS` is the table of every built-in name: adding a method is its module and a row here.
"""

from __future__ import annotations

from distributors.backends import BACKENDS
from distributors.core.registration import Registration

PAPER = "distributors.methods.paper"
BASELINES = "distributors.methods.baselines"
TENSION = "distributors.methods.tension"
CONTACT = "distributors.methods.contact"

MU_WEIGHTED = "eq. (14), rho = mu"
"""The problem ``mu`` and ``mu-adjugate`` both solve exactly (eq. 15 with the sign kept is eq. 14 with ρ = μ)."""


def _backend_rows() -> tuple[Registration, ...]:
    """``qp-<backend>`` for every backend record that asks for its own name, each on its own (no fallback)."""
    return tuple(
        Registration(
            f"qp-{record.name}",
            f"{BASELINES}.qp:QuadraticProgram",
            f"the limits QP solved by {record.name}, {'called directly' if record.direct is not None else 'through qpsolvers'}",
            # each backend on its own, so that what it claims (and what its prepared call costs) is its own
            {"solver": record.name, "fallback": None, "prepared": "own"},
            solves="QP",
        )
        for record in BACKENDS.values()
        if record.registered
    )


REGISTRATIONS: tuple[Registration, ...] = (
    # the paper: Kumar & Gardner (1990), eqs. (9), (14), (15)
    Registration(
        "mu",
        f"{PAPER}.weighted_average:WeightedAverage",
        "eq. (14): basic solutions averaged with weights mu_S = |det Gamma_S|",
        {"weighting": "mu", "power": 1.0},
        solves=MU_WEIGHTED,
    ),
    Registration(
        "mu2",
        f"{PAPER}.weighted_average:WeightedAverage",
        "eq. (14) with weights mu_S^2 (equals min-norm by Cauchy-Binet)",
        {"weighting": "mu", "power": 2.0},
    ),
    Registration(
        "r",
        f"{PAPER}.weighted_average:WeightedAverage",
        "eq. (14) with weights r_S = 1/cond(Gamma_S)",
        {"weighting": "r", "power": 1.0},
    ),
    Registration(
        "mu-adjugate",
        f"{PAPER}.weighted_average:AdjugateAverage",
        "eq. (15) with adjugates and the sign of det Gamma_S kept (equals mu)",
        solves=MU_WEIGHTED,
    ),
    Registration(
        "eq15-as-printed",
        f"{PAPER}.weighted_average:PrintedEquation15",
        "eq. (15) exactly as printed, without sign(det Gamma_S): violates equilibrium",
    ),
    Registration(
        "switch-mu",
        f"{PAPER}.switching:Switching",
        "the single primary set with the largest mu_S; the others idle",
        {"criterion": "mu"},
    ),
    Registration(
        "switch-r",
        f"{PAPER}.switching:Switching",
        "the single primary set with the largest r_S; the others idle",
        {"criterion": "r"},
    ),
    Registration(
        "master-slave",
        f"{PAPER}.switching:MasterSlave",
        "a fixed primary set (option primary=, default the first d actuators)",
    ),
    # baselines
    Registration("min-norm", f"{BASELINES}.min_norm:MinimumNorm", "minimum 2-norm torques, pseudo-inverse closed form"),
    Registration(
        "qp",
        f"{BASELINES}.qp:QuadraticProgram",
        "min 1/2 tau'W tau with equilibrium and limits: the closed form where there are no limits, else quadprog "
        "called directly, daqp for what quadprog refuses (solver= any qpsolvers backend)",
        {"unlimited": "closed-form"},
        solves="QP",
    ),
    *_backend_rows(),
    Registration(
        "qp-batched",
        f"{BASELINES}.batched_qp:BatchedQuadraticProgram",
        "the limits QP for the whole batch at once: exact dual Newton, compiled, quadprog for what it leaves",
        solves="QP",
    ),
    Registration(
        "qp-cvxpy",
        f"{BASELINES}.qp_cvxpy:CvxpyQuadraticProgram",
        "the limits QP as a parameterised cvxpy problem, built once and re-solved",
        solves="QP",
    ),
    Registration("min-max", f"{BASELINES}.min_max:MinimumPeak", "minimum peak |tau| (LP, HiGHS): the lower bound on peak torque"),
    Registration(
        "smooth-qp",
        f"{BASELINES}.smooth_qp:SmoothQuadraticProgram",
        "min |tau_k|^2 + lambda |tau_k - tau_k-1|^2 along a trajectory, OSQP warm-started",
    ),
    # the cable-robot field's tension distributions
    Registration(
        "cable-closed-form",
        f"{TENSION}.closed_forms:ClosedForm",
        "Pott 2009: tau = tau_m + Gamma (Gamma'Gamma)^-1 (w - Gamma' tau_m); fails where it leaves the bounds",
    ),
    Registration(
        "cable-improved-closed-form",
        f"{TENSION}.closed_forms:ImprovedClosedForm",
        "Pott 2014: fix the worst cable at its bound and re-solve until all are in; fails when the redundancy runs out",
    ),
    Registration(
        "cable-puncture",
        f"{TENSION}.closed_forms:Puncture",
        "from the min-norm tensions along the null-space part of the bounds' middle, to where they enter the bounds",
    ),
    Registration(
        "cable-barycentre",
        f"{TENSION}.centres:Barycentre",
        "the centroid of the feasible tensions for r - d <= 2 (Gouttefarde et al. 2015): continuous",
    ),
    Registration(
        "analytic-centre",
        f"{TENSION}.centres:AnalyticCentre",
        "the analytic centre of the feasible tensions (log barrier, batched Newton): continuous",
    ),
    Registration(
        "p-norm",
        f"{TENSION}.centres:PNorm",
        "min |tau|_p within the bounds (option p, default 10): a smooth min-max",
        {"p": 10.0},
    ),
    # friction cones
    Registration(
        "socp",
        f"{CONTACT}.socp:ConeSOCP",
        "min-norm tau within the limits and the exact friction cones (Clarabel, per instance; certified INFEASIBLE)",
        solves="SOCP",
    ),
    Registration(
        "socp-cvxpy", f"{CONTACT}.socp:CvxpyConeSOCP", "the socp problem through cvxpy (cp.SOC), per instance", solves="SOCP"
    ),
    Registration(
        "min-max-socp",
        f"{CONTACT}.peak_socp:ConeMinPeak",
        "least peak |tau| within the limits and the exact friction cones (Clarabel SOCP, per instance): the peak bound with cones",
    ),
    Registration(
        "socp-normal-ramp",
        f"{CONTACT}.transitions:NormalForceRamp",
        "socp with a contact's normal force bounded by activation x F while it is made or broken (PnC's ramp)",
    ),
    Registration(
        "socp-weight-ramp",
        f"{CONTACT}.transitions:ContactWeightRamp",
        "socp plus a weight c (1 - activation) on a contact's force while it is made or broken (TSID's ramp)",
    ),
    Registration(
        "socp-smooth",
        f"{CONTACT}.transitions:SmoothSOCP",
        "min |tau_k|^2 + lambda |tau_k - tau_k-1|^2 within the exact cones, along a trajectory",
    ),
    Registration(
        "qp-cones",
        f"{CONTACT}.pyramid:PyramidQP",
        "min-norm tau in the limits and inscribed friction pyramids (facets = 4; solver: any qpsolvers backend)",
    ),
    Registration(
        "min-max-cones",
        f"{CONTACT}.pyramid:PyramidMinMax",
        "least peak |tau| within the limits and inscribed friction pyramids (HiGHS LP)",
    ),
)
"""Every built-in name, in the order ``bench list`` and a run show them."""
