"""Tension distributors that pick a centre of the feasible set, and the smooth min-max: continuous along paths.

The tensions that balance w within the bounds form the polytope
P = {τ : Γᵀτ = w, l ≤ τ ≤ u} (eq. 7 of Kumar & Gardner 1990), of dimension
r − d. Methods that pick a point of P by a rule that moves continuously with
Γ and w give tensions without jumps:

- :class:`Barycentre` — the centroid of P when r − d ≤ 2 (Gouttefarde, Lamaury,
  Reichert & Bruckmann 2015 for r = d + 2; the midpoint of a segment for
  r = d + 1);
- :class:`AnalyticCentre` — the maximiser of Σᵢ log(τᵢ − lᵢ) + log(uᵢ − τᵢ) on P;
- :class:`PNorm` — the minimiser of ‖τ‖_p on P: for large p, a smooth
  approximation of the minimum peak.

The last two are solved by Newton's method on the log barrier, from a strictly
feasible start (Boyd & Vandenberghe, Convex Optimization, §10.2 and §11.3): the
centrings per instance in compiled code (:mod:`distributors.kernels.tension.barrier`), or
for the whole batch at once in numpy (``kernel="generic"``, the reference). Instances they cannot solve are settled like those of
:mod:`distributors.methods.tension.closed_forms`: ``INFEASIBLE`` where a zonotope facet proves it.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
import numpy.typing as npt

from distributors.core.capabilities import Guarantees, Needs, Performance
from distributors.core.distributor import Capabilities
from distributors.core.problem import Array, ForceProblem
from distributors.kernels import validated_kernel
from distributors.kernels.tension.barrier import centre_compiled
from distributors.kernels.tension.polygon import polygon_centroids
from distributors.methods.tension.closed_forms import BoundedMethod, closed_form


def null_space(gamma: Array) -> Array:
    """An orthonormal basis of the null space of Γᵀ per instance, shape (N, r, r − d) (Γ of full rank d)."""
    task_dim = gamma.shape[2]
    _, _, rows = np.linalg.svd(np.swapaxes(gamma, 1, 2), full_matrices=True)
    return np.swapaxes(rows[:, task_dim:, :], 1, 2)


def _polygon_centroid(vertices: Array, usable: npt.NDArray[np.bool_]) -> tuple[Array, npt.NDArray[np.bool_]]:
    """Area centroid of the convex polygon whose vertices (N, P, 2) are the ``usable`` ones, and where one exists."""
    count = usable.sum(axis=1)
    weights = np.where(usable, 1.0, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = (np.where(usable[..., None], vertices, 0.0)).sum(axis=1) / count[:, None]
    offset = vertices - mean[:, None, :]
    angle = np.where(usable, np.arctan2(offset[..., 1], offset[..., 0]), np.inf)
    order = np.argsort(angle, axis=1)
    ring = np.take_along_axis(offset, order[..., None], axis=1)
    kept = np.take_along_axis(weights, order, axis=1) > 0
    ring = np.where(kept[..., None], ring, ring[:, :1, :])  # unused slots repeat the first vertex: no area
    following = np.roll(ring, -1, axis=1)
    cross = ring[..., 0] * following[..., 1] - following[..., 0] * ring[..., 1]
    area = 0.5 * cross.sum(axis=1)
    moment = ((ring + following) * cross[..., None]).sum(axis=1)
    extent = np.abs(offset).max(axis=(1, 2), initial=0.0, where=usable[..., None])
    flat = ~(np.abs(area) > 1e-12 * np.maximum(extent, 1e-300) ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        centre = mean + np.where(flat[:, None], 0.0, moment / (6.0 * area[:, None]))
    return centre, count > 0


class Barycentre(BoundedMethod):
    """The centroid of the feasible tensions P = {τ : Γᵀτ = w, l ≤ τ ≤ u}, for r − d ≤ 2.

    With N an orthonormal null-space basis of Γᵀ and τ₀ the minimum-norm
    tensions, P = {τ₀ + Nz : l ≤ τ₀ + Nz ≤ u}. For r = d + 2 it is a convex
    polygon in z: its vertices are the intersections of pairs of the 2r
    bounding lines that satisfy every bound, and the answer is its area
    centroid (Gouttefarde et al. 2015). For r = d + 1 it is a segment and the
    answer its midpoint. A degenerate polygon (one point or a segment) gives
    the mean of its vertices. The centroid moves continuously with Γ and w.
    Registered as ``cable-barycentre``.

    Reference: M. Gouttefarde, J. Lamaury, C. Reichert, T. Bruckmann, "A
    versatile tension distribution algorithm for n-DOF parallel robots driven
    by n + 2 cables", IEEE Transactions on Robotics 31(6), 2015.

    Parameters
    ----------
    kernel : {'auto', 'compiled', 'generic'}
        'generic' finds the polygon's vertices and centroid in numpy for the whole batch (the reference); the
        others per instance in compiled code (:mod:`distributors.kernels.tension.polygon`), the same to round-off.
    """

    capabilities = Capabilities(
        needs=Needs(needs_bounds=True, max_redundancy=2),
        guarantees=Guarantees(honours_limits=True, balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        performance=Performance(cost="batch"),
        family="tension distribution",
    )

    def __init__(self, *, kernel: str = "auto", rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        self.kernel = validated_kernel(kernel)

    def _tensions(self, problem: ForceProblem) -> tuple[Array, npt.NDArray[np.object_]]:
        compiled = self.kernel != "generic"
        tensions = barycentres(problem.gamma, problem.wrench, problem.lower, problem.upper, compiled=compiled)
        return tensions, np.full(problem.size, "the feasible set is empty", dtype=object)


def barycentres(
    gamma: Array, wrench: Array, lower: Array, upper: Array, basis: Array | None = None, compiled: bool = True
) -> Array:
    """The centroid of {τ : Γᵀτ = w, l ≤ τ ≤ u} per instance for r − d ≤ 2 (NaN where it is empty); see :class:`Barycentre`.

    ``compiled``: for r − d = 2 the polygon's vertices and centroid per instance in compiled code
    (:mod:`distributors.kernels.tension.polygon`, the same rules and tolerances); False, in numpy here: the reference.
    """
    start = closed_form(gamma, wrench, np.zeros_like(lower))
    if gamma.shape[1] == gamma.shape[2]:
        return start
    basis = null_space(gamma) if basis is None else basis
    normals = np.concatenate([basis, -basis], axis=1)  # (N, 2r, k)
    offsets = np.concatenate([upper - start, start - lower], axis=1)  # normals · z ≤ offsets
    # each bounding line's own tolerance: its bound, or the minimum-norm answer's size (scale-free, and a huge bound on
    # one cable does not loosen another's)
    size = np.abs(start).max(axis=1, keepdims=True)
    tolerance = 1e-9 * np.maximum(np.abs(np.concatenate([upper, lower], axis=1)), size)  # (N, 2r), as ``offsets``
    if basis.shape[2] == 1:
        column, bound = normals[..., 0], offsets
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = bound / column
        top = np.where(column > 1e-14, ratio, np.inf).min(axis=1)
        bottom = np.where(column < -1e-14, ratio, -np.inf).max(axis=1)
        still = (np.abs(column) <= 1e-14) & (bound < -tolerance)
        z = np.where((bottom <= top) & ~still.any(axis=1), 0.5 * (bottom + top), np.nan)
        return start + basis[..., 0] * z[:, None]
    if compiled:
        centroid, found = polygon_centroids(normals, offsets, tolerance)
        tensions = start + np.einsum("nrk,nk->nr", basis, centroid)
        tensions[~found] = np.nan
        return tensions
    pairs = np.array(list(combinations(range(normals.shape[1]), 2)), dtype=np.intp)
    matrices = np.stack([normals[:, pairs[:, 0], :], normals[:, pairs[:, 1], :]], axis=2)  # (N, P, 2, 2)
    rhs = np.stack([offsets[:, pairs[:, 0]], offsets[:, pairs[:, 1]]], axis=2)
    det = matrices[..., 0, 0] * matrices[..., 1, 1] - matrices[..., 0, 1] * matrices[..., 1, 0]
    solvable = np.abs(det) > 1e-12
    safe = np.where(solvable, det, 1.0)
    vertices = np.stack(
        [
            (rhs[..., 0] * matrices[..., 1, 1] - rhs[..., 1] * matrices[..., 0, 1]) / safe,
            (matrices[..., 0, 0] * rhs[..., 1] - matrices[..., 1, 0] * rhs[..., 0]) / safe,
        ],
        axis=-1,
    )
    slack = offsets[:, None, :] - np.einsum("nkc,npc->npk", normals, vertices)
    usable = solvable & (slack >= -tolerance[:, None, :]).all(axis=2)
    centroid, found = _polygon_centroid(vertices, usable)
    tensions = start + np.einsum("nrk,nk->nr", basis, centroid)
    tensions[~found] = np.nan
    return tensions


NEWTON_ITERATIONS = 50
"""Newton steps per centring before an instance counts as unsolved."""

HOMOTOPY_STEPS = 40
"""Rounds of shrinking the relaxed bounds towards the true ones before an instance counts as unsolved."""


def _objective(x: Array, lower: Array, upper: Array, weight: float, power: float | None) -> Array:
    """weight·Σ|xᵢ|^p/p − Σ log(xᵢ − lᵢ) − Σ log(uᵢ − xᵢ) per instance (+inf outside the bounds)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        value = -(np.log(x - lower) + np.log(upper - x)).sum(axis=1)
    value = np.where(np.isnan(value), np.inf, value)
    if power is not None and weight > 0:
        value = value + weight * (np.abs(x) ** power).sum(axis=1) / power
    return value


def _barrier_terms(x: Array, lower: Array, upper: Array, weight: float, power: float | None):
    """Gradient and diagonal Hessian of :func:`_objective`."""
    below, above = x - lower, upper - x
    gradient = -1.0 / below + 1.0 / above
    hessian = 1.0 / below**2 + 1.0 / above**2
    if power is not None and weight > 0:
        magnitude = np.abs(x)
        gradient = gradient + weight * np.sign(x) * magnitude ** (power - 1)
        hessian = hessian + weight * (power - 1) * magnitude ** (power - 2)
    return gradient, hessian


def _solve_small(matrices: Array, rhs: Array) -> Array:
    """Batched solves of the d × d KKT matrices; by pseudo-inverse where one is singular (its step then fails honestly)."""
    try:
        return np.linalg.solve(matrices, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        with np.errstate(invalid="ignore", over="ignore"):
            return np.einsum("nde,ne->nd", np.linalg.pinv(np.nan_to_num(matrices, nan=0.0, posinf=0.0, neginf=0.0)), rhs)


def centre(
    gamma: Array,
    wrench: Array,
    lower: Array,
    upper: Array,
    x: Array,
    weight: float = 0.0,
    power: float | None = None,
    basis: Array | None = None,
    compiled: bool = True,
) -> tuple[Array, npt.NDArray[np.bool_]]:
    """Minimise :func:`_objective` s.t. Γᵀx = w, from x strictly inside the bounds with Γᵀx = w.

    Newton's method with equality constraints (Boyd & Vandenberghe §10.2),
    eliminated through an orthonormal basis N of the null space of Γᵀ: each
    step is Nz with (NᵀHN)z = −Nᵀ∇ (H the diagonal Hessian), so Γᵀx = w holds
    throughout (a last correction removes its round-off drift); it is
    shortened to stay strictly inside the bounds, and backtracks on the
    objective (Armijo) until the squared decrement is below 1e-6, where full
    steps converge quadratically. Returns x (a new array) and where the squared Newton
    decrement fell below 1e-18 · max(1, weight) or 1e-15 of the objective.
    ``compiled``: the iterations run per instance in :func:`~distributors.kernels.tension.barrier.centre_compiled`
    (the same method, 5–10× faster); False runs them here, on the whole batch at once: the reference.
    """
    # steps Nz keep Γᵀx = w; the reduced Hessian NᵀHN has no H⁻¹ to lose digits in
    basis = null_space(gamma) if basis is None else basis
    if compiled:
        x, done = centre_compiled(basis, lower, upper, x, weight, power, NEWTON_ITERATIONS)
    else:
        x, done = _centre_batched(basis, lower, upper, x, weight, power)
    # the steps keep Γᵀx = w up to round-off that grows with the Hessian's range: remove it (a change of that size)
    x = x + closed_form(gamma, wrench - np.einsum("nrd,nr->nd", gamma, x), np.zeros_like(x))
    return x, done


def _centre_batched(
    basis: Array, lower: Array, upper: Array, x: Array, weight: float, power: float | None
) -> tuple[Array, npt.NDArray[np.bool_]]:
    """The Newton iterations of :func:`centre` on the whole batch at once (before its equilibrium correction)."""
    x = x.copy()
    done = np.zeros(x.shape[0], dtype=bool)
    work = np.arange(x.shape[0])
    for _ in range(NEWTON_ITERATIONS):
        if work.size == 0:
            break
        lo, up, xs, kernel = lower[work], upper[work], x[work], basis[work]
        gradient, hessian = _barrier_terms(xs, lo, up, weight, power)
        transposed = np.swapaxes(kernel, 1, 2)  # batched matmul: much faster than a three-operand einsum here
        reduced = transposed @ (hessian[..., None] * kernel)
        direction = _solve_small(reduced, -(transposed @ gradient[..., None])[..., 0])
        step = (kernel @ direction[..., None])[..., 0]
        slope = (gradient * step).sum(axis=1)
        decrement = (step**2 * hessian).sum(axis=1)
        before = _objective(xs, lo, up, weight, power)
        # judged relative to the objective: round-off grows with the weight, and the p-th power is flat near its
        # minimum, where Newton's method converges only linearly in the directions that hardly change it
        converged = decrement <= np.maximum(1e-18 * max(1.0, weight), 1e-15 * np.abs(before))
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(step < 0, (xs - lo) / -step, np.where(step > 0, (up - xs) / step, np.inf))
        length = np.minimum(1.0, 0.99 * room.min(axis=1))
        # close to the answer the decrease is below the objective's round-off, and the full step is taken
        near = decrement <= max(1e-6, 1e-10 * weight)
        for _ in range(30):
            after = _objective(xs + length[:, None] * step, lo, up, weight, power)
            short = ~(after <= before + 0.01 * length * np.minimum(slope, 0.0)) & (length > 1e-14) & ~near
            if not short.any():
                break
            length = np.where(short, 0.5 * length, length)
        moving = ~converged
        x[work[moving]] = xs[moving] + length[moving, None] * step[moving]
        done[work[converged]] = True
        work = work[moving & (length > 1e-14)]
    return x, done


def _scaled(problem: ForceProblem) -> tuple[Array, Array, Array, Array, Array]:
    """Bounds, wrench and the per-instance scale σ = max|bound|, so that the unknowns are x = τ/σ."""
    sigma = np.maximum(np.abs(problem.lower), np.abs(problem.upper)).max(axis=1)
    sigma = np.where(sigma > 0, sigma, 1.0)
    return problem.lower / sigma[:, None], problem.upper / sigma[:, None], problem.wrench / sigma[:, None], sigma, problem.gamma


def interior_centres(
    gamma: Array, wrench: Array, lower: Array, upper: Array, basis: Array | None = None, compiled: bool = True
) -> tuple[Array, npt.NDArray[np.bool_]]:
    """The analytic centres of {x : Γᵀx = w, l ≤ x ≤ u}, by shrinking relaxed bounds onto the true ones.

    For r − d ≤ 2 the start is the centroid of P (:func:`barycentres`),
    strictly inside it, with δ = 0. Otherwise (or where P is too thin for the
    centroid to be strictly inside), the minimum-norm x₀ balances w; it is strictly inside the bounds relaxed
    by δ₀ (its largest violation plus a tenth of the widest interval). Each
    round centres x in [l − δ, u + δ] (:func:`centre`, from a feasible start),
    then lowers δ by 0.9 of the centre's smallest slack m, or to 0 once δ < 0.9m
    — so x stays strictly inside. At δ = 0 the last centring gives the answer.
    Where the bounds cannot be reached (no interior, or infeasible), δ stalls
    and the instance is reported as not found. ``compiled`` as in :func:`centre`.
    """
    basis = null_space(gamma) if basis is None else basis
    width = (upper - lower).max(axis=1)
    x = closed_form(gamma, wrench, np.zeros_like(lower))
    relax = np.maximum(np.maximum(lower - x, x - upper).max(axis=1), 0.0) + 0.1 * np.maximum(width, 1e-300)
    if gamma.shape[1] - gamma.shape[2] <= 2:  # the centroid of P is strictly inside it wherever P has an interior
        with np.errstate(invalid="ignore"):
            centroid = barycentres(gamma, wrench, lower, upper, basis, compiled)
            inside = (np.minimum(centroid - lower, upper - centroid).min(axis=1) > 1e-9 * width) & np.isfinite(centroid).all(axis=1)
        x[inside], relax[inside] = centroid[inside], 0.0
    found = np.zeros(x.shape[0], dtype=bool)
    work = np.flatnonzero((upper > lower).all(axis=1))
    for _ in range(HOMOTOPY_STEPS):
        if work.size == 0:
            break
        shift = relax[work, None]
        x[work], centred = centre(
            gamma[work], wrench[work], lower[work] - shift, upper[work] + shift, x[work], basis=basis[work], compiled=compiled
        )
        finished = centred & (relax[work] == 0.0)
        found[work[finished]] = True
        slack = np.minimum(x[work] - lower[work] + shift, upper[work] + shift - x[work]).min(axis=1)
        relax[work] = np.where(relax[work] < 0.9 * slack, 0.0, relax[work] - 0.9 * slack)
        stalled = ~(slack > 1e-12 * width[work])
        work = work[~finished & ~stalled]
    return x, found


def analytic_centres(problem: ForceProblem, compiled: bool = True) -> tuple[Array, npt.NDArray[np.bool_]]:
    """The analytic centre of P per instance (scaled back to τ), and where it was found (``compiled``: see :func:`centre`)."""
    lower, upper, wrench, sigma, gamma = _scaled(problem)
    x, found = interior_centres(gamma, wrench, lower, upper, compiled=compiled)
    return x * sigma[:, None], found


class AnalyticCentre(BoundedMethod):
    """The analytic centre of the feasible tensions: max Σᵢ log(τᵢ − lᵢ) + log(uᵢ − τᵢ) s.t. Γᵀτ = w.

    The point of P farthest from its faces in the sense of the log barrier:
    unique, strictly inside the bounds, and smooth in Γ and w wherever P has
    an interior. Solved for the whole batch by Newton's method from a
    strictly feasible start (:func:`interior_centres`). Instances where P has no interior (a bound touched by
    every feasible τ) fail with that reason. Registered as ``analytic-centre``.

    Parameters
    ----------
    kernel : {'auto', 'compiled', 'generic'}
        'generic' runs the Newton iterations in numpy on the whole batch (the reference); the others per
        instance in compiled code (:mod:`distributors.kernels.tension.barrier`), with the same answers to round-off.
    """

    # tens of Newton steps per instance, compiled: about 17 µs (analytic centre) and 40 µs (p-norm) per instance on
    # cable-robot-grid (the numpy batch: 18 and 78 µs, run interleaved with it)
    capabilities = Capabilities(
        needs=Needs(needs_bounds=True),
        guarantees=Guarantees(honours_limits=True, balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        family="tension distribution",
    )
    certify_first = True

    def __init__(self, *, kernel: str = "auto", rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        self.kernel = validated_kernel(kernel)

    def _tensions(self, problem: ForceProblem) -> tuple[Array, npt.NDArray[np.object_]]:
        tensions, done = analytic_centres(problem, compiled=self.kernel != "generic")
        tensions[~done] = np.nan
        return tensions, np.full(problem.size, "no strictly feasible tension was found (Newton did not converge)", dtype=object)


WEIGHT_GROWTH = 100.0
"""The barrier method's t grows by this factor per centring (Boyd & Vandenberghe §11.3.1: μ from 10 to 100 works)."""

GAP_ACCEPTED = 1e-6
"""p-norm: an answer whose last converged centring has a larger relative duality gap than this counts as unsolved."""


class PNorm(BoundedMethod):
    """min ‖τ‖_p s.t. Γᵀτ = w and l ≤ τ ≤ u: for large p, a smooth approximation of the minimum peak.

    Since ‖τ‖∞ ≤ ‖τ‖_p ≤ r^{1/p}‖τ‖∞, its peak is within a factor r^{1/p} of
    the min-max peak (1.23 for r = 8, p = 10). The problem is strictly convex
    for p > 1, so the answer is unique and continuous in Γ and w. Solved by
    the barrier method (Boyd & Vandenberghe §11.3): from the analytic centre,
    centrings of t·Σ|τᵢ/s|^p/p + barrier for t growing by :data:`WEIGHT_GROWTH` until the
    duality gap 2r/t is below 1e-8 of the objective (s the centre's peak).
    Where a late centring does not converge (the barrier's Hessian spans
    many decades), the answer is the last centred point if its relative gap
    is at most :data:`GAP_ACCEPTED`; it is feasible and balanced either way,
    and checked so.
    Registered as ``p-norm``.

    Parameters
    ----------
    p : float
        The norm's exponent, > 1 (default 10).
    kernel : {'auto', 'compiled', 'generic'}
        As for :class:`AnalyticCentre`.
    """

    # tens of Newton steps per instance, compiled: about 17 µs (analytic centre) and 40 µs (p-norm) per instance on
    # cable-robot-grid (the numpy batch: 18 and 78 µs, run interleaved with it)
    capabilities = Capabilities(
        needs=Needs(needs_bounds=True),
        guarantees=Guarantees(honours_limits=True, balances_wrench=True, deterministic=True, unique_solution=True, complete=True),
        family="tension distribution",
    )
    certify_first = True

    def __init__(self, p: float = 10.0, *, kernel: str = "auto", rcond: float | None = None) -> None:
        super().__init__(rcond=rcond)
        self.kernel = validated_kernel(kernel)
        if isinstance(p, bool) or not isinstance(p, int | float) or not (np.isfinite(p) and p > 1):
            raise ValueError(f"p must be a finite number > 1; got {p!r}")
        self.p = float(p)

    def _tensions(self, problem: ForceProblem) -> tuple[Array, npt.NDArray[np.object_]]:
        lower, upper, wrench, sigma, gamma = _scaled(problem)
        basis = null_space(gamma)  # one basis per instance for every centring
        compiled = self.kernel != "generic"
        x, done = interior_centres(gamma, wrench, lower, upper, basis, compiled)
        scale, best, best_scale = sigma.copy(), np.full_like(x, np.nan), sigma.copy()
        gap = np.full(problem.size, np.inf)  # the duality gap of the best centring, relative to its objective
        weight, final = 1.0, 2 * problem.n_actuators * self.p * 1e8  # gap 2r/t ≤ 1e-8 · (objective ≥ 1/p)
        while True:
            index = np.flatnonzero(done)
            if index.size == 0:
                break
            peak = np.maximum(np.abs(x[index]).max(axis=1), 1e-300)[:, None]  # unknowns at unit peak: the objective is O(1)
            x[index], lower[index], upper[index], wrench[index] = (
                x[index] / peak,
                lower[index] / peak,
                upper[index] / peak,
                wrench[index] / peak,
            )
            scale[index] *= peak[:, 0]
            x[index], solved = centre(
                gamma[index], wrench[index], lower[index], upper[index], x[index], weight, self.p, basis[index], compiled
            )
            kept = index[solved]
            objective = (np.abs(x[kept]) ** self.p).sum(axis=1) / self.p
            best[kept], best_scale[kept], gap[kept] = x[kept], scale[kept], 2 * problem.n_actuators / weight / objective
            done[index[~solved]] = False
            if weight >= final:
                break
            weight *= WEIGHT_GROWTH
        tensions = best * best_scale[:, None]
        tensions[~(gap <= GAP_ACCEPTED)] = np.nan
        return tensions, np.full(problem.size, "the barrier method did not converge", dtype=object)
