"""Compiled pieces of the minimum-peak LP on daqp, one instance per call: its data, and its optimality certificate.

The LP (at unit scale, the columns τ then t): min t s.t. Γᵀτ = w, τᵢ − t ≤ 0, τᵢ + t ≥ 0, l ≤ τ ≤ u, t ≥ 0. daqp
solves it as a QP with a zero Hessian (proximal iterations), whose answer is close to a vertex but not exactly at one,
and whose multipliers are further off (gaps of 1e-6 between its peak and their bound, measured on the dual UR5). So
the answer is *polished* and *certified* here:

- the active set at daqp's answer (each constraint within :data:`ACTIVE_RTOL` of holding with equality, or broken)
  defines a vertex (τ̂, t̂): those constraints as equalities, solved by LU where they are as many as the columns;
  with one too many (daqp's answer near two vertices, or a degenerate one), each square subsystem that keeps the
  balance in turn; otherwise by least squares (free actuators, more degeneracy). The vertex replaces daqp's answer
  where it keeps every constraint (within :data:`FEASIBLE_RTOL`);
- the same system gives multipliers, Mᵀλ = e_t (the stationarity conditions), whose equality part y bounds the
  optimum from below for *any* y (weak duality, the balance alone relaxed):

      min ‖τ‖∞ over l ≤ τ ≤ u, Γᵀτ = w   ≥   g(y) = min over t ≥ T₀ of  t + yᵀw − Σᵢ |zᵢ| min(cᵢ, t),

  z = Γy, cᵢ = uᵢ where zᵢ > 0 and −lᵢ where zᵢ < 0, T₀ = max(0, maxᵢ lᵢ, maxᵢ −uᵢ) (below T₀ no τ lies in the box
  and within ±t). For each t the inner minimum over τ of −zᵀτ is −Σ |zᵢ| min(cᵢ, t); φ(t) is convex and piecewise
  linear with breakpoints cᵢ, so its minimum lies at the first breakpoint (or T₀) where its slope 1 − Σ_{cᵢ > t} |zᵢ|
  turns ≥ 0. The better of g(y) and g(−y) is the bound.

The caller accepts the answer only if its peak meets the bound within its tolerance, and the answer passes every
check the pipeline makes: an optimum certified from the data, however daqp got there.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.linear_algebra import cholesky_in_place, cholesky_substitute
from distributors.kernels.warmup import EVERYTHING, Scope, read_only, warm_up

DAQP_INFINITY = 1e30
"""daqp's infinite bound (as in :mod:`distributors.backends.daqp`)."""

ACTIVE_RTOL = 1e-5
"""A constraint is active at daqp's answer where it holds with equality within this, relative to the peak t, or is
broken (daqp's proximal LP leaves its answer up to about 1e-6 of t off a vertex). Too wide a net only makes the active
set degenerate, which least squares takes; the polished vertex and its bound are checked either way."""

FEASIBLE_RTOL = 1e-10
"""The polished vertex replaces daqp's answer where it keeps every constraint within this, relative to its peak (ten
times tighter than the checks every answer then passes, 1e-9)."""


@njit(cache=True, nogil=True, inline="always")
def fill_peak_lp(gamma, wrench, lower, upper, gamma_scale, wrench_scale, constraints, high, low):
    """daqp's data at unit scale: the balance rows (Γ/a)ᵀ into ``constraints[:d, :r]`` (the rows ±τᵢ − t are
    the caller's, made once), the limits l·a/b, u·a/b as τ's simple bounds and w/b as the balance rows' bounds."""
    n_actuators, task_dim = gamma.shape
    torque_scale = wrench_scale / gamma_scale
    for j in range(task_dim):
        for i in range(n_actuators):
            constraints[j, i] = gamma[i, j] / gamma_scale
        high[n_actuators + 1 + j] = low[n_actuators + 1 + j] = wrench[j] / wrench_scale
    for i in range(n_actuators):
        high[i] = min(upper[i] / torque_scale, DAQP_INFINITY)
        low[i] = max(lower[i] / torque_scale, -DAQP_INFINITY)


@njit(cache=True, nogil=True)
def peak_dual_bound(gamma, wrench, lower, upper, y):
    """g(y), the lower bound on the least peak of the module docstring (−inf where φ is unbounded below: y too large
    along the limits that are infinite)."""
    z = gamma @ y
    return _bound(z, float(np.dot(wrench, y)), lower, upper, False)


@njit(cache=True, nogil=True)
def _bound(z, balance, lower, upper, flip):
    """g at z = Γy and balance = yᵀw (``flip``: at −y), walking φ's breakpoints in increasing order by selection (r
    is small; nothing is allocated)."""
    n_actuators = z.shape[0]
    floor = 0.0
    total = 0.0
    for i in range(n_actuators):
        floor = max(floor, lower[i], -upper[i])
        total += abs(z[i])
    sign = -1.0 if flip else 1.0
    remaining = total  # Σ |zᵢ| over cᵢ > t: the slope of φ is 1 − remaining
    t = floor
    last = -np.inf  # the breakpoints at or below ``last`` are behind
    while True:
        # the next breakpoint above ``last`` (ties taken together), skipping those at or below the floor first
        following = np.inf
        for i in range(n_actuators):
            c = upper[i] if sign * z[i] > 0.0 else -lower[i]
            if c > last and c < following:
                following = c
        if following <= floor:
            for i in range(n_actuators):
                c = upper[i] if sign * z[i] > 0.0 else -lower[i]
                if c > last and c <= following:
                    remaining -= abs(z[i])
            last = following
            continue
        if 1.0 - remaining >= 0.0:
            break
        if not np.isfinite(following):
            return -np.inf
        t = following
        for i in range(n_actuators):
            c = upper[i] if sign * z[i] > 0.0 else -lower[i]
            if c > last and c <= following:
                remaining -= abs(z[i])
        last = following
    value = t + sign * balance
    for i in range(n_actuators):
        c = upper[i] if sign * z[i] > 0.0 else -lower[i]
        value -= abs(z[i]) * min(c, t)
    return value


PIVOT_RTOL = 1e-12
"""A pivot below this times the matrix's largest entry counts as singular: the square solve gives way to least squares."""


@njit(cache=True, nogil=True)
def _square_solves(matrix, rhs, cost, vertex, multipliers, pivots, work):
    """M x = rhs into ``vertex`` and Mᵀ λ = cost into ``multipliers``, from one LU factorisation of the square
    ``matrix`` with partial pivoting (overwritten; ``pivots`` and ``work`` are buffers of its size); False where a
    pivot is singular (:data:`PIVOT_RTOL`)."""
    size = matrix.shape[0]
    largest = 0.0
    for i in range(size):
        for j in range(size):
            largest = max(largest, abs(matrix[i, j]))
    for k in range(size):
        pivots[k] = k
    for k in range(size):
        best = k
        for i in range(k + 1, size):
            if abs(matrix[i, k]) > abs(matrix[best, k]):
                best = i
        if not abs(matrix[best, k]) > PIVOT_RTOL * largest:
            return False
        if best != k:
            for j in range(size):
                matrix[k, j], matrix[best, j] = matrix[best, j], matrix[k, j]
            pivots[k], pivots[best] = pivots[best], pivots[k]
        for i in range(k + 1, size):
            matrix[i, k] /= matrix[k, k]
            for j in range(k + 1, size):
                matrix[i, j] -= matrix[i, k] * matrix[k, j]
    # P M = L U: M x = b  →  L U x = P b
    for i in range(size):
        vertex[i] = rhs[pivots[i]]
    for i in range(size):
        for j in range(i):
            vertex[i] -= matrix[i, j] * vertex[j]
    for i in range(size - 1, -1, -1):
        for j in range(i + 1, size):
            vertex[i] -= matrix[i, j] * vertex[j]
        vertex[i] /= matrix[i, i]
    # Mᵀ λ = c  →  Uᵀ Lᵀ (P λ) = c
    for i in range(size):
        work[i] = cost[i]
    for i in range(size):
        for j in range(i):
            work[i] -= matrix[j, i] * work[j]
        work[i] /= matrix[i, i]
    for i in range(size - 1, -1, -1):
        for j in range(i + 1, size):
            work[i] -= matrix[j, i] * work[j]
    for i in range(size):
        multipliers[pivots[i]] = work[i]
    return True


RIDGE = 1e-13
"""δ of the normal equations, relative to their trace/size: keeps a rank-deficient Gram matrix factorisable."""


@njit(cache=True, nogil=True)
def _least_squares(matrix, rhs, out):
    """The least-squares solution of ``matrix`` x = ``rhs`` (rows ≥ columns), or its least-norm one (rows < columns),
    by the normal equations with a small ridge (:data:`RIDGE`) and Cholesky, into ``out``; False where the
    factorisation fails. The answer only has to be good: the certificate checks whatever it gives."""
    rows, columns = matrix.shape
    tall = rows >= columns
    size = columns if tall else rows
    gram = np.empty((size, size))
    for i in range(size):
        for j in range(i + 1):
            total = 0.0
            if tall:
                for k in range(rows):
                    total += matrix[k, i] * matrix[k, j]
            else:
                for k in range(columns):
                    total += matrix[i, k] * matrix[j, k]
            gram[i, j] = gram[j, i] = total
    trace = 0.0
    for i in range(size):
        trace += gram[i, i]
    if not trace > 0.0:
        return False
    shift = -RIDGE * trace / size  # cholesky_in_place factors gram − shift·I
    if not cholesky_in_place(gram, size, shift):
        return False
    if tall:
        projected = np.zeros(columns)
        for i in range(columns):
            for k in range(rows):
                projected[i] += matrix[k, i] * rhs[k]
        cholesky_substitute(gram, projected, out)
        return True
    dual = np.empty(rows)
    cholesky_substitute(gram, rhs, dual)
    for i in range(columns):
        total = 0.0
        for k in range(rows):
            total += matrix[k, i] * dual[k]
        out[i] = total
    return True


@njit(cache=True, nogil=True)
def peak_lp_layout(n_actuators, task_dim):
    """Sizes of the workspace :func:`certify_peak_lp` takes: (float count, integer count)."""
    columns, most = n_actuators + 1, task_dim + 2 * n_actuators
    floats = n_actuators * task_dim + task_dim + 3 * n_actuators + most * columns + most + columns * columns
    return floats + 5 * columns + most, columns


@njit(cache=True, nogil=True)
def certify_peak_lp(gamma, wrench, lower, upper, gamma_scale, wrench_scale, answer, torques, space, pivots):
    """Polish daqp's ``answer`` (τ, t) at unit scale (Γ/a, w/b, l·a/b, u·a/b, from Γ, w and the limits given here
    with the scales a and b) and bound its optimum (module docstring): τ at unit scale (polished, or daqp's) into
    ``torques``; returns (its peak, the dual bound g). ``space`` and ``pivots`` are the workspace of
    :func:`peak_lp_layout`, kept by the caller, so that a call allocates nothing but in degenerate cases."""
    n_actuators, task_dim = gamma.shape
    columns, most = n_actuators + 1, task_dim + 2 * n_actuators
    torque_scale = wrench_scale / gamma_scale
    at = 0
    scaled = space[at : at + n_actuators * task_dim].reshape((n_actuators, task_dim))
    at += n_actuators * task_dim
    load = space[at : at + task_dim]
    at += task_dim
    low, high = space[at : at + n_actuators], space[at + n_actuators : at + 2 * n_actuators]
    z = space[at + 2 * n_actuators : at + 3 * n_actuators]
    at += 3 * n_actuators
    active = space[at : at + most * columns].reshape((most, columns))
    at += most * columns
    rhs = space[at : at + most]
    at += most
    factor = space[at : at + columns * columns].reshape((columns, columns))
    at += columns * columns
    cost, work = space[at : at + columns], space[at + columns : at + 2 * columns]
    vertex = space[at + 2 * columns : at + 3 * columns]
    reduced, reduced_multipliers = space[at + 3 * columns : at + 4 * columns], space[at + 4 * columns : at + 5 * columns]
    at += 5 * columns
    multipliers = space[at : at + most]
    for i in range(n_actuators):
        for j in range(task_dim):
            scaled[i, j] = gamma[i, j] / gamma_scale
        low[i], high[i] = lower[i] / torque_scale, upper[i] / torque_scale
    for j in range(task_dim):
        load[j] = wrench[j] / wrench_scale
    rows = _active_rows(scaled, load, low, high, answer, active, rhs)
    for k in range(columns):
        cost[k] = 0.0
    cost[n_actuators] = 1.0
    solved = False
    if rows == columns:
        for i in range(rows):
            for k in range(columns):
                factor[i, k] = active[i, k]
        solved = _square_solves(factor, rhs[:rows], cost, vertex, multipliers[:rows], pivots, work)
    keeps = solved and _keeps(scaled, load, low, high, vertex)
    if not keeps and rows == columns + 1:  # one constraint too many: daqp's answer near two vertices, or degenerate
        for dropped in range(task_dim, rows):  # the balance rows always stay
            kept = 0
            for i in range(rows):
                if i != dropped:
                    for k in range(columns):
                        factor[kept, k] = active[i, k]
                    reduced[kept] = rhs[i]
                    kept += 1
            if _square_solves(factor, reduced, cost, vertex, reduced_multipliers, pivots, work) and _keeps(
                scaled, load, low, high, vertex
            ):
                kept = 0
                for i in range(rows):
                    multipliers[i] = 0.0 if i == dropped else reduced_multipliers[kept]
                    kept += i != dropped
                solved = keeps = True
                break
    if not solved:  # a degenerate vertex (more active constraints than columns) or free actuators (fewer: a released arm's)
        matrix = np.ascontiguousarray(active[:rows])
        transposed = np.ascontiguousarray(matrix.T)
        if not (_least_squares(matrix, rhs[:rows], vertex) and _least_squares(transposed, cost, multipliers[:rows])):
            vertex[:] = np.linalg.lstsq(matrix, rhs[:rows].copy())[0]
            multipliers[:rows] = np.linalg.lstsq(transposed, cost.copy())[0]
        keeps = _keeps(scaled, load, low, high, vertex)
        if not keeps and rows != columns:  # the normal equations' rounding: the vertex once more by an SVD
            vertex[:] = np.linalg.lstsq(matrix, rhs[:rows].copy())[0]
            keeps = _keeps(scaled, load, low, high, vertex)
    chosen = vertex if keeps else answer
    peak = 0.0
    for i in range(n_actuators):
        torques[i] = chosen[i]
        peak = max(peak, abs(chosen[i]))
    balance = 0.0
    for j in range(task_dim):
        balance += multipliers[j] * load[j]
    for i in range(n_actuators):
        total = 0.0
        for j in range(task_dim):
            total += scaled[i, j] * multipliers[j]
        z[i] = total
    bound = max(_bound(z, balance, low, high, False), _bound(z, balance, low, high, True))
    return peak, bound


@njit(cache=True, nogil=True)
def _active_rows(gamma, wrench, lower, upper, answer, active, rhs):
    """The constraints active at ``answer`` (within :data:`ACTIVE_RTOL` of its peak) as rows of ``active`` and
    ``rhs``: the balance Γᵀτ = w, τᵢ ∓ t = 0 at the peak, τᵢ at a limit; returns their count."""
    n_actuators, task_dim = gamma.shape
    t = answer[n_actuators]
    tolerance = ACTIVE_RTOL * (t if t > 0.0 else 1.0)
    active[:, :] = 0.0
    for j in range(task_dim):
        for i in range(n_actuators):
            active[j, i] = gamma[i, j]
        rhs[j] = wrench[j]
    row = task_dim
    for i in range(n_actuators):
        tau = answer[i]
        # one-sided: a constraint that daqp's answer breaks (by its tolerance) is active too
        if tau >= t - tolerance:  # τᵢ − t = 0
            active[row, i], active[row, n_actuators], rhs[row] = 1.0, -1.0, 0.0
            row += 1
        elif tau <= -t + tolerance:  # τᵢ + t = 0
            active[row, i], active[row, n_actuators], rhs[row] = 1.0, 1.0, 0.0
            row += 1
        if np.isfinite(upper[i]) and tau >= upper[i] - tolerance:
            active[row, i], rhs[row] = 1.0, upper[i]
            row += 1
        elif np.isfinite(lower[i]) and tau <= lower[i] + tolerance:
            active[row, i], rhs[row] = 1.0, lower[i]
            row += 1
    return row


@njit(cache=True, nogil=True)
def _keeps(gamma, wrench, lower, upper, vertex):
    """Whether the polished ``vertex`` keeps every constraint within :data:`FEASIBLE_RTOL` of its peak."""
    n_actuators, task_dim = gamma.shape
    peak = vertex[n_actuators]
    if not np.isfinite(peak):
        return False
    slack = FEASIBLE_RTOL * max(abs(peak), 1e-300)
    for i in range(n_actuators):
        tau = vertex[i]
        if not (abs(tau) <= peak + slack and tau <= upper[i] + slack and tau >= lower[i] - slack):
            return False
    for j in range(task_dim):
        balanced = 0.0
        size = abs(wrench[j])
        for i in range(n_actuators):
            balanced += gamma[i, j] * vertex[i]
            size += abs(gamma[i, j] * vertex[i])
        if not abs(balanced - wrench[j]) <= FEASIBLE_RTOL * max(size, 1e-300):
            return False
    return True


@warm_up
def _compile_peak_lp(scope: Scope = EVERYTHING) -> None:
    """The signatures of the prepared call: writeable Γ, w and buffers, read-only limits (its ``InstanceLimits``)."""
    if not scope.prepared_calls:
        return
    gamma = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    wrench = np.array([1.0, 2.0, 3.0])
    lower, upper = read_only(np.full(4, -5.0), np.full(4, 5.0))
    constraints = np.zeros((3 + 8, 5))
    high, low = np.zeros(5 + 3 + 8), np.zeros(5 + 3 + 8)
    fill_peak_lp(gamma, wrench, lower, upper, 1.0, 1.0, constraints, high, low)
    floats, integers = peak_lp_layout(4, 3)
    space, pivots, torques = np.zeros(floats), np.zeros(integers, dtype=np.int64), np.empty(4)
    for answer in ([-0.5, 0.5, 1.5, 1.5, 1.5], [0.0, 0.5, 1.5, 1.5, 1.5]):  # a vertex, and one with a free actuator
        certify_peak_lp(gamma, wrench, lower, upper, 1.0, 1.0, np.array(answer), torques, space, pivots)
    peak_dual_bound(gamma, wrench, np.full(4, -5.0), np.full(4, 5.0), np.ones(3))
