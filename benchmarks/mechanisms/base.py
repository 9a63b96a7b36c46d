"""What every mechanism provides: Γ at task points, with masks, for the distributors.

A mechanism is immutable geometry. Per-configuration results live in
:class:`Kinematics`, never on the mechanism. Γ has shape (N, r, d) (row i
belongs to actuator i, eq. 4 of Kumar & Gardner 1990), so that the
distributors see only arrays.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms.rigid_body import inertial_wrench
from distributors.core.problem import Array
from distributors.geometry.cones import FrictionCones

KINEMATIC_RCOND = 1e-10
"""A chain whose Jacobian has σ_min/σ_max at or below this is treated as exactly
singular: Γ has no finite value there and the point is masked."""


@dataclass(frozen=True)
class Kinematics:
    """Per-point results of a mechanism at N task points (or configurations).

    Attributes
    ----------
    gamma : Array, shape (N, r, d)
        Γ of eq. (4); NaN rows where ``valid`` is False (never inf).
    reachable : ndarray of bool, shape (N,)
        Every chain can reach the point.
    kinematic_singular : ndarray of bool, shape (N,)
        Some chain's Jacobian is singular (σ_min/σ_max ≤ KINEMATIC_RCOND): Γ is unbounded.
    angles : Array, shape (N, n_joints)
        Joint angles of all chains, chain by chain (NaN where unreachable).
    chain_jacobians : Array, shape (N, n_chains, d, m)
        ⁱJ of eq. (1) per chain (finite wherever reachable).
    cleared_gamma : Array, shape (N, r, d)
        Γ with each row multiplied by det ⁱJ of its chain, i.e. rows of
        adj(ⁱJ): finite everywhere, and det of any d rows of it is det Γ_S
        times the product of its chains' det ⁱJ (the numerator of det Γ_S).
    chain_rcond : Array, shape (N, n_chains)
        σ_min(ⁱJ)/σ_max(ⁱJ) per chain: the scale-free distance to a kinematic
        singularity (0 at it, NaN where unreachable).
    elbow : ndarray of int, shape (N, n_chains)
        Branch of each chain's inverse kinematics (+1 or −1; 0 where unreachable).
    gravity_torques : Array, shape (N, r), optional
        g(q) of the actuated joints: the torques that hold the chains' own links against gravity (None: weightless).
    joint_gravity : Array, shape (N, Σ n_i), optional
        g(q) of every joint of every chain (a point contact's rotations: 0), chain by chain, for the statics.
    wrench_map, wrench_offset : Array, shape (N, d, 6) and (N, d), optional
        The right-hand side Γᵀτ = L w + c of chains of any length and weight
        (:mod:`benchmarks.mechanisms.urdf.statics`): None for L = I (d = 6 square chains) and c = 0.
    carried_weight : Array, shape (N, 6), optional
        The wrench (about the reference point) of the chains' own weight that the contacts carry besides the load,
        for chains riding on the object (a leg's weight, carried by the ground through its foot); None: none.
    """

    gamma: Array
    reachable: npt.NDArray[np.bool_]
    kinematic_singular: npt.NDArray[np.bool_]
    angles: Array
    chain_jacobians: Array
    cleared_gamma: Array
    chain_rcond: Array
    elbow: npt.NDArray[np.int8] = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int8))
    gravity_torques: Array | None = None
    joint_gravity: Array | None = None
    wrench_map: Array | None = None
    wrench_offset: Array | None = None
    carried_weight: Array | None = None
    chain_det: Array | None = None
    """det ⁱJ per chain (N, n_chains) where the mechanism gives it (for wide chains: the product of its 6 singular
    values, the volume of ⁱJ; 0 for chains of fewer than 6 columns); None: computed from :attr:`chain_jacobians`."""

    def supplied(self, wrench: npt.ArrayLike) -> Array:
        """ŵ = L w + c, the right-hand side Γᵀτ = ŵ for the task wrench ``w`` (N, 6) or (6,) the chains must supply
        at each point (shape (N, d)); ``w`` itself where L = I and c = 0."""
        wrench = np.asarray(wrench, dtype=np.float64)
        if not self.adds_to_wrench:
            return wrench
        count = len(self.gamma)
        full = np.broadcast_to(wrench, (count, wrench.shape[-1]))
        if self.carried_weight is not None:
            full = full + self.carried_weight
        supplied = full if self.wrench_map is None else np.einsum("nij,nj->ni", self.wrench_map, full)
        return supplied if self.wrench_offset is None else supplied + self.wrench_offset

    def nondimensional(self, rotational: tuple[int, ...], length: float) -> Kinematics:
        """The same statics with the rotational task coordinates in units of length: Γ' = Γ D, ŵ' = D ŵ with D the
        identity but 1/``length`` at the ``rotational`` columns (Γ'ᵀτ = ŵ' ⇔ Γᵀτ = ŵ: every τ stays).

        A twist (v, ω) becomes (v, L ω), a wrench (f, m) becomes (f, m / L): every column of Γ' and every component of
        ŵ' has one unit, so what compares columns or components (r_S = σ_min/σ_max of Γ_S, a capacity margin, a norm
        over wrenches) no longer changes with the unit of length: in mm instead of m, Γ' and ŵ' scale as a whole.
        """
        if not rotational:
            return self
        if not (np.isfinite(length) and length > 0):
            raise ValueError(f"the characteristic length must be a number > 0 (m); got {length!r}")
        count, task_dim = self.gamma.shape[0], self.gamma.shape[-1]
        scale = np.ones(task_dim)
        scale[list(rotational)] = 1.0 / length
        mapped = np.broadcast_to(np.eye(task_dim), (count, task_dim, task_dim)) if self.wrench_map is None else self.wrench_map
        return replace(
            self,
            gamma=self.gamma * scale,
            cleared_gamma=self.cleared_gamma * scale,
            wrench_map=mapped * scale[:, None],
            wrench_offset=None if self.wrench_offset is None else self.wrench_offset * scale,
        )

    @property
    def adds_to_wrench(self) -> bool:
        """Whether Γᵀτ's right-hand side differs from the task wrench (chains with weight or of any length)."""
        return self.wrench_map is not None or self.wrench_offset is not None or self.carried_weight is not None

    @property
    def valid(self) -> npt.NDArray[np.bool_]:
        """Points where Γ is finite and can be handed to a distributor."""
        return self.reachable & ~self.kinematic_singular

    def rows(self, index: slice | npt.NDArray[np.intp]) -> Kinematics:
        """The kinematics at points ``index`` only (every per-point field indexed alike)."""
        return Kinematics(**{name: _point_rows(value, len(self.gamma), index) for name, value in vars(self).items()})

    @staticmethod
    def joined(parts: Sequence[Kinematics]) -> Kinematics:
        """The kinematics of ``parts``' points one after another (parts of one mechanism)."""
        count = [len(part.gamma) for part in parts]
        fields = vars(parts[0])
        joined = {}
        for name, value in fields.items():
            pieces = [vars(part)[name] for part, size in zip(parts, count)]
            per_point = all(np.ndim(piece) and len(piece) == size for piece, size in zip(pieces, count))
            joined[name] = np.concatenate(pieces) if per_point else value
        return Kinematics(**joined)

    @property
    def chain_determinants(self) -> Array:
        """det ⁱJ per chain, shape (N, n_chains) (square chains; otherwise the mechanism's :attr:`chain_det`)."""
        if self.chain_det is not None:
            return self.chain_det
        dets = np.linalg.det(np.nan_to_num(self.chain_jacobians))
        dets[~self.reachable] = np.nan
        return dets


def _point_rows(value: object, count: int, index: slice | npt.NDArray[np.intp]) -> object:
    """``value[index]`` for a per-point array (first axis of length ``count``); anything else as it is."""
    return value[index] if isinstance(value, np.ndarray) and value.ndim and len(value) == count else value


def chain_rcond(jacobians: Array, reachable: npt.NDArray[np.bool_]) -> Array:
    """σ_min/σ_max of each chain Jacobian (N, n_chains, d, m), NaN where unreachable."""
    sigma = np.linalg.svd(np.nan_to_num(jacobians), compute_uv=False)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = sigma[..., -1] / sigma[..., 0]
    ratio[~reachable] = np.nan
    return ratio


class Mechanism(abc.ABC):
    """A redundantly actuated mechanism: task points in, Γ (N, r, d) out."""

    name: str = "mechanism"
    task_dim: int
    n_actuators: int
    case_file_type: str | None = None
    """What a TOML case file calls this class (``mechanism = "..."``), or None where case files cannot name it; a
    subclass names itself, it does not inherit its parent's (:func:`benchmarks.mechanisms.mechanism_types`)."""

    @property
    @abc.abstractmethod
    def actuator_labels(self) -> list[str]:
        """One label per actuator, in the paper's 1-based style (e.g. 'θ1')."""

    @property
    @abc.abstractmethod
    def chain_of_actuator(self) -> tuple[int, ...]:
        """For each actuator, the index of its chain."""

    @abc.abstractmethod
    def gamma(self, points: npt.ArrayLike, *, ordered: bool = False) -> Kinematics:
        """Γ at task points (N, d); ``ordered`` makes branches follow by continuity."""

    def describe(self) -> str:
        """One line about the mechanism and its geometry."""
        return self.name

    def singularity_labels(self) -> dict[str, str]:
        """Names of the primary sets' singularities, keyed by set label (e.g. '1,3': 'B')."""
        return {}

    def set_name(self, label: str) -> str:
        """A primary set's name where :meth:`singularity_labels` gives none: for chains whose actuators are labelled
        'chain.joint' (the URDF robots), the chains and joints it holds, e.g. 'finger0 1,2,3 · finger1 2' (joints
        numbered from each chain's base); else the set label itself ('1,3')."""
        labels = self.actuator_labels
        if not all("." in name for name in labels):
            return label
        chains = [name.split(".", 1)[0] for name in labels]
        within = [chains[: m + 1].count(chains[m]) for m in range(len(labels))]
        members = [int(part) - 1 for part in label.split(",")]
        parts: dict[str, list[str]] = {}
        for m in members:
            parts.setdefault(chains[m], []).append(str(within[m]))
        return " · ".join(f"{chain} {','.join(joints)}" for chain, joints in parts.items())

    def default_limits(self) -> tuple[Array, Array] | None:
        """Limits (lower, upper), shape (r,), that belong to the mechanism itself (a cable's tension bounds), or None.

        A case that gives no limits of its own takes these.
        """
        return None

    def force_maps(self, kinematics: Kinematics, index: npt.NDArray[np.intp]) -> tuple[Array, Array, Array]:
        """The statics in the chains' forces (τ = A f, P f = 0, G f = w) at points ``index``, where the mechanism has them.

        Used to evaluate the μ-weighted averages at kinematic singularities
        (:mod:`distributors.methods.paper.force_form`); a mechanism without chains raises NotImplementedError.
        """
        raise NotImplementedError(f"{type(self).__name__} has no force formulation")

    rotational_coordinates: tuple[int, ...] = ()
    """The task coordinates that are angles (φ of a platform; roll, pitch, yaw): scaled by the characteristic length
    (:meth:`Kinematics.nondimensional`)."""

    @property
    def characteristic_length(self) -> float | None:
        """The length (m) that puts the rotational task coordinates in units of length, documented by each mechanism
        (None without rotational coordinates)."""
        return None

    @property
    def adds_to_wrench(self) -> bool:
        """Whether Γᵀτ's right-hand side at a point is not the task wrench alone but needs the point's kinematics
        (:meth:`Kinematics.supplied`): chains with their own weight, or of any length. False here."""
        return False

    @property
    def has_contacts(self) -> bool:
        """Whether the mechanism has point contacts with friction cones (:meth:`friction_cones` gives them)."""
        return False

    @property
    def cones_depend_on_load(self) -> bool:
        """Whether :meth:`friction_cones` needs the task wrench (contact forces that τ alone does not fix). False here."""
        return False

    def friction_cones(
        self, kinematics: Kinematics, points: npt.ArrayLike, wrench: npt.ArrayLike | None = None
    ) -> FrictionCones | None:
        """The friction cones of the mechanism's point contacts at ``points`` (:mod:`distributors.geometry.cones`), or None;
        ``wrench`` is the task wrench, for mechanisms whose cones depend on it (:attr:`cones_depend_on_load`)."""
        return None

    def weight_wrench(self, points: npt.ArrayLike) -> Array:
        """The wrench (N, d) the actuators must supply to hold the mechanism's own weight at each point.

        Mechanisms without a modelled mass raise: a case that asks for the
        weight of one is a mistake.
        """
        raise ValueError(f"{self.describe()} has no modelled mass: a case on it cannot add its weight")

    def inertial_wrench(self, poses: Array, velocities: Array, accelerations: Array) -> Array:
        """The object's inertial wrench (N, d) along a timed path (:mod:`benchmarks.mechanisms.rigid_body`): what the
        actuators add to the weight to move it. Mechanisms with ``mass``, ``centre_of_mass`` and ``inertia`` give it;
        others raise (a case that asks for dynamics on one is a mistake)."""
        mass, centre, inertia = (getattr(self, name, None) for name in ("mass", "centre_of_mass", "inertia"))
        if mass is None or centre is None or inertia is None or self.task_dim not in (3, 6):
            raise ValueError(f"{self.describe()} has no modelled mass and inertia: a case on it cannot ask for dynamics")
        return inertial_wrench(poses, velocities, accelerations, mass, np.asarray(centre), inertia)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the task coordinates, used as CSV column names."""
        return ("x", "y", "phi")[: self.task_dim] if self.task_dim <= 3 else tuple(f"q{i + 1}" for i in range(self.task_dim))

    def sketch(self, point: Array, kinematics: Kinematics, index: int) -> list[Array]:
        """Polylines (k, 2) that draw the mechanism at point ``index`` of ``kinematics``.

        The default draws nothing; mechanisms override it so that reports can
        show them. ``point`` is the task point (d,).
        """
        return []


def as_points(points: npt.ArrayLike, task_dim: int) -> Array:
    """Task points as a float array (N, d), with a clear error otherwise."""
    array = np.asarray(points, dtype=np.float64)
    if array.ndim == 1 and array.shape[0] == task_dim:
        array = array[None]
    if array.ndim != 2 or array.shape[1] != task_dim:
        raise ValueError(f"points must have shape (N, {task_dim}); got shape {np.shape(points)}")
    return array
