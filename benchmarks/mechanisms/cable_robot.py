"""A planar cable-driven point robot: four cables to the corners of a square frame."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms.base import Kinematics, Mechanism, as_points
from distributors.core.problem import Array

DEFAULT_ANCHORS = ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5))


class CableMechanism(Mechanism):
    """What every cable robot shares: one chain per cable, tension bounds as its own limits, Γ without chains.

    Subclasses set ``n_actuators``, ``min_tension`` and ``max_tension``.
    """

    min_tension: float
    max_tension: float

    @property
    def actuator_labels(self) -> list[str]:
        return [f"cable {i + 1}" for i in range(self.n_actuators)]

    @property
    def chain_of_actuator(self) -> tuple[int, ...]:
        return tuple(range(self.n_actuators))

    def default_limits(self) -> tuple[Array, Array]:
        """Cables only pull: every tension in [min_tension, max_tension]."""
        return np.full(self.n_actuators, self.min_tension), np.full(self.n_actuators, self.max_tension)

    def _kinematics(self, gamma: Array, reachable: npt.NDArray[np.bool_]) -> Kinematics:
        """Kinematics of a mechanism whose actuators are its cables: no joints, no chain Jacobians, Γ its own cleared Γ."""
        count = gamma.shape[0]
        return Kinematics(
            gamma=gamma,
            reachable=reachable,
            kinematic_singular=np.zeros(count, dtype=bool),
            angles=np.zeros((count, 0)),
            chain_jacobians=np.zeros((count, 0, self.task_dim, self.task_dim)),
            cleared_gamma=gamma.copy(),
            chain_rcond=np.zeros((count, 0)),
            elbow=np.zeros((count, 0), dtype=np.int8),
        )


class CableRobot4(CableMechanism):
    """Point robot on four cables; Γ's rows are the unit vectors to the anchors.

    Cable i pulls the point towards anchor a_i with tension τᵢ, so the force
    on the point is Σ τᵢ (a_i − p)/|a_i − p| = Γᵀτ (eq. 7), r = 4, d = 2.
    Cables only pull: tensions must stay in [min_tension, max_tension] with
    min_tension > 0, which makes this the limits case of the benchmark.

    Parameters
    ----------
    anchors : sequence of (x, y)
        Cable exits on the frame, in order around it. Default: the corners
        (±0.5, ±0.5) of a unit square.
    min_tension, max_tension : float
        The tension bounds the cases use (0 < min < max).
    """

    case_file_type = "cable-robot"
    """What a TOML case file calls it (``mechanism = "cable-robot"``)."""

    name = "cable robot"
    task_dim = 2

    def __init__(
        self,
        anchors: Sequence[Sequence[float]] = DEFAULT_ANCHORS,
        min_tension: float = 0.1,
        max_tension: float = 10.0,
    ) -> None:
        anchor_array = np.asarray(anchors, dtype=np.float64)
        if anchor_array.ndim != 2 or anchor_array.shape[1] != 2 or anchor_array.shape[0] < 3:
            raise ValueError(f"anchors must be at least 3 planar points; got shape {anchor_array.shape}")
        if not (0 < min_tension < max_tension):
            raise ValueError(f"need 0 < min_tension < max_tension; got {min_tension!r}, {max_tension!r}")
        self.anchors = anchor_array
        self.anchors.setflags(write=False)
        self.n_actuators = anchor_array.shape[0]
        self.min_tension = float(min_tension)
        self.max_tension = float(max_tension)

    @classmethod
    def default(cls) -> CableRobot4:
        """Anchors at the corners (±0.5, ±0.5) of a unit square, tensions in [0.1, 10]."""
        return cls()

    def describe(self) -> str:
        return f"{self.name}: anchors {self.anchors.tolist()}, tensions in [{self.min_tension}, {self.max_tension}]"

    def inside(self, points: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Strictly inside the convex hull of the anchors (the frame)."""
        points = as_points(points, 2)
        edges = np.roll(self.anchors, -1, axis=0) - self.anchors
        relative = points[:, None, :] - self.anchors[None]
        cross = edges[None, :, 0] * relative[..., 1] - edges[None, :, 1] * relative[..., 0]
        return (cross > 0).all(axis=1) | (cross < 0).all(axis=1)

    def gamma(self, points: npt.ArrayLike, *, ordered: bool = False) -> Kinematics:
        """Γ at points inside the frame; outside points (or non-finite ones) are NaN and masked."""
        points = as_points(points, 2)
        towards = self.anchors[None] - points[:, None, :]
        length = np.linalg.norm(towards, axis=2)
        reachable = np.isfinite(points).all(axis=1) & self.inside(np.nan_to_num(points, nan=1e300)) & (length > 0).all(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            gamma = towards / length[..., None]
        gamma[~reachable] = np.nan
        return self._kinematics(gamma, reachable)

    def sketch(self, point: Array, kinematics: Kinematics, index: int) -> list[Array]:
        """The frame and the four cables from the anchors to the point."""
        frame = np.vstack([self.anchors, self.anchors[:1]])
        if not kinematics.reachable[index]:
            return [frame]
        return [frame] + [np.vstack([anchor, point[:2]]) for anchor in self.anchors]
