"""Compiled kernels (numba), beside the numpy implementations that stay the reference; one folder per family.

- the shared part, here: :mod:`~distributors.kernels.warmup` (the registry of warm-ups and the on-disk cache),
  :mod:`~distributors.kernels.linear_algebra` (small solves), :mod:`~distributors.kernels.d2_blocks` (what the
  d = 2 closed forms share: blocks of instances, the rank test, residuals, messages),
  :mod:`~distributors.kernels.answer_screen` (the last checks of every answer), :mod:`~distributors.kernels.instance`
  (the prepared call's rank certificate, backend buffers and checks), :mod:`~distributors.kernels.contact` (the
  prepared contact calls' conic and pyramid data and cone checks) and :mod:`~distributors.kernels.rank` (the rank
  certificate of a batch at any d);
- :mod:`~distributors.kernels.paper`: eqs. (14) and (15) for d = 2 (``averages_d2``) and any d (``mu_any``,
  ``adjugate``), one primary set at a time (``single_set_d2``, ``instance_sets``);
- :mod:`~distributors.kernels.baselines`: minimum norm (``min_norm_d2``, ``min_norm_any``), the minimum-peak LP for
  d = 2 (``min_peak``) and on daqp (``min_peak_lp``), the limits QP's dual Newton method and fused checks (``box_qp``),
  and the blocks of data and checks around the batch's warm daqp solves (``warm_blocks``);
- :mod:`~distributors.kernels.tension`: the Newton centring of the log barrier (``barrier``), the centroid of the
  feasible tensions (``polygon``) and one instance's bound check (``bounds``);
- :mod:`~distributors.kernels.geometry`: the singular values of every Γ_S (``singular_values``) and the wrench
  zonotope's facets and Farkas test (``zonotope``).

Each module registers a warm-up (:func:`~distributors.kernels.warmup.warm_up`); :func:`compile_all` runs every one,
so that forked workers share the compiled code. The tests hold each kernel to its numpy reference.
"""

from __future__ import annotations

from distributors.kernels.warmup import kernel_cache

with kernel_cache():  # every kernel decorated on import caches where a change in any helper is noticed
    from distributors.kernels import answer_screen, contact, d2_blocks, instance, linear_algebra, rank
    from distributors.kernels.baselines import box_qp, min_norm_any, min_norm_d2, min_peak, min_peak_lp, warm_blocks
    from distributors.kernels.geometry import singular_values, zonotope
    from distributors.kernels.paper import adjugate, averages_d2, instance_sets, mu_any, single_set_d2
    from distributors.kernels.tension import barrier, bounds, polygon
from distributors.kernels.baselines.box_qp import dual_newton_compiled, screen_box_qp
from distributors.kernels.baselines.min_peak import min_peak_d2, min_peak_limits_d2
from distributors.kernels.paper.adjugate import adjugate_transpose_times
from distributors.kernels.paper.mu_any import SetSums, mu_average_any, mu_average_sets, r_average_sets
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
    "SetSums",
    "adjugate",
    "adjugate_transpose_times",
    "answer_screen",
    "averages_d2",
    "barrier",
    "bounds",
    "box_qp",
    "compile_all",
    "contact",
    "d2_blocks",
    "dual_newton_compiled",
    "instance",
    "instance_sets",
    "linear_algebra",
    "min_norm_any",
    "min_norm_d2",
    "min_peak",
    "min_peak_lp",
    "min_peak_d2",
    "min_peak_limits_d2",
    "mu_any",
    "mu_average_any",
    "mu_average_sets",
    "polygon",
    "r_average_sets",
    "rank",
    "registered",
    "run_warm_up",
    "screen_box_qp",
    "single_set_d2",
    "singular_values",
    "validated_kernel",
    "warm_blocks",
    "zonotope",
]
