"""Newton centring of the log barrier, one instance at a time: the compiled twin of
:func:`distributors.methods.tension.centres.centre`.

Each instance runs the same damped Newton method as the numpy reference
(Boyd & Vandenberghe, Convex Optimization, §10.2): steps Nz in the null space
of Γᵀ with (NᵀHN)z = −Nᵀ∇, shortened to stay strictly inside the bounds,
Armijo backtracking until the squared decrement is small, and the same
stopping rules. The numpy version works on the whole batch per step, through
dozens of temporaries per step; here an instance's step touches r numbers a
few times. The answers agree to round-off (the sums are taken in another
order), and the tests hold the two to each other.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.linear_algebra import back_substitute, eliminate
from distributors.kernels.warmup import read_only, warm_up


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _objective(x, lower, upper, weight, power, with_power):
    """weight·Σ|xᵢ|^p/p − Σ log(xᵢ − lᵢ) − Σ log(uᵢ − xᵢ) (+inf outside the bounds), as ``centres._objective``."""
    barrier = 0.0
    for i in range(x.shape[0]):
        barrier -= np.log(x[i] - lower[i]) + np.log(upper[i] - x[i])
    if np.isnan(barrier):
        barrier = np.inf
    if with_power:
        total = 0.0
        for i in range(x.shape[0]):
            total += abs(x[i]) ** power
        barrier += weight * total / power
    return barrier


@njit(cache=True, nogil=True, error_model="numpy")
def _centre_one(basis, lower, upper, x, weight, power, with_power, iterations, work):
    """Centre one instance in place; True where the squared decrement fell below the stopping threshold."""
    n_actuators, kernel_dim = basis.shape
    gradient, hessian, step, trial = work[0], work[1], work[2], work[3]
    reduced = np.empty((kernel_dim, kernel_dim))
    rhs = np.empty(kernel_dim)
    direction = np.empty(kernel_dim)
    threshold = 1e-18 * max(1.0, weight)
    near_threshold = max(1e-6, 1e-10 * weight)
    before = _objective(x, lower, upper, weight, power, with_power)
    for _ in range(iterations):
        for i in range(n_actuators):
            below, above = x[i] - lower[i], upper[i] - x[i]
            gradient[i] = -1.0 / below + 1.0 / above
            hessian[i] = 1.0 / below**2 + 1.0 / above**2
            if with_power:
                magnitude = abs(x[i])
                gradient[i] += weight * np.sign(x[i]) * magnitude ** (power - 1)
                hessian[i] += weight * (power - 1) * magnitude ** (power - 2)
        for a in range(kernel_dim):
            total = 0.0
            for i in range(n_actuators):
                total -= basis[i, a] * gradient[i]
            rhs[a] = total
            for b in range(a + 1):
                total = 0.0
                for i in range(n_actuators):
                    total += basis[i, a] * hessian[i] * basis[i, b]
                reduced[a, b] = total
                reduced[b, a] = total
        if eliminate(reduced, rhs) == 0.0:  # singular: as the reference, by pseudo-inverse (its step then fails honestly)
            for a in range(kernel_dim):
                total = 0.0
                for i in range(n_actuators):
                    total -= basis[i, a] * gradient[i]
                rhs[a] = total
                for b in range(kernel_dim):
                    total = 0.0
                    for i in range(n_actuators):
                        total += basis[i, a] * hessian[i] * basis[i, b]
                    reduced[a, b] = total if np.isfinite(total) else 0.0
            direction[:] = np.linalg.pinv(reduced) @ rhs
        else:
            back_substitute(reduced, rhs, direction)
        slope, decrement, room = 0.0, 0.0, np.inf
        for i in range(n_actuators):
            total = 0.0
            for a in range(kernel_dim):
                total += basis[i, a] * direction[a]
            step[i] = total
            slope += gradient[i] * total
            decrement += total * total * hessian[i]
            if total < 0:
                room = min(room, (x[i] - lower[i]) / -total)
            elif total > 0:
                room = min(room, (upper[i] - x[i]) / total)
        if decrement <= max(threshold, 1e-15 * abs(before)):
            return True
        length = min(1.0, 0.99 * room)
        after = np.nan  # the objective at the new x, where the line search computed it there
        if not decrement <= near_threshold:  # near the answer the full step is taken (the decrease is below round-off)
            for _ in range(30):
                for i in range(n_actuators):
                    trial[i] = x[i] + length * step[i]
                after = _objective(trial, lower, upper, weight, power, with_power)
                if after <= before + 0.01 * length * min(slope, 0.0) or not length > 1e-14:
                    break
                length *= 0.5
                after = np.nan
        for i in range(n_actuators):
            x[i] += length * step[i]
        if not length > 1e-14:
            return False
        # the trial point is the new x to the bit (the same sums), so its objective is the next step's
        before = after if not np.isnan(after) else _objective(x, lower, upper, weight, power, with_power)
    return False


@njit(cache=True, nogil=True, error_model="numpy")
def _centre_batch(basis, lower, upper, x, weight, power, with_power, iterations, done):
    work = np.empty((4, basis.shape[1]))
    for n in range(basis.shape[0]):
        done[n] = _centre_one(basis[n], lower[n], upper[n], x[n], weight, power, with_power, iterations, work)


def centre_compiled(
    basis: np.ndarray, lower: np.ndarray, upper: np.ndarray, x: np.ndarray, weight: float, power: float | None, iterations: int
) -> tuple[np.ndarray, np.ndarray]:
    """Newton centring of every instance (N, r) from x strictly inside [lower, upper]; returns (x, done), x a new array.

    ``basis`` (N, r, k) is an orthonormal null-space basis of Γᵀ per instance; see
    :func:`distributors.methods.tension.centres.centre`, whose iterations these are (before its final equilibrium correction).
    """
    basis, lower, upper = read_only(*(np.ascontiguousarray(array, dtype=np.float64) for array in (basis, lower, upper)))
    x = np.array(x, dtype=np.float64, order="C", copy=True)
    done = np.zeros(x.shape[0], dtype=np.bool_)
    with_power = power is not None and weight > 0
    _centre_batch(basis, lower, upper, x, float(weight), float(power or 1.0), with_power, int(iterations), done)
    return x, done


@warm_up
def _warm_up() -> None:
    basis = np.array([[[0.6], [-0.8]]])
    bounds = (np.array([[-1.0, -1.0]]), np.array([[1.0, 1.0]]))
    for power in (None, 10.0):
        centre_compiled(basis, *bounds, np.array([[0.1, 0.2]]), 1.0, power, 50)
