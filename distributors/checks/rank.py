"""The rank test of Γ: which instances have rank d, scale-free, with the threshold every path shares."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from distributors.core.problem import rank_threshold
from distributors.core.rows import row_max
from distributors.core.types import Array
from distributors.kernels.rank import certified_full_rank


def full_rank_mask(gamma: Array, rcond: float | None = None) -> npt.NDArray[np.bool_]:
    """Which instances of Γ (N, r, d) have rank d.

    The test is scale-free: σ_min(Γ) > rcond · σ_max(Γ), with the default
    ``rcond = max(r, d) · eps`` (the numpy ``matrix_rank`` convention). For
    d = 2 it is evaluated in closed form (Cauchy–Binet), as in
    :mod:`distributors.kernels`; otherwise by an SVD.
    """
    if gamma.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    n_actuators, task_dim = gamma.shape[1:]
    rcond = rank_threshold(n_actuators, task_dim, rcond)
    if task_dim == 2:
        # σ_min > rcond·σ_max ⇔ det(ΓᵀΓ) > rcond²·λ_max², with det(ΓᵀΓ) = Σ_{i<j} (Γᵢ₀Γⱼ₁ − Γᵢ₁Γⱼ₀)² by
        # Cauchy–Binet: accurate from the entries themselves, and the test the compiled kernels use; made on Γ/s,
        # s a power of two near max|Γ| (exact), so that it is scale-free across the whole float range
        size = row_max(np.abs(gamma.reshape(gamma.shape[0], -1)))
        with np.errstate(invalid="ignore"):
            extreme = np.flatnonzero((size > 0) & ((size > 2.0**200) | (size < 2.0**-200)))
        if extreme.size:  # only these would overflow or underflow; the rest is tested as it is (the same verdict)
            gamma = gamma.copy()
            gamma[extreme] *= np.ldexp(1.0, -np.frexp(size[extreme])[1])[:, None, None]
        first, second = np.triu_indices(n_actuators, 1)
        minors = gamma[:, first, 0] * gamma[:, second, 1] - gamma[:, first, 1] * gamma[:, second, 0]
        gram_det = np.einsum("nc,nc->n", minors, minors)
        g00 = np.einsum("nr,nr->n", gamma[..., 0], gamma[..., 0])
        g11 = np.einsum("nr,nr->n", gamma[..., 1], gamma[..., 1])
        g01 = np.einsum("nr,nr->n", gamma[..., 0], gamma[..., 1])
        largest = 0.5 * (g00 + g11 + np.sqrt((g00 - g11) ** 2 + 4.0 * g01**2))
        return (largest > 0) & (gram_det > rcond * rcond * largest * largest)
    # a Cholesky certificate (compiled, about d³/6 flops) settles the instances far from rank deficiency; only the
    # others pay for an SVD, whose verdict the certificate never contradicts
    full = certified_full_rank(gamma, rcond)
    doubtful = np.flatnonzero(~full)
    if doubtful.size:
        singular_values = np.linalg.svd(gamma[doubtful], compute_uv=False)
        full[doubtful] = (singular_values[:, -1] > rcond * singular_values[:, 0]) & (singular_values[:, 0] > 0)
    return full
