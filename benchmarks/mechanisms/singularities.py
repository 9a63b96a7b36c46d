"""Singularity analysis: per primary set and per chain, with scale-free distances.

Two kinds (section II-A of Kumar & Gardner 1990):

- *kinematic*: a chain's Jacobian ⁱJ is singular; Γ blows up (cases A, F of
  Table I for the dual arm). Distance: σ_min(ⁱJ)/σ_max(ⁱJ) of that chain.
- *static*: some Γ_S is singular while the chains are not (cases B–E).
  Distance: σ_min/σ_max of Γ_S with its rows scaled to unit length, which is
  unaffected by the blow-up of rows near a kinematic singularity.

The determinant whose zeros Table I lists is the *cleared* det Γ_S, the
numerator of det Γ_S once each row's 1/det ⁱJ is taken out: it is finite
everywhere, and for the dual arm it vanishes exactly on Table I's conditions,
A and F included.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms.base import Kinematics, Mechanism
from distributors.core.problem import Array
from distributors.geometry.primary_sets import (
    determinants,
    ellipsoid_axes,
    primary_set_labels,
    primary_sets,
    rcond_of_singular_values,
    singular_values_of_sets,
)

SINGULAR_DISTANCE = 1e-3
"""A point counts as at a singularity when its scale-free distance is below this."""


SINGULAR_THROUGHOUT = 1e-10
"""A set whose scale-free static index (σ_min/σ_max of its row-normalised cleared Γ_S, ``static_distance``) is at or
below this at every point of a path or grid is singular throughout it, like a point contact's set that leaves a
direction unresisted (1e-19 to 1e-11 on the built-in cases, where a set next to a genuine crossing has 1e-6 or more):
its determinant is rounding noise, and the noise's sign changes (hundreds on the Solo12, dual-UR5 and TriFinger paths,
and a different number on each machine) are not crossings, nor is its index the distance to a singularity."""

THROUGHOUT_MIN_POINTS = 3
""":data:`SINGULAR_THROUGHOUT` is judged only over at least this many points where the index is defined: at one or
two points a set that is singular there cannot be told from one that always is."""


@dataclass(frozen=True)
class SingularityAnalysis:
    """Indices of every primary set and chain at N points.

    Attributes
    ----------
    set_labels : list of str
        '1,2', '1,3', ... (1-based), length C.
    case_labels : list of str
        The mechanism's names for the sets' singularities (Table I letters for
        the dual arm; the set labels otherwise).
    det, cleared_det, mu, rcond, static_distance : Array, shape (N, C)
        det Γ_S, its numerator, μ_S = |det Γ_S| and r_S = 1/cond Γ_S (eq. 10),
        and the row-normalised distance to a static singularity.
    ellipsoid_lengths : Array, shape (N, C, d)
        Semi-axes of the force ellipsoids (eq. 11).
    ellipsoid_directions : Array, shape (N, C, d, d), or None
        Their unit axes, ``[..., :, k]`` along length k; for d = 2 only (None otherwise).
    chain_det, chain_rcond : Array, shape (N, n_chains)
    kind : ndarray of str, shape (N,)
        'regular', 'static', 'kinematic' or 'unreachable'.
    nearest_static, nearest_kinematic : Array, shape (N,)
        Smallest static distance over the sets that are not singular throughout (``singular_throughout``),
        kinematic over the chains.
    nearest_static_set, nearest_kinematic_chain : ndarray of int, shape (N,)
        Which set / chain (0-based; −1 where not defined).
    singular_throughout : ndarray of bool, shape (C,)
        The sets singular at every point (:func:`singular_throughout`), such as a point contact's set that leaves a
        direction unresisted: their distance is rounding noise everywhere, not a singularity that the points approach.
    """

    set_labels: list[str]
    case_labels: list[str]
    det: Array
    cleared_det: Array
    mu: Array
    rcond: Array
    static_distance: Array
    ellipsoid_lengths: Array
    ellipsoid_directions: Array | None
    chain_det: Array
    chain_rcond: Array
    kind: npt.NDArray[np.str_]
    nearest_static: Array
    nearest_static_set: npt.NDArray[np.intp]
    nearest_kinematic: Array
    nearest_kinematic_chain: npt.NDArray[np.intp]
    singular_throughout: npt.NDArray[np.bool_]


def singular_throughout(static_distance: Array) -> npt.NDArray[np.bool_]:
    """Which sets (C,) are singular at every point of ``static_distance`` (N, C; NaN where undefined): at or below
    :data:`SINGULAR_THROUGHOUT` wherever defined, at :data:`THROUGHOUT_MIN_POINTS` points or more."""
    defined = np.isfinite(static_distance)
    with np.errstate(invalid="ignore"):
        below = np.where(defined, static_distance <= SINGULAR_THROUGHOUT, True).all(axis=0)
    return below & (defined.sum(axis=0) >= THROUGHOUT_MIN_POINTS)


def left_out_of_nearest(throughout: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
    """The sets left out of the nearest static singularity: those singular throughout, unless every set is (Γ is then
    rank-deficient at every point, and every point is at a static singularity)."""
    return throughout if not throughout.all() else np.zeros_like(throughout)


def row_normalised_rcond(cleared: Array) -> Array:
    """σ_min/σ_max of every set's Γ_S with its rows scaled to unit length (the static distance), shape (N, C).

    The rows of Γ_S are rows of Γ, so Γ's rows are normalised once; the singular values are the compiled ones
    (:func:`~distributors.geometry.primary_sets.singular_values_of_sets`, LAPACK's to a few eps·σ_max).
    """
    gamma = np.nan_to_num(cleared)
    norms = np.linalg.norm(gamma, axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        unit = np.where(norms > 0, gamma / np.where(norms > 0, norms, 1.0), 0.0)
    return rcond_of_singular_values(singular_values_of_sets(unit))


def _nanargmin(values: Array) -> tuple[Array, npt.NDArray[np.intp]]:
    if values.shape[1] == 0:
        return np.full(values.shape[0], np.inf), np.full(values.shape[0], -1, dtype=np.intp)
    filled = np.where(np.isnan(values), np.inf, values)
    index = np.argmin(filled, axis=1)
    smallest = filled[np.arange(values.shape[0]), index]
    index = np.where(np.isfinite(smallest), index, -1)
    return smallest, index


def analyse_singularities(
    mechanism: Mechanism, kinematics: Kinematics, *, threshold: float = SINGULAR_DISTANCE
) -> SingularityAnalysis:
    """Per-set and per-chain singularity indices and a classification per point.

    The nearest static singularity of a point (``nearest_static``, and the 'static' kind) is over the sets that are
    not singular throughout the points (:func:`singular_throughout`): the distance of one that is, a structural
    property of the mechanism, is rounding noise at every point (1e-19 to 1e-11), and took the nearest static
    distance of every point of the TriFinger, Solo12 and dual-UR5 cases, and with it their growth slopes and
    the report's torque against distance, down to that noise.
    """
    gamma = np.nan_to_num(kinematics.gamma)
    count, n_actuators, task_dim = kinematics.gamma.shape
    set_labels = primary_set_labels(n_actuators, task_dim)
    names = mechanism.singularity_labels()
    case_labels = [names.get(label) or mechanism.set_name(label) for label in set_labels]
    valid = kinematics.valid
    det = determinants(gamma)
    if task_dim == 2:  # the report draws the ellipses of planar paths only: their axes are needed there alone
        lengths, directions = ellipsoid_axes(gamma)
    else:
        lengths, directions = singular_values_of_sets(gamma), None
    rcond = rcond_of_singular_values(lengths)  # eq. (10) from the same σ_k: one SVD per set and point
    for array in (det, rcond, lengths) if directions is None else (det, rcond, lengths, directions):
        array[~valid] = np.nan
    cleared_det = determinants(np.nan_to_num(kinematics.cleared_gamma))
    static = row_normalised_rcond(kinematics.cleared_gamma)
    cleared_det[~kinematics.reachable] = np.nan
    static[~kinematics.reachable] = np.nan
    chain_det = kinematics.chain_determinants
    chain_rcond = kinematics.chain_rcond
    throughout = singular_throughout(static)
    nearest_static, static_set = _nanargmin(np.where(left_out_of_nearest(throughout)[None, :], np.nan, static))
    nearest_kinematic, kinematic_chain = _nanargmin(chain_rcond)
    kind = np.full(count, "regular", dtype="<U11")
    kind[nearest_static < threshold] = "static"
    kind[nearest_kinematic < threshold] = "kinematic"
    kind[~kinematics.reachable] = "unreachable"
    return SingularityAnalysis(
        set_labels=set_labels,
        case_labels=case_labels,
        det=det,
        cleared_det=cleared_det,
        mu=np.abs(det),
        rcond=rcond,
        static_distance=static,
        ellipsoid_lengths=lengths,
        ellipsoid_directions=directions,
        chain_det=chain_det,
        chain_rcond=chain_rcond,
        kind=kind,
        nearest_static=nearest_static,
        nearest_static_set=static_set,
        nearest_kinematic=nearest_kinematic,
        nearest_kinematic_chain=kinematic_chain,
        singular_throughout=throughout,
    )


@dataclass(frozen=True)
class Crossing:
    """A singularity met along an ordered path.

    Attributes
    ----------
    position : float
        Fractional point index where the cleared det Γ_S crosses zero
        (linear interpolation between the two points around it).
    set_label : str
        The primary set, e.g. '1,3'.
    case : str
        The mechanism's name for it (Table I's letter for the dual arm).
    kind : str
        'kinematic' when the set's actuators all belong to one chain whose
        ⁱJ is singular there, else 'static'.
    """

    position: float
    set_label: str
    case: str
    kind: str


ROUND_OFF_ZERO = 1e-12
"""A cleared det Γ_S within this fraction of its largest |value| along the path counts as zero: its sign there is
rounding. A path that starts on a singularity of a set (the 3-RRR path at s = 0) has det Γ_S of ±1e-17 there, of
either sign depending on the machine's arithmetic; taken at face value, one machine found a crossing and another
none."""


def crossings(mechanism: Mechanism, analysis: SingularityAnalysis) -> list[Crossing]:
    """Every zero of a cleared det Γ_S along an ordered path, in path order: a sign change (at the interpolated
    position) or a value within :data:`ROUND_OFF_ZERO` of the path's largest (at its point, once per run of them).
    A set singular all along the path (:data:`SINGULAR_THROUGHOUT`) has none."""
    values = analysis.cleared_det
    found: list[Crossing] = []
    chain_of = np.array(mechanism.chain_of_actuator)
    n_actuators = chain_of.size
    task_dim = len(analysis.set_labels[0].split(","))
    combos = primary_sets(n_actuators, task_dim)
    for s, label in enumerate(analysis.set_labels):
        if analysis.singular_throughout[s]:
            continue
        column = values[:, s]
        finite = np.abs(column[np.isfinite(column)])
        if finite.size:
            column = np.where(np.abs(column) <= ROUND_OFF_ZERO * finite.max(), 0.0, column)
        single_chain = len(set(chain_of[combos[s]])) == 1
        kind = "kinematic" if single_chain else "static"
        k = 0
        while k < len(column) - 1:
            a, b = column[k], column[k + 1]
            if np.isfinite(a) and np.isfinite(b):
                if a == 0 and (k == 0 or not column[k - 1] == 0):
                    found.append(Crossing(float(k), label, analysis.case_labels[s], kind))
                elif a * b < 0:
                    found.append(Crossing(float(k + a / (a - b)), label, analysis.case_labels[s], kind))
            k += 1
    return sorted(found, key=lambda crossing: crossing.position)
