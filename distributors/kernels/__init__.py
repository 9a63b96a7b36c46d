"""Compiled kernels (numba), one module per method, beside the numpy implementations that stay the reference.

- :mod:`~distributors.kernels.closed_forms`: the closed forms with d = 2 (eqs. 9, 10, 14, 15, min-norm), fused;
- :mod:`~distributors.kernels.mu_any`: eq. (14) with ρ = μᵖ for any (r, d);
- :mod:`~distributors.kernels.min_peak`: the minimum-peak LP for d = 2, each answer with its dual bound;
- :mod:`~distributors.kernels.box_qp`: the limits QP's dual Newton method and its fused checks;
- :mod:`~distributors.kernels.linear_algebra`: the small solves they share.

Each module registers a warm-up (:func:`~distributors.kernels.warmup.warm_up`);
:func:`compile_all` runs every one, so that forked workers share the compiled
code. The tests hold each kernel to its numpy reference.
"""

from __future__ import annotations

from distributors.kernels import box_qp, closed_forms, min_peak, mu_any
from distributors.kernels.box_qp import dual_newton_compiled, screen_box_qp
from distributors.kernels.closed_forms import (
    MASTER_SLAVE,
    MIN_NORM,
    MU_POWER,
    PRINTED_EQ15,
    R_WEIGHTS,
    SWITCH_MU,
    SWITCH_R,
    closed_form_d2,
    run_compiled,
)
from distributors.kernels.min_peak import min_peak_d2, min_peak_limits_d2
from distributors.kernels.mu_any import mu_average_any
from distributors.kernels.warmup import compile_all, registered

KERNELS = ("auto", "compiled", "generic")
"""'auto': the compiled kernel where one exists, else the generic path; 'generic': always numpy."""


def validated_kernel(kernel: str) -> str:
    """``kernel`` if it is one of :data:`KERNELS`, else a ValueError naming it."""
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {', '.join(map(repr, KERNELS))}; got {kernel!r}")
    return kernel


__all__ = [
    "KERNELS",
    "MASTER_SLAVE",
    "MIN_NORM",
    "MU_POWER",
    "PRINTED_EQ15",
    "R_WEIGHTS",
    "SWITCH_MU",
    "SWITCH_R",
    "box_qp",
    "closed_form_d2",
    "closed_forms",
    "compile_all",
    "dual_newton_compiled",
    "min_peak",
    "min_peak_d2",
    "min_peak_limits_d2",
    "mu_any",
    "mu_average_any",
    "registered",
    "run_compiled",
    "screen_box_qp",
    "validated_kernel",
]
