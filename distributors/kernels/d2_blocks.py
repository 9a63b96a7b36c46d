"""What the compiled d = 2 closed forms share: the finite and rank test, the residuals, the messages.

Each kernel reads Γ (N, r, 2) and w (N, 2) once and writes τ (N, r), a status
and the equilibrium residuals, doing in one pass what the generic numpy path
does in several: the finite check, the rank test, the solution and the
residual. It works on blocks of :data:`BLOCK` instances, each step a loop over
the block that runs in vector instructions. They exist beside the generic (any r, d) implementations, which stay
the reference; the tests check that the two agree.

For d = 2 everything is closed form. For the primary set S = {i, j}, with
Γ_S's rows (a, b) = (Γᵢ, Γⱼ):

- det Γ_S = a₀b₁ − a₁b₀, and u_S = (w₀b₁ − w₁b₀, a₀w₁ − a₁w₀)/det Γ_S (eq. 9);
- ρ_S u_S = sign(det Γ_S)·|det Γ_S|^(p−1)·(numerator) for ρ = μᵖ, so no
  division by a vanishing determinant ever happens (eqs. 14, 15);
- r_S = σ_min/σ_max = |det Γ_S|/σ_max², σ_max² = (F + √(F² − 4 det²))/2,
  F = ‖Γ_S‖²_F (eq. 10);
- det(ΓᵀΓ) = Σ_S det Γ_S² (Cauchy–Binet), so the rank test σ_min > rcond·σ_max
  reads det(ΓᵀΓ) > rcond²·λ_max², λ_max the largest eigenvalue of ΓᵀΓ;
- min-norm: τ = Γ(ΓᵀΓ)⁻¹w with that determinant.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.checks.residuals import equilibrium_residuals
from distributors.core.distribution import PendingTexts, Status
from distributors.core.output_pool import SMALLEST, empty
from distributors.core.problem import ForceProblem, rank_threshold
from distributors.core.solve_output import CompiledOutput
from distributors.core.types import Array

CODE_OK, CODE_SINGULAR, CODE_INVALID = int(Status.OK), int(Status.SINGULAR), int(Status.INVALID)

CODE_RESCALE = 5
"""A status that never leaves this package: the instance is out of the safe range, solve it again on Γ/s."""

SAFE_LOW, SAFE_HIGH = 2.0**-200, 2.0**200
"""max|Γ| outside this range means products of four entries of Γ would underflow or overflow."""

CODE_DEGENERATE = 6
"""A status that never leaves this package: at unit scale, the kernel's own sums left the float range (ρ = μᵖ with a
large p); the generic path decides the batch."""

BLOCK = 64
"""Instances per block. Each kernel copies a block of Γ and w into rows of one entry per instance (``block_scratch``)
and runs every step as a loop over the block's instances, which the compiler turns into vector instructions; the
arithmetic of each instance is the per-instance formula's, in the same order, so the answers are those of a loop
over instances to the bit. 64 instances of r = 4 fill 5 kB, within the first-level cache. The single-instance
path (:meth:`~distributors.core.distributor.Distributor.prepare`) compiles the same kernels with blocks of one instance,
whose loops the compiler drops: 0.3 µs less per call than blocks of 64."""

LANE_PROBE, LANE_SIZE, LANE_G00, LANE_G01, LANE_G11, LANE_GRAM, LANE_TOTAL, LANE_INVERSE = 0, 1, 2, 3, 4, 5, 6, 7
LANE_BALANCED0, LANE_BALANCED1, LANE_SIZE0, LANE_SIZE1, LANE_RESIDUAL, LANE_RELATIVE = 8, 9, 10, 11, 12, 13
FREE_ROW = 14
"""The first row of a block's ``lanes`` that the shared steps leave to a kernel's own quantities."""
LANE_ROWS = 24


@njit(cache=True, nogil=True, inline="always")
def block_scratch(n_actuators, size):
    """The buffers of one block of ``size`` instances: Γ's entries (r, 2, size), w (2, size), τ (r, size),
    per-instance quantities (LANE_ROWS, size), status codes (size,) and two set indices (2, size).

    A kernel allocates them itself, so that the compiler sees that they overlap nothing else and turns the block's
    loops into vector instructions (handed in as arguments, the loops ran half as fast, and the call on one
    instance was slower too: six arrays to unbox cost more than to allocate)."""
    return (
        np.empty((n_actuators, 2, size)),
        np.empty((2, size)),
        np.empty((n_actuators, size)),
        np.empty((LANE_ROWS, size)),
        np.empty(size, dtype=np.int8),
        np.empty((2, size), dtype=np.int64),
    )


@njit(cache=True, nogil=True, inline="always")
def _load_block(gamma, wrench, start, count, rows, load, n_actuators):
    """Copy instances start … start + count − 1 of Γ and w into the block's rows (one entry per instance)."""
    for k in range(count):
        n = start + k
        for i in range(n_actuators):
            rows[i, 0, k] = gamma[n, i, 0]
            rows[i, 1, k] = gamma[n, i, 1]
        load[0, k] = wrench[n, 0]
        load[1, k] = wrench[n, 1]


@njit(cache=True, nogil=True, inline="always")
def _gram_block(rows, load, count, lanes, n_actuators):
    """Per instance: a probe that is NaN exactly where Γ or w has a non-finite entry (x·0), max|Γ|, the entries of
    ΓᵀΓ; det(ΓᵀΓ) and the kernel's total set to 0 for the pair loop to accumulate."""
    for k in range(count):
        lanes[LANE_PROBE, k] = load[0, k] * 0.0 + load[1, k] * 0.0
        lanes[LANE_SIZE, k] = 0.0
        lanes[LANE_G00, k] = 0.0
        lanes[LANE_G01, k] = 0.0
        lanes[LANE_G11, k] = 0.0
        lanes[LANE_GRAM, k] = 0.0
        lanes[LANE_TOTAL, k] = 0.0
    for i in range(n_actuators):
        for k in range(count):
            a0 = rows[i, 0, k]
            a1 = rows[i, 1, k]
            lanes[LANE_PROBE, k] += a0 * 0.0 + a1 * 0.0
            lanes[LANE_SIZE, k] = max(lanes[LANE_SIZE, k], abs(a0), abs(a1))
            lanes[LANE_G00, k] += a0 * a0
            lanes[LANE_G01, k] += a0 * a1
            lanes[LANE_G11, k] += a1 * a1


@njit(cache=True, nogil=True, inline="always")
def open_block(gamma, wrench, start, count, rows, load, lanes, n_actuators):
    """The first two steps of every kernel on instances start … start + count − 1: copy them into the block's rows
    (:func:`_load_block`) and set up their finite probe, size and ΓᵀΓ (:func:`_gram_block`)."""
    _load_block(gamma, wrench, start, count, rows, load, n_actuators)
    _gram_block(rows, load, count, lanes, n_actuators)


@njit(cache=True, nogil=True, inline="always")
def pair_rows(rows, lanes, i, j, k):
    """The rows a = Γᵢ, b = Γⱼ of primary set S = {i, j} at instance k of the block and det Γ_S (eq. 9), whose square
    is added to the instance's det(ΓᵀΓ) (Cauchy–Binet): the start of every kernel's loop over the pairs."""
    a0 = rows[i, 0, k]
    a1 = rows[i, 1, k]
    b0 = rows[j, 0, k]
    b1 = rows[j, 1, k]
    det = a0 * b1 - a1 * b0
    lanes[LANE_GRAM, k] += det * det
    return a0, a1, b0, b1, det


@njit(cache=True, nogil=True, inline="always")
def classify_block(count, rcond, lanes, codes):
    """The status code of each instance: INVALID (a non-finite entry), RESCALE (max|Γ| out of the safe range),
    SINGULAR (σ_min ≤ rcond·σ_max, by det(ΓᵀΓ) = Σ_S det Γ_S² against λ_max²) or OK."""
    for k in range(count):
        g00 = lanes[LANE_G00, k]
        g01 = lanes[LANE_G01, k]
        g11 = lanes[LANE_G11, k]
        size = lanes[LANE_SIZE, k]
        largest = 0.5 * (g00 + g11 + np.sqrt((g00 - g11) * (g00 - g11) + 4.0 * g01 * g01))
        singular = not (largest > 0.0 and lanes[LANE_GRAM, k] > rcond * rcond * largest * largest)
        rescale = size > 0.0 and not (SAFE_LOW < size < SAFE_HIGH)
        if lanes[LANE_PROBE, k] != 0.0:
            codes[k] = CODE_INVALID
        else:
            codes[k] = CODE_RESCALE if rescale else (CODE_SINGULAR if singular else CODE_OK)


@njit(cache=True, nogil=True, inline="always")
def residual_block(rows, load, count, block, lanes, codes, n_actuators):
    """τ NaN where the code is not OK; elsewhere the residuals of eq. (7), absolute and relative to the size of
    the terms, into the block's ``LANE_RESIDUAL`` and ``LANE_RELATIVE`` rows (NaN where not OK)."""
    for k in range(count):
        lanes[LANE_BALANCED0, k] = 0.0
        lanes[LANE_BALANCED1, k] = 0.0
        lanes[LANE_SIZE0, k] = 0.0
        lanes[LANE_SIZE1, k] = 0.0
    for i in range(n_actuators):
        for k in range(count):
            t = block[i, k] if codes[k] == CODE_OK else np.nan
            block[i, k] = t
            lanes[LANE_BALANCED0, k] += rows[i, 0, k] * t
            lanes[LANE_BALANCED1, k] += rows[i, 1, k] * t
            lanes[LANE_SIZE0, k] += abs(rows[i, 0, k] * t)
            lanes[LANE_SIZE1, k] += abs(rows[i, 1, k] * t)
    for k in range(count):
        w0 = load[0, k]
        w1 = load[1, k]
        worst = max(abs(lanes[LANE_BALANCED0, k] - w0), abs(lanes[LANE_BALANCED1, k] - w1))
        scale = max(abs(w0), abs(w1)) + max(lanes[LANE_SIZE0, k], lanes[LANE_SIZE1, k])
        ok = codes[k] == CODE_OK
        lanes[LANE_RESIDUAL, k] = worst if ok else np.nan
        lanes[LANE_RELATIVE, k] = (worst / scale if scale > 0.0 else worst) if ok else np.nan


@njit(cache=True, nogil=True, inline="always")
def store_block(torques, status, residual, relative, start, count, block, lanes, codes, n_actuators):
    """Copy the block's τ, codes and residuals back to instances start … start + count − 1."""
    for k in range(count):
        n = start + k
        for i in range(n_actuators):
            torques[n, i] = block[i, k]
        status[n] = codes[k]
        residual[n] = lanes[LANE_RESIDUAL, k]
        relative[n] = lanes[LANE_RELATIVE, k]


@njit(cache=True, nogil=True, inline="always")
def r_and_sigma(a0, a1, b0, b1, det):
    frobenius = a0 * a0 + a1 * a1 + b0 * b0 + b1 * b1
    squared = 0.5 * (frobenius + np.sqrt(max(frobenius * frobenius - 4.0 * det * det, 0.0)))
    return (abs(det) / squared if squared > 0.0 else 0.0), squared


def default_rcond(n_actuators: int, rcond: float | None) -> float:
    """The rank threshold of the generic path for d = 2 (:func:`~distributors.core.problem.rank_threshold`)."""
    return rank_threshold(n_actuators, 2, rcond)


def at_unit_scale(gamma: Array, wrench: Array, first: tuple, run) -> tuple:
    """The outputs ``first`` of a d = 2 kernel (τ, status, residual, relative, ...), with the instances it flagged
    as out of range (max|Γ| outside [SAFE_LOW, SAFE_HIGH]) computed again by ``run`` on Γ/s.

    s is the power of two near max|Γ|, so Γ/s is exact and τ(Γ) = τ(Γ/s)/s
    (eq. 7 is homogeneous), unless τ(Γ/s)/s leaves the float range: the
    residuals are recomputed from the τ returned and the original data.
    The usual range pays one comparison per instance.
    """
    flagged = np.flatnonzero(first[1] == CODE_RESCALE)
    if flagged.size == 0:
        return first
    size = np.abs(gamma[flagged]).reshape(flagged.size, -1).max(axis=1)
    scale = np.ldexp(1.0, -np.frexp(size)[1])
    again = run(np.ascontiguousarray(gamma[flagged] * scale[:, None, None]), np.ascontiguousarray(wrench[flagged]))
    again[0][:] = again[0] * scale[:, None]
    # τ·s may underflow (or overflow) where Γ/s is fine: the residuals are those of the τ returned, recomputed
    with np.errstate(all="ignore"):
        again[2][:], again[3][:] = equilibrium_residuals(gamma[flagged], wrench[flagged], again[0])
    for full, part in zip(first, again):
        full[flagged] = part
    first[1][first[1] == CODE_RESCALE] = CODE_SINGULAR  # not reached: Γ/s is in range
    return first


def outputs(gamma: Array) -> tuple[Array, np.ndarray, Array, Array]:
    """Empty τ (N, r), status (N,), residual and relative residual (N,) for a kernel to fill (on reused memory
    when large: :mod:`distributors.core.output_pool`)."""
    count, n_actuators = gamma.shape[:2]
    allocate = np.empty if count * n_actuators * 8 < SMALLEST else empty  # τ is the largest: one test for all four
    return allocate((count, n_actuators)), allocate(count, dtype=np.int8), allocate(count), allocate(count)


def with_messages(
    problem: ForceProblem,
    torques: Array,
    status: np.ndarray,
    residual: Array,
    relative: Array,
    singular_sets: dict[int, str] | None = None,
) -> CompiledOutput:
    """The kernel's outputs with the messages :meth:`Distributor.distribute` gives.

    Instances that :func:`~distributors.core.problem.prepare_problem` found invalid
    (non-finite Γ, w or limits) are INVALID here too. ``singular_sets`` maps an
    instance to the label (1-based, e.g. '1,3') of the primary set whose
    singularity made it SINGULAR; the others are SINGULAR for the whole Γ.
    """
    if not problem.valid.all():
        invalid = ~problem.valid
        status[invalid] = CODE_INVALID
        torques[invalid] = np.nan
        residual[invalid] = relative[invalid] = np.nan
    messages = PendingTexts(problem.size)  # the object array is built when someone reads it
    not_ok = np.flatnonzero(status != CODE_OK)  # one pass over the statuses; the rest only where they are not OK
    if not_ok.size:
        codes = status[not_ok]
        messages[not_ok[codes == CODE_INVALID]] = "non-finite entry in gamma, wrench or limits"
        messages[not_ok[codes == CODE_SINGULAR]] = "rank of gamma is below d"
    for k, label in (singular_sets or {}).items():
        if status[k] == CODE_SINGULAR:
            messages[k] = f"primary set {label} is singular"
    return CompiledOutput(torques, status, residual, relative, messages)
