"""Cable-driven parallel robots: a rigid platform on r cables, spatial (6-DoF) or planar (3-DoF), and published geometries.

Cable i runs from its attachment b_i on the platform (platform frame) to its
anchor a_i on the frame (world frame). At the pose (p, R) its unit vector,
from the platform towards the anchor, is u_i = (a_i − p − R b_i)/l_i with
l_i = |a_i − p − R b_i| its length (the inverse kinematics). A tension τᵢ ≥ 0
pulls the platform along u_i, so row i of Γ is the cable's unit wrench

    Γᵢ = (u_i, (R b_i) × u_i)        (spatial: force, moment about the platform origin)
    Γᵢ = (u_x, u_y, (R b_i) × u_i)   (planar: the moment is the scalar z-component)

in world axes, and Γᵀτ = w is eq. (7) of Kumar & Gardner (1990). With the
twist t = (v, ω) of the platform origin, l̇_i = −Γᵢ · t: a pulling cable
shortens (a test checks this against finite differences of the lengths).

Poses are (x, y, z, roll, pitch, yaw) with R = Rx(roll)·Ry(pitch)·Rz(yaw)
(CASPR's SPATIAL_EULER_XYZ), or (x, y, φ) in the plane with R = Rz(φ).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms.base import Kinematics, as_points
from benchmarks.mechanisms.cable_robot import CableMechanism
from distributors.core.problem import Array

GRAVITY = 9.81
"""m/s², along −z (spatial robots); planar robots here lie flat, so their weight is not in their plane."""


def rotations(angles: Array) -> Array:
    """R = Rx(roll)·Ry(pitch)·Rz(yaw) for angles (N, 3), shape (N, 3, 3)."""
    roll, pitch, yaw = (angles[:, k] for k in range(3))
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    one, zero = np.ones_like(roll), np.zeros_like(roll)
    rx = np.stack([one, zero, zero, zero, cr, -sr, zero, sr, cr], axis=1).reshape(-1, 3, 3)
    ry = np.stack([cp, zero, sp, zero, one, zero, -sp, zero, cp], axis=1).reshape(-1, 3, 3)
    rz = np.stack([cy, -sy, zero, sy, cy, zero, zero, zero, one], axis=1).reshape(-1, 3, 3)
    return rx @ ry @ rz


def planar_rotations(angle: Array) -> Array:
    """R = Rz(φ) in the plane, shape (N, 2, 2)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c, -s, s, c], axis=1).reshape(-1, 2, 2)


def checked_point(value, name: str) -> np.ndarray:
    """Three finite coordinates (m) as a new array, or an error naming the field and the value."""
    try:
        point = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 numbers (m); got {value!r}") from None
    if point.shape != (3,) or not np.isfinite(point).all():
        raise ValueError(f"{name} must be 3 finite numbers (m); got {value!r}")
    return point


def checked_inertia(inertia, space: int) -> np.ndarray:
    """An inertia about the centre of mass as a symmetric positive semi-definite 3 × 3 (or, in the plane, I_zz in a
    3 × 3), with an error that names the value otherwise; zero where none is given."""
    if inertia is None:
        return np.zeros((3, 3))
    array = np.asarray(inertia, dtype=np.float64)
    if space == 2 and array.ndim == 0:
        array = np.diag([0.0, 0.0, float(array)])
    if array.shape != (3, 3) or not np.isfinite(array).all() or not np.allclose(array, array.T):
        raise ValueError(f"inertia must be a symmetric 3 × 3 matrix (kg·m²){' or I_zz' if space == 2 else ''}; got {inertia!r}")
    if np.linalg.eigvalsh(array).min() < -1e-12 * max(1.0, np.abs(array).max()):
        raise ValueError(f"inertia must be positive semi-definite; got {inertia!r}")
    return array


@dataclass(frozen=True)
class CableGeometry:
    """A published cable robot: anchors, attachments, tension bounds, mass and centre of mass, and where it comes from."""

    name: str
    anchors: tuple[tuple[float, ...], ...]
    attachments: tuple[tuple[float, ...], ...]
    min_tension: float
    max_tension: float
    mass: float
    centre_of_mass: tuple[float, ...]
    source: str
    inertia: tuple[tuple[float, ...], ...] | None = None
    """About the centre of mass, platform axes (kg·m²), as the model file gives it; None where it gives none."""


IPANEMA_2 = CableGeometry(
    name="IPAnema 2",
    anchors=((-4, 3, 5), (4, 3, 5), (4, -3, 5), (-4, -3, 5), (-4, 3, 1), (4, 3, 1), (4, -3, 1), (-4, -3, 1)),
    attachments=(
        (-0.65, 0.125, 0.25),
        (0.65, 0.125, 0.25),
        (0.65, -0.125, 0.25),
        (-0.65, -0.125, 0.25),
        (-0.75, 0.10, 0.75),
        (0.75, 0.10, 0.75),
        (0.75, -0.10, 0.75),
        (-0.75, -0.10, 0.75),
    ),
    min_tension=0.0,
    max_tension=200.0,
    mass=10.0,
    centre_of_mass=(0.0, 0.0, 0.5),
    inertia=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),  # IPAnema_2_bodies.xml
    source="CASPR (darwinlau/CASPR), data/model_config/models/SCDM/spatial_manipulators/IPAnema_2/"
    "IPAnema_2_cables.xml (cable set 'original') and IPAnema_2_bodies.xml (Fraunhofer IPA)",
)

COGIRO = CableGeometry(
    name="CoGiRo",
    anchors=(
        (-7.1775, -5.4361, 5.3911),
        (-7.4594, -5.1504, 5.3999),
        (-7.3911, 5.1940, 5.3976),
        (-7.1026, 5.4753, 5.4094),
        (7.2398, 5.3759, 5.4093),
        (7.5208, 5.0851, 5.4200),
        (7.4461, -5.2539, 5.3874),
        (7.1608, -5.5342, 5.3973),
    ),
    attachments=(
        (0.5032, -0.4928, 0.0),
        (-0.5097, 0.3508, 0.9976),
        (-0.5032, -0.2700, 0.0),
        (0.4960, 0.3561, 0.9996),
        (-0.5032, 0.4928, 0.0),
        (0.4998, -0.3404, 0.9991),
        (0.5021, 0.2750, -0.0007),
        (-0.5045, -0.3463, 0.9976),
    ),
    min_tension=100.0,
    max_tension=5000.0,
    mass=91.058,
    centre_of_mass=(-0.034, -0.013, 0.264),
    inertia=((36.598, -0.453, 3.012), (-0.453, 35.982, -1.539), (3.012, -1.539, 25.439)),  # CoGiRo_bodies.xml
    source="CASPR (darwinlau/CASPR), data/model_config/models/SCDM/spatial_manipulators/CoGiRo/CoGiRo_cables.xml and "
    "CoGiRo_bodies.xml (LIRMM / Tecnalia, a suspended robot)",
)

KNTU_PLANAR = CableGeometry(
    name="KNTU planar",
    anchors=((-1.12, -1.05), (-1.12, 1.05), (1.12, -1.05), (1.12, 1.05)),
    attachments=((-0.15, 0.0), (-0.15, 0.0), (0.15, 0.0), (0.15, 0.0)),
    min_tension=0.001,
    max_tension=60.0,
    mass=5.0,
    centre_of_mass=(0.0, 0.0),
    source="CASPR (darwinlau/CASPR), data/model_config/models/SCDM/planar_manipulators/KNTU_planar/KNTU_planar_cables.xml "
    "and KNTU_planar_bodies.xml (Babaghasabha, Khosravi & Taghirad 2015); a horizontal robot, so its weight is out of plane",
)

GEOMETRIES = {geometry.name: geometry for geometry in (IPANEMA_2, COGIRO, KNTU_PLANAR)}
"""The built-in published geometries by name."""


class CableDrivenPlatform(CableMechanism):
    """A rigid platform on r cables: spatial (d = 6) or planar (d = 3); see the module docstring for Γ.

    Parameters
    ----------
    anchors : sequence of points, shape (r, 3) or (r, 2)
        Cable exits on the frame, world frame.
    attachments : sequence of points, same shape
        Where each cable meets the platform, platform frame.
    min_tension, max_tension : float
        The tension bounds (0 ≤ min < max), the mechanism's own limits.
    mass : float
        Platform mass in kg (≥ 0); its weight acts at ``centre_of_mass``.
    centre_of_mass : point, platform frame
    inertia : 3 × 3 (spatial) or a number I_zz (planar), optional
        About the centre of mass, platform axes (kg·m²): for :meth:`inertial_wrench` (default zero).
    name : str
    source : str
        Where the geometry comes from (cited in the report).
    """

    case_file_type = "cable-platform"
    """What a TOML case file calls it (``mechanism = "cable-platform"``)."""

    def __init__(
        self,
        anchors: Sequence[Sequence[float]],
        attachments: Sequence[Sequence[float]],
        *,
        min_tension: float,
        max_tension: float,
        mass: float = 0.0,
        centre_of_mass: Sequence[float] | None = None,
        name: str = "cable robot",
        source: str = "",
        inertia: Sequence[Sequence[float]] | float | None = None,
    ) -> None:
        anchor_array = np.asarray(anchors, dtype=np.float64)
        attachment_array = np.asarray(attachments, dtype=np.float64)
        if anchor_array.ndim != 2 or anchor_array.shape[1] not in (2, 3):
            raise ValueError(f"anchors must have shape (r, 3) or (r, 2); got {anchor_array.shape}")
        if attachment_array.shape != anchor_array.shape:
            raise ValueError(f"attachments must have the anchors' shape {anchor_array.shape}; got {attachment_array.shape}")
        space = anchor_array.shape[1]
        self.task_dim = 6 if space == 3 else 3
        if anchor_array.shape[0] < self.task_dim:
            raise ValueError(f"a {self.task_dim}-DoF platform needs at least {self.task_dim} cables; got {anchor_array.shape[0]}")
        if not (np.isfinite(anchor_array).all() and np.isfinite(attachment_array).all()):
            raise ValueError("anchors and attachments must be finite")
        if not (0 <= min_tension < max_tension < np.inf):
            raise ValueError(f"need 0 ≤ min_tension < max_tension < inf; got {min_tension!r}, {max_tension!r}")
        if not (np.isfinite(mass) and mass >= 0):
            raise ValueError(f"mass must be finite and ≥ 0; got {mass!r}")
        com = np.zeros(space) if centre_of_mass is None else np.asarray(centre_of_mass, dtype=np.float64)
        if com.shape != (space,):
            raise ValueError(f"centre_of_mass must have {space} coordinates; got {com.tolist()}")
        self.anchors, self.attachments, self.centre_of_mass = anchor_array, attachment_array, com
        for array in (self.anchors, self.attachments, self.centre_of_mass):
            array.setflags(write=False)
        self.n_actuators = anchor_array.shape[0]
        self.min_tension, self.max_tension, self.mass = float(min_tension), float(max_tension), float(mass)
        self.name, self.source = name, source
        self.inertia = checked_inertia(inertia, space)

    @classmethod
    def published(cls, geometry: CableGeometry | str) -> CableDrivenPlatform:
        """A robot of :data:`GEOMETRIES` (or a :class:`CableGeometry`)."""
        if isinstance(geometry, str):
            if geometry not in GEOMETRIES:
                raise ValueError(f"unknown cable geometry {geometry!r}; known: {', '.join(GEOMETRIES)}")
            geometry = GEOMETRIES[geometry]
        return cls(
            geometry.anchors,
            geometry.attachments,
            min_tension=geometry.min_tension,
            max_tension=geometry.max_tension,
            mass=geometry.mass,
            centre_of_mass=geometry.centre_of_mass,
            name=geometry.name,
            source=geometry.source,
            inertia=geometry.inertia,
        )

    @property
    def rotational_coordinates(self) -> tuple[int, ...]:
        """roll, pitch, yaw (spatial) or φ (planar)."""
        return (3, 4, 5) if self.spatial else (2,)

    @property
    def characteristic_length(self) -> float | None:
        """The platform's radius: the farthest cable attachment from its origin (m)."""
        radius = float(np.linalg.norm(self.attachments, axis=1).max())
        return radius if radius > 0 else None

    @property
    def spatial(self) -> bool:
        """Whether the platform moves in space (d = 6) rather than in the plane (d = 3)."""
        return self.task_dim == 6

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return ("x", "y", "z", "roll", "pitch", "yaw") if self.spatial else ("x", "y", "phi")

    def describe(self) -> str:
        kind = "spatial" if self.spatial else "planar"
        return (
            f"{self.name}: {kind} cable robot, {self.n_actuators} cables, tensions in [{self.min_tension:g}, "
            f"{self.max_tension:g}] N, platform {self.mass:g} kg with its centre of mass at {self.centre_of_mass.tolist()}"
        )

    def _placed(self, poses: Array) -> tuple[Array, Array, Array]:
        """Positions p (N, s), rotations R (N, s, s) and the attachments in world axes R b_i (N, r, s)."""
        if self.spatial:
            position, rotation = poses[:, :3], rotations(poses[:, 3:])
        else:
            position, rotation = poses[:, :2], planar_rotations(poses[:, 2])
        return position, rotation, np.einsum("nab,rb->nra", rotation, self.attachments)

    def cable_vectors(self, poses: npt.ArrayLike) -> tuple[Array, Array, Array]:
        """From each attachment to its anchor: the vectors (N, r, s), the lengths (N, r) and R b_i (N, r, s)."""
        poses = as_points(poses, self.task_dim)
        position, _, turned = self._placed(np.nan_to_num(poses))
        vectors = self.anchors[None] - position[:, None, :] - turned
        return vectors, np.linalg.norm(vectors, axis=2), turned

    def lengths(self, poses: npt.ArrayLike) -> Array:
        """The cable lengths l_i = |a_i − p − R b_i| at each pose, shape (N, r): the inverse kinematics."""
        return self.cable_vectors(poses)[1]

    def gamma(self, points: npt.ArrayLike, *, ordered: bool = False) -> Kinematics:
        """Γ (N, r, d) of the cables' unit wrenches; poses that are not finite or where a cable has no length are masked."""
        poses = as_points(points, self.task_dim)
        vectors, length, turned = self.cable_vectors(poses)
        reachable = np.isfinite(poses).all(axis=1) & (length > 1e-12).all(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            units = vectors / length[..., None]
        if self.spatial:
            gamma = np.concatenate([units, np.cross(turned, units)], axis=2)
        else:
            moment = turned[..., 0] * units[..., 1] - turned[..., 1] * units[..., 0]
            gamma = np.concatenate([units, moment[..., None]], axis=2)
        gamma[~reachable] = np.nan
        return self._kinematics(gamma, reachable)

    def weight_wrench(self, points: npt.ArrayLike) -> Array:
        """What the cables must supply against the platform's weight, about its origin in world axes, shape (N, d).

        Spatial: the weight F = (0, 0, −m g) acts at R c, so the cables supply
        (−F, −(R c) × F). Planar robots here lie flat: their weight is not in
        their plane, and the wrench is zero.
        """
        poses = as_points(points, self.task_dim)
        if not self.spatial:
            return np.zeros((poses.shape[0], 3))
        _, rotation, _ = self._placed(np.nan_to_num(poses))
        lever = rotation @ self.centre_of_mass
        force = np.array([0.0, 0.0, -self.mass * GRAVITY])
        return -np.concatenate([np.broadcast_to(force, lever.shape), np.cross(lever, force)], axis=1)

    def sketch(self, point: Array, kinematics: Kinematics, index: int) -> list[Array]:
        """The cables from the anchors to the attachments, and the platform's outline, projected on x–y."""
        _, _, turned = self.cable_vectors(point[None])
        position = point[:2]
        ends = position[None, :] + turned[0][:, :2]
        lines = [np.vstack([anchor[:2], end]) for anchor, end in zip(self.anchors, ends)]
        order = np.argsort(np.arctan2(*(ends - ends.mean(axis=0)).T[::-1]))
        lines.append(np.vstack([ends[order], ends[order][:1]]))
        return lines
