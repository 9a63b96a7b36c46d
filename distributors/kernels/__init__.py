"""Compiled kernels (numba), one module per method, beside the numpy implementations that stay the reference.

- :mod:`~distributors.kernels.averages`: eq. (14) with ρ = μᵖ or r, and eq. (15) as printed, for d = 2;
- :mod:`~distributors.kernels.single_set`: one primary set per instance for d = 2 (switching, master–slave; eq. 9);
- :mod:`~distributors.kernels.min_norm_d2`: the minimum-norm closed form for d = 2;
- :mod:`~distributors.kernels.d2_common`: what those three share (the rank test, the residuals, the messages);
- :mod:`~distributors.kernels.mu_any`: eq. (14) with ρ = μᵖ for any (r, d);
- :mod:`~distributors.kernels.adjugate`: adj(Γ_Sᵀ)w of the nearly singular sets (the limit-form terms of eqs. 14, 15), d ≥ 4;
- :mod:`~distributors.kernels.min_peak`: the minimum-peak LP for d = 2, each answer with its dual bound;
- :mod:`~distributors.kernels.box_qp`: the limits QP's dual Newton method and its fused checks;
- :mod:`~distributors.kernels.linear_algebra`: the small solves they share;
- :mod:`~distributors.kernels.answer_screen`: the last checks every answer gets, fused into one pass;
- :mod:`~distributors.kernels.any_d`: the rank certificate of any d, and the minimum norm that shares its factorisation;
- :mod:`~distributors.kernels.barrier`: the Newton centring of the log barrier (analytic centre, p-norm), per instance;
- :mod:`~distributors.kernels.polygon`: the centroid of the feasible tensions' polygon when r − d = 2;
- :mod:`~distributors.kernels.singular_values`: the singular values of every Γ_S (one-sided Jacobi), for the r weights of d ≥ 3;
- :mod:`~distributors.kernels.zonotope`: the facet normals of the wrench zonotope and its Farkas test;
- :mod:`~distributors.kernels.instance`, :mod:`~distributors.kernels.instance_closed` and
  :mod:`~distributors.kernels.instance_sets`: the single-instance path's rank certificate, backend buffers and
  checks, and its closed forms for any d.

Each module registers a warm-up (:func:`~distributors.kernels.warmup.warm_up`);
:func:`compile_all` runs every one, so that forked workers share the compiled
code. The tests hold each kernel to its numpy reference.
"""

from __future__ import annotations

from distributors.kernels.warmup import kernel_cache

with kernel_cache():  # every kernel decorated on import caches where a change in any helper is noticed
    from distributors.kernels import (
        adjugate,
        answer_screen,
        any_d,
        averages,
        barrier,
        box_qp,
        instance,
        instance_closed,
        instance_sets,
        min_norm_d2,
        min_peak,
        mu_any,
        polygon,
        single_set,
        singular_values,
        zonotope,
    )
from distributors.kernels.adjugate import adjugate_transpose_times
from distributors.kernels.box_qp import dual_newton_compiled, screen_box_qp
from distributors.kernels.min_peak import min_peak_d2, min_peak_limits_d2
from distributors.kernels.mu_any import SetSums, mu_average_any, mu_average_sets, r_average_sets
from distributors.kernels.warmup import compile_all, registered, run_warm_up

KERNELS = ("auto", "compiled", "generic")
"""'auto': the compiled kernel where one exists, else the generic path; 'generic': always numpy."""


def validated_kernel(kernel: str) -> str:
    """``kernel`` if it is one of :data:`KERNELS`, else a ValueError naming it."""
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {', '.join(map(repr, KERNELS))}; got {kernel!r}")
    return kernel


__all__ = [
    "KERNELS",
    "adjugate",
    "adjugate_transpose_times",
    "answer_screen",
    "any_d",
    "averages",
    "barrier",
    "box_qp",
    "instance",
    "instance_closed",
    "instance_sets",
    "compile_all",
    "dual_newton_compiled",
    "min_norm_d2",
    "min_peak",
    "min_peak_d2",
    "min_peak_limits_d2",
    "mu_any",
    "polygon",
    "mu_average_any",
    "mu_average_sets",
    "r_average_sets",
    "SetSums",
    "registered",
    "run_warm_up",
    "screen_box_qp",
    "single_set",
    "validated_kernel",
    "singular_values",
    "zonotope",
]
