"""Friction cones of point contacts, as arrays: the data, the exact check, and the inscribed pyramid.

A point contact k carries a force f_k = A_k τ + b_k (an affine map from the
torques, which the mechanism provides: b_k is what the contact feels when every
actuator is at zero torque, e.g. the weight of the chain that leads to it, and
zero for weightless chains), an axis n_k (the inward normal of the object,
or the ground's upward normal), a friction coefficient μ_k and a least normal
force f_min,k. The force honours the contact when

    f_n = n_k · f_k ≥ f_min,k    and    ‖f_k − f_n n_k‖ ≤ μ_k f_n,

a second-order cone (with f_min = 0, the Coulomb cone itself). A soft-finger
contact also transmits a moment m_n about its normal (:class:`Torsion`), kept by
|m_n| ≤ γ_k f_n, two half-spaces: the soft-finger model with its torsional
limit taken apart from the Coulomb cone (Kao and Cutkosky, "Quasistatic
manipulation with compliance and sliding", IJRR 11(1), 1992, whose coupled
ellipse this bounds from outside by the two separate limits). The pyramid of
:func:`pyramid_rows` has m facets (default 4) at distance μ cos(π/m) from the
axis per unit of f_n: it is the regular m-gon *inscribed* in the cone's
circle, so a force inside the pyramid is always inside the cone. Its edges lie
along the tangent axes (t₁ vertical for a horizontal normal, the direction that
carries an object's weight), where it reaches the cone; between two edges it
gives up 1 − cos(π/m) of μ (29 % with 4 facets, 8 % with 8).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from distributors.core.distribution import MessageTexts, Status
from distributors.core.errors import InvalidProblemError
from distributors.core.problem import Array

DEFAULT_FACETS = 4


def _batch(value: Array, ndim: int) -> Array:
    return value if value.ndim == ndim else value[None]


def _floats(value: Any, name: str) -> Array:
    """``value`` as a new float64 array (a copy: a later edit of the caller's array does not change the cones), or an
    InvalidProblemError naming the field for anything that is not numbers."""
    if isinstance(value, bool | np.bool_) or (isinstance(value, np.ndarray) and value.dtype == bool):
        raise InvalidProblemError(f"cones: {name} must be numbers; got a boolean ({value!r}), not a coefficient")
    try:
        return np.array(value, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as error:
        raise InvalidProblemError(f"cones: {name} must be numbers; got {type(value).__name__} ({error})") from None


def _per_contact(value: Any, count: int, name: str) -> Array:
    """One value for every contact, or one per contact (K,), as a new array; anything else names the field."""
    values = _floats(value, name)
    if values.ndim > 1 or values.size not in (1, count):
        raise InvalidProblemError(f"cones: {name} must be one value or one per contact ({count}); got shape {values.shape}")
    return np.broadcast_to(values.reshape(-1), (count,)).copy()


def _per_instance(value: Any, size: int, count: int, name: str) -> Array:
    """One value, one per contact (K,), or one per instance and contact (N, K), as a new array: (K,) unless the values
    change from instance to instance (a batch of one gives (K,)); anything else names the field."""
    values = _floats(value, name)
    if values.ndim < 2:
        return _per_contact(values, count, name)
    if values.ndim != 2 or values.shape[1] != count or values.shape[0] not in (1, size):
        raise InvalidProblemError(f"cones: {name} must be (K,) = ({count},) or (N, K) = ({size}, {count}); got {values.shape}")
    return values[0].copy() if values.shape[0] == 1 else values


def _rows_of(values: Array | None, index) -> Array | None:
    """The rows ``index`` of a per-instance (N, K) field; a (K,) field (the same at every instance) as it is."""
    return values if values is None or values.ndim == 1 else values[index]


def _broadcast_rows(values: Array | None, size: int) -> Array | None:
    return values if values is None or values.ndim == 1 else np.broadcast_to(values, (size, values.shape[1]))


def cross(a: Array, b: Array) -> Array:
    """``np.cross`` of 3-vectors along the last axis, with the same products and differences in the same order (so the
    same bits), without its generic set-up, which costs more than the arithmetic on one instance's contacts."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


@dataclass(frozen=True)
class Torsion:
    """The moments about their normals that soft-finger contacts transmit: m_k = T_k τ + t_k, kept by |m_k| ≤ γ_k f_n.

    Parameters
    ----------
    maps : array_like, shape (N, K, r)
        T_k (zero rows for point contacts, which transmit no moment).
    coefficients : array_like, shape (K,)
        γ_k ≥ 0 (a length: the torsional friction, m); 0 for point contacts, whose rows are left out.
    offsets : array_like, shape (N, K), optional
        t_k, the moment at τ = 0 (a chain's weight).
    """

    maps: Array
    coefficients: Array
    offsets: Array | None = None

    def __post_init__(self) -> None:
        maps = _batch(np.asarray(self.maps, dtype=np.float64), 3)
        coefficients = np.asarray(self.coefficients, dtype=np.float64).reshape(-1)
        if maps.ndim != 3 or coefficients.shape != (maps.shape[1],):
            raise InvalidProblemError(f"cones: torsion maps must be (N, K, r) with K coefficients; got {np.shape(self.maps)}")
        if not (np.isfinite(coefficients).all() and (coefficients >= 0).all()):
            raise InvalidProblemError(f"cones: torsion coefficients must be finite and >= 0; got {coefficients.tolist()}")
        offsets = None if self.offsets is None else _batch(np.asarray(self.offsets, dtype=np.float64), 2)
        object.__setattr__(self, "maps", maps)
        object.__setattr__(self, "coefficients", coefficients)
        object.__setattr__(self, "offsets", offsets)

    def moments(self, torques: Array) -> Array:
        """m_k = T_k τ + t_k, shape (N, K)."""
        moments = np.einsum("nkr,nr->nk", self.maps, torques)
        return moments if self.offsets is None else moments + self.offsets

    def rows(self, index) -> Torsion:
        return Torsion(self.maps[index], self.coefficients, None if self.offsets is None else self.offsets[index])

    def broadcast(self, size: int) -> Torsion:
        offsets = None if self.offsets is None else np.broadcast_to(self.offsets, (size,) + self.offsets.shape[1:])
        return Torsion(np.broadcast_to(self.maps, (size,) + self.maps.shape[1:]), self.coefficients, offsets)

    def scaled(self, ratio: float) -> Torsion:
        """For τ ``ratio`` times this one's: the offsets scale with τ, the maps do not."""
        return Torsion(self.maps, self.coefficients, None if self.offsets is None else self.offsets * ratio)


@dataclass(frozen=True)
class FrictionCones:
    """The point contacts of a batch of problems.

    Parameters
    ----------
    force_maps : array_like, shape (N, K, 3, r) or (K, 3, r)
        A_k: the force f_k = A_k τ + b_k that contact k transmits to the object.
    normals : array_like, shape (N, K, 3) or (K, 3)
        The cone axes (normalised here).
    friction : array_like, shape (K,)
        μ_k > 0.
    min_normal : array_like, shape (K,) or (N, K), optional
        f_min,k ≥ 0 (default 0); per instance where it changes along a batch (a lifted contact's is 0).
    offsets : array_like, shape (N, K, 3) or (K, 3), optional
        b_k, the force at τ = 0 (default none: f_k = A_k τ). A chain with weight presses on (or pulls at) its contact
        with its own weight's share even when no actuator pushes.
    torsion : Torsion, optional
        The soft-finger contacts' moments about their normals and their limits (default none: point contacts).
    max_normal : array_like, shape (K,) or (N, K), optional
        f_max,k ≥ f_min,k, a largest normal force (default none: unbounded; +inf for a contact without one): f_n ≤ f_max
        is part of the contact's constraint, checked with the cone. A lifted contact has f_min = f_max = 0, a contact
        being made under the normal-force ramp of :class:`distributors.methods.contact.transitions.NormalForceRamp` a
        growing f_max (the ``MaxNormalForceTrajectoryManager`` of the PnC controllers, junhyeokahn/PnC).
    activation : array_like, shape (K,) or (N, K), optional
        a_k ∈ [0, 1], how far each contact is made: 1 made (default), 0 lifted or just touching, between while it is
        made or broken over a transition window. No constraint depends on it: it is what the transition remedies of
        :mod:`distributors.methods.contact.transitions` ramp their weights and bounds by.
    """

    force_maps: Array
    normals: Array
    friction: Array
    min_normal: Array | None = None
    offsets: Array | None = None
    torsion: Torsion | None = None
    max_normal: Array | None = None
    activation: Array | None = None

    def __post_init__(self) -> None:
        maps = _batch(_floats(self.force_maps, "force_maps"), 4)
        normals = _batch(_floats(self.normals, "normals"), 3)
        if maps.ndim != 4 or maps.shape[2] != 3:
            raise InvalidProblemError(f"cones: force_maps must have shape (N, K, 3, r); got {np.shape(self.force_maps)}")
        count = maps.shape[1]
        if normals.shape[1:] != (count, 3) or normals.shape[0] not in (1, maps.shape[0]) and maps.shape[0] != 1:
            raise InvalidProblemError(f"cones: normals must have shape (N, {count}, 3); got {np.shape(self.normals)}")
        friction = _per_contact(self.friction, count, "friction")
        if not (np.isfinite(friction).all() and (friction > 0).all()):
            raise InvalidProblemError(f"cones: friction must be finite and > 0 for every contact; got {friction.tolist()}")
        least, most, activation = self._normal_bounds(max(maps.shape[0], normals.shape[0]), count)
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = normals / np.linalg.norm(normals, axis=2, keepdims=True)
        offsets = None
        if self.offsets is not None:
            offsets = _batch(_floats(self.offsets, "offsets"), 3)
            if offsets.shape[1:] != (count, 3) or offsets.shape[0] not in (1, maps.shape[0]) and maps.shape[0] != 1:
                raise InvalidProblemError(f"cones: offsets must have shape (N, {count}, 3); got {np.shape(self.offsets)}")
            if not np.any(offsets):
                offsets = None  # f = A τ exactly: the homogeneous form every method has a fast path for
        object.__setattr__(self, "force_maps", maps)
        object.__setattr__(self, "normals", unit)
        object.__setattr__(self, "friction", friction)
        object.__setattr__(self, "min_normal", least)
        object.__setattr__(self, "max_normal", most)
        object.__setattr__(self, "activation", activation)
        object.__setattr__(self, "offsets", offsets)
        if self.torsion is not None:
            if not isinstance(self.torsion, Torsion) or self.torsion.maps.shape[1:] != (count, maps.shape[3]):
                raise InvalidProblemError(f"cones: torsion must be a Torsion of maps (N, {count}, {maps.shape[3]})")
            if not (self.torsion.coefficients > 0).any():
                object.__setattr__(self, "torsion", None)

    def _normal_bounds(self, size: int, count: int) -> tuple[Array, Array | None, Array | None]:
        """f_min, f_max and the activations as (K,) or (N, K) arrays, or an InvalidProblemError naming the field."""
        least = np.zeros(count) if self.min_normal is None else _per_instance(self.min_normal, size, count, "min_normal")
        if not (np.isfinite(least).all() and (least >= 0).all()):
            raise InvalidProblemError(f"cones: min_normal must be finite and >= 0 for every contact; got {least.tolist()}")
        most = None if self.max_normal is None else _per_instance(self.max_normal, size, count, "max_normal")
        if most is not None and not (~np.isnan(most).any() and (most >= least).all()):
            raise InvalidProblemError(
                f"cones: max_normal must be numbers >= min_normal for every contact (+inf: no bound); got {most.tolist()}"
            )
        activation = None if self.activation is None else _per_instance(self.activation, size, count, "activation")
        if activation is not None and not (np.isfinite(activation).all() and (activation >= 0).all() and (activation <= 1).all()):
            raise InvalidProblemError(f"cones: activation must be numbers in [0, 1]; got {activation.tolist()}")
        return least, most, activation

    @classmethod
    def checked_already(
        cls,
        force_maps: Array,
        normals: Array,
        friction: Array,
        min_normal: Array,
        offsets: Array | None = None,
        torsion: Torsion | None = None,
        max_normal: Array | None = None,
        activation: Array | None = None,
    ) -> FrictionCones:
        """Cones from arrays already in checked form (float64 (N, K, 3, r) maps, unit (N, K, 3) normals, (K,) friction,
        (K,) or (N, K) least and largest normal forces and activations, (N, K, 3) offsets or None), taken as they are: no
        checks, no copies, no renormalisation."""
        cones = object.__new__(cls)
        values = (("force_maps", force_maps), ("normals", normals), ("friction", friction), ("min_normal", min_normal))
        extra = (("offsets", offsets), ("torsion", torsion), ("max_normal", max_normal), ("activation", activation))
        for name, value in values + extra:
            object.__setattr__(cones, name, value)
        return cones

    def least_normal(self, index: int) -> Array:
        """f_min,k (K,) at instance ``index``."""
        return self.min_normal if self.min_normal.ndim == 1 else self.min_normal[index]

    def largest_normal(self, index: int) -> Array | None:
        """f_max,k (K,) at instance ``index`` (+inf: no bound), or None where no contact has one."""
        return _rows_of(self.max_normal, index)

    @property
    def per_instance(self) -> bool:
        """Whether a least or largest normal force changes from instance to instance, or any is bounded: data that only
        the prepared cone paths that say so take (``socp``, ``qp-cones``, ``min-max-cones``, ``socp-normal-ramp``);
        the others' calls go through ``distribute``."""
        return self.min_normal.ndim == 2 or self.max_normal is not None

    def offset_rows(self, index: int | slice) -> Array:
        """b_k at instance(s) ``index`` (zeros where the cones have no offsets)."""
        if self.offsets is None:
            return np.zeros(self.normals[index].shape)
        return self.offsets[index]

    def scaled(self, ratio: float) -> FrictionCones:
        """The cones of the problem whose τ is ``ratio`` times this one's: f_min and b scale with τ, A does not."""
        offsets = None if self.offsets is None else self.offsets * ratio
        torsion = None if self.torsion is None else self.torsion.scaled(ratio)
        return FrictionCones.checked_already(
            self.force_maps, self.normals, self.friction, self.min_normal * ratio, offsets, torsion,
            None if self.max_normal is None else self.max_normal * ratio, self.activation,
        )  # fmt: skip

    @property
    def count(self) -> int:
        """K, the number of contacts."""
        return int(self.force_maps.shape[1])

    @property
    def n_actuators(self) -> int:
        return int(self.force_maps.shape[3])

    def broadcast(self, size: int) -> FrictionCones:
        """The cones of a batch of ``size`` instances (a batch of one is repeated)."""
        maps, normals = self.force_maps, self.normals
        if maps.shape[0] not in (1, size) or normals.shape[0] not in (1, size):
            raise InvalidProblemError(
                f"cones: a batch of {size} instances needs force_maps (N, K, 3, r) and normals (N, K, 3) with N = {size} or 1; "
                f"got {maps.shape} and {normals.shape}"
            )
        offsets = self.offsets
        if offsets is not None:
            if offsets.shape[0] not in (1, size):
                raise InvalidProblemError(f"cones: a batch of {size} instances needs offsets (N, K, 3) with N = {size} or 1")
            offsets = np.broadcast_to(offsets, (size,) + offsets.shape[1:])
        return FrictionCones(
            np.broadcast_to(maps, (size,) + maps.shape[1:]),
            np.broadcast_to(normals, (size,) + normals.shape[1:]),
            self.friction,
            _broadcast_rows(self.min_normal, size),
            offsets,
            None if self.torsion is None else self.torsion.broadcast(size),
            _broadcast_rows(self.max_normal, size),
            _broadcast_rows(self.activation, size),
        )

    def subset(self, index: np.ndarray) -> FrictionCones:
        """The cones of the instances at ``index`` (of a batch already broadcast)."""
        offsets = None if self.offsets is None else self.offsets[index]
        torsion = None if self.torsion is None else self.torsion.rows(index)
        return FrictionCones(
            self.force_maps[index], self.normals[index], self.friction, _rows_of(self.min_normal, index), offsets, torsion,
            _rows_of(self.max_normal, index), _rows_of(self.activation, index),
        )  # fmt: skip

    def usable(self) -> np.ndarray:
        """Per instance: every map, normal and offset is finite."""
        usable = np.isfinite(self.force_maps).all(axis=(1, 2, 3)) & np.isfinite(self.normals).all(axis=(1, 2))
        if self.offsets is not None:
            usable &= np.isfinite(self.offsets).all(axis=(1, 2))
        if self.torsion is not None:
            usable &= np.isfinite(self.torsion.maps).all(axis=(1, 2))
            if self.torsion.offsets is not None:
                usable &= np.isfinite(self.torsion.offsets).all(axis=1)
        return usable

    def tangents(self) -> tuple[Array, Array]:
        """Two unit vectors t₁, t₂ (N, K, 3) that complete each normal to a right-handed frame: t₁ = n × x̂ (n × ŷ where n
        is near x̂), so that for a normal in the horizontal plane t₁ is vertical."""
        normals = np.nan_to_num(self.normals)
        helper = np.where(np.abs(normals[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
        first = cross(normals, helper)
        first /= np.linalg.norm(first, axis=-1, keepdims=True)
        return first, cross(normals, first)

    def forces(self, torques: Array) -> Array:
        """f_k = A_k τ + b_k for torques (N, r), shape (N, K, 3)."""
        forces = np.einsum("nkir,nr->nki", self.force_maps, torques)
        return forces if self.offsets is None else forces + self.offsets


def force_parts(cones: FrictionCones, torques: Array) -> tuple[Array, Array]:
    """The normal force f_n (N, K) and the tangential magnitude ‖f_t‖ (N, K) of each contact."""
    forces = cones.forces(torques)
    normal = np.einsum("nki,nki->nk", forces, cones.normals)
    tangential = np.linalg.norm(forces - normal[..., None] * cones.normals, axis=-1)
    return normal, tangential


def friction_margins(cones: FrictionCones, torques: Array) -> Array:
    """μ f_n − ‖f_t‖ per contact (N, K): how far inside its friction cone each force is (negative: slipping)."""
    normal, tangential = force_parts(cones, torques)
    return cones.friction * normal - tangential


def cone_violations(cones: FrictionCones, torques: Array) -> Array:
    """The largest amount (N) by which any contact leaves its cone: max over k of ‖f_t‖ − μ f_n and f_min − f_n (0 inside).

    NaN where τ is NaN.
    """
    normal, tangential = force_parts(cones, torques)
    excess = np.maximum(tangential - cones.friction * normal, cones.min_normal - normal)
    if cones.max_normal is not None:  # f_n ≤ f_max (+inf: none)
        excess = np.maximum(excess, normal - cones.max_normal)
    if cones.torsion is not None:  # |m_n| ≤ γ f_n at the soft-finger contacts (γ = 0: a point contact, no moment)
        soft = cones.torsion.coefficients > 0
        twist = np.abs(cones.torsion.moments(torques)) - cones.torsion.coefficients * normal
        excess = np.where(soft, np.maximum(excess, twist), excess)
    violation = np.maximum(excess.max(axis=1, initial=0.0), 0.0)
    violation[~np.isfinite(torques).all(axis=1)] = np.nan
    return violation


def cone_scale(cones: FrictionCones, torques: Array) -> Array:
    """The size of the contact forces per instance (N): the tolerance of :func:`cone_violations` is relative to it."""
    forces = np.abs(cones.forces(np.nan_to_num(torques))).max(axis=(1, 2), initial=0.0)
    return np.maximum(forces, cones.min_normal.max(axis=-1, initial=0.0))


def validated_facets(facets: int) -> int:
    """``facets`` as an int, or an InvalidProblemError that names it (a pyramid needs at least 3 side facets)."""
    if isinstance(facets, bool) or int(facets) != facets or facets < 3:
        raise InvalidProblemError(f"facets must be an integer >= 3; got {facets!r}")
    return int(facets)


def pyramid_rows(cones: FrictionCones, facets: int = DEFAULT_FACETS) -> tuple[Array, Array]:
    """The inscribed pyramids as G τ ≤ h: for each contact, ``facets`` side facets and f_n ≥ f_min (with f = A τ + b,
    each row's b part moves to h); then the soft fingers' torsion rows, then f_n ≤ f_max where the cones bound it.

    Returns
    -------
    G : Array, shape (N, K · (facets + 1), r)
    h : Array, shape (N, K · (facets + 1))
    """
    facets = validated_facets(facets)
    first, second = cones.tangents()
    # the facets' outward directions sit between the tangent axes, so that t₁ and t₂ are edges of the pyramid, where
    # it reaches the cone itself: for a horizontal normal t₁ is vertical (:meth:`FrictionCones.tangents`), the
    # direction a weight loads, which a facet there would cap at μ cos(π/m)
    angles = 2 * np.pi * (np.arange(facets) + 0.5) / facets
    directions = np.cos(angles)[None, None, :, None] * first[:, :, None] + np.sin(angles)[None, None, :, None] * second[:, :, None]
    inscribed = (cones.friction * np.cos(np.pi / facets))[None, :, None, None]
    rows_in_force = directions - inscribed * cones.normals[:, :, None, :]  # (N, K, m, 3): (d_j − μ cos(π/m) n)·f ≤ 0
    sides = np.einsum("nkmi,nkir->nkmr", rows_in_force, cones.force_maps)
    floor = -np.einsum("nki,nkir->nkr", cones.normals, cones.force_maps)[:, :, None]  # −n·f ≤ −f_min
    matrix = np.concatenate([sides, floor], axis=2)
    count = matrix.shape[0]
    least = np.broadcast_to(cones.min_normal, (count, cones.count))[..., None]
    bound = np.concatenate([np.zeros((count, cones.count, facets)), -least], axis=2)
    if cones.offsets is not None:  # (row)·(A τ + b) ≤ h  ⇔  (row)·A τ ≤ h − (row)·b
        in_force = np.concatenate([rows_in_force, -cones.normals[:, :, None, :]], axis=2)
        bound = bound - np.einsum("nkmi,nki->nkm", in_force, cones.offsets)
    matrix, bound = matrix.reshape(count, -1, matrix.shape[-1]), bound.reshape(count, -1)
    if cones.torsion is not None:
        twist, limit = torsion_rows(cones)
        matrix, bound = np.concatenate([matrix, twist], axis=1), np.concatenate([bound, limit], axis=1)
    if cones.max_normal is None:
        return matrix, bound
    ceiling, top = normal_ceiling_rows(cones)
    return np.concatenate([matrix, ceiling], axis=1), np.concatenate([bound, top], axis=1)


UNBOUNDED_ROW = 1e20
"""The right-hand side of a row with no bound (f_max = +inf), for the solvers that take no infinite one; HiGHS reads
it as infinite, and no force of a balanced answer comes near it."""


def normal_ceiling_rows(cones: FrictionCones) -> tuple[Array, Array]:
    """f_n ≤ f_max of every contact as G τ ≤ h: n·A τ ≤ f_max − n·b, shape (N, K, r), (N, K) (:data:`UNBOUNDED_ROW`
    where f_max = +inf); no rows without largest normal forces."""
    count = cones.force_maps.shape[0]
    if cones.max_normal is None:
        return np.zeros((count, 0, cones.n_actuators)), np.zeros((count, 0))
    rows = np.einsum("nki,nkir->nkr", cones.normals, cones.force_maps)
    pressed = np.einsum("nki,nki->nk", cones.normals, cones.offset_rows(slice(None)))
    most = np.broadcast_to(cones.max_normal, (count, cones.count))
    return rows, np.where(np.isfinite(most), most - pressed, UNBOUNDED_ROW)


def torsion_rows(cones: FrictionCones) -> tuple[Array, Array]:
    """|m_n| ≤ γ f_n of the soft-finger contacts as G τ ≤ h: ±(T τ + t) − γ n·(A τ + b) ≤ 0, shape (N, 2K', r), (N, 2K')."""
    torsion = cones.torsion
    if torsion is None:
        count = cones.force_maps.shape[0]
        return np.zeros((count, 0, cones.n_actuators)), np.zeros((count, 0))
    soft = np.flatnonzero(torsion.coefficients > 0)
    gamma = torsion.coefficients[soft][None, :, None]
    normal_rows = np.einsum("nki,nkir->nkr", cones.normals[:, soft], cones.force_maps[:, soft])  # n·A
    normal_offsets = np.einsum("nki,nki->nk", cones.normals[:, soft], cones.offset_rows(slice(None))[:, soft])
    moment_offsets = np.zeros_like(normal_offsets) if torsion.offsets is None else torsion.offsets[:, soft]
    rows, limits = [], []
    for sign in (1.0, -1.0):
        rows.append(sign * torsion.maps[:, soft] - gamma * normal_rows)
        limits.append(-sign * moment_offsets + gamma[..., 0] * normal_offsets)
    return np.concatenate(rows, axis=1), np.concatenate(limits, axis=1)


CONE_RTOL = 1e-6
"""An OK answer of a cone-honouring method may leave a cone by at most this times the size of its contact forces."""


def judge_cones(
    cones: FrictionCones | None,
    torques: Array,
    status: np.ndarray,
    messages: MessageTexts,
    residual: Array,
    relative: Array,
    honours: bool,
) -> Array | None:
    """Every answer's cone violation (N), re-checked against the exact cones; None without cones.

    For a method that ``honours`` cones, an OK answer that leaves a cone by more than :data:`CONE_RTOL` of its
    contact forces is not OK: it becomes FAILED (in place), with a message naming the amount.
    """
    if cones is None:
        return None
    violation = cone_violations(cones, torques)
    if honours:
        ok = status == Status.OK
        broken = ok & ~(violation <= CONE_RTOL * np.maximum(cone_scale(cones, torques), 1e-300))
        for k in np.flatnonzero(broken):
            messages[k] = f"failed: the answer leaves a friction cone by {violation[k]:.3g}"
        status[broken] = Status.FAILED
        torques[broken] = np.nan
        residual[broken] = relative[broken] = violation[broken] = np.nan
    return violation
