"""The general model of section II: n planar revolute chains acting on one object.

Each chain i is a serial planar chain with m = d revolute joints (the paper's
assumption m = d). At a configuration its Jacobian ⁱJ (d × m, eq. 1) is
inverted (eq. 3) and the rows of the actuated joints, stacked, give Γ
(r × d, eq. 4) with r = Σ aᵢ.

Two kinds of object are supported:

- a point contact (d = 2): each chain is 2R and ends at the object point, a
  passive revolute joint (the paper's dual-arm five-bar);
- a rigid platform (d = 3: x, y, φ): each chain is RRR, two links and a
  passive (or actuated) revolute joint at its own attachment point of the
  platform.

Joint angles are relative (θ₂ is measured from link 1), as in eqs. 12–13.
The Jacobian columns are built from joint positions (column j is the twist
of joint j seen at the object's reference point), so nothing here is special
to two links except the closed-form inverse position kinematics.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from benchmarks.mechanisms.base import KINEMATIC_RCOND, Kinematics, Mechanism, as_points, chain_rcond
from distributors.core.problem import Array
from distributors.geometry.primary_sets import adjugate

REACH_TOLERANCE = 1e-12
"""|cos θ₂| may exceed 1 by this much (rounding at the workspace boundary)."""


@dataclass(frozen=True)
class PlanarChain:
    """A planar serial chain of two links from a fixed base joint.

    Parameters
    ----------
    base : (float, float)
        Position of the base joint.
    link_lengths : (float, float)
        Lengths of the two links; both must be positive.
    actuated : tuple of int
        0-based joints that carry actuators: 0 the base joint, 1 the elbow,
        2 the platform joint (platform chains only).
    attachment : (float, float)
        Platform chains: where the chain's last joint sits on the platform,
        in the platform frame. Ignored for a point contact.
    """

    base: tuple[float, float]
    link_lengths: tuple[float, float]
    actuated: tuple[int, ...] = (0, 1)
    attachment: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "base", tuple(float(x) for x in self.base))
        object.__setattr__(self, "link_lengths", tuple(float(x) for x in self.link_lengths))
        object.__setattr__(self, "actuated", tuple(int(j) for j in self.actuated))
        object.__setattr__(self, "attachment", tuple(float(x) for x in self.attachment))
        if len(self.base) != 2 or len(self.attachment) != 2:
            raise ValueError(f"base and attachment must be planar points; got {self.base!r}, {self.attachment!r}")
        if len(self.link_lengths) != 2:
            raise ValueError(f"a planar chain here has two links; got link_lengths = {self.link_lengths!r}")
        for length in self.link_lengths:
            if not (np.isfinite(length) and length > 0):
                raise ValueError(f"link lengths must be positive and finite; got {self.link_lengths!r}")
        if len(set(self.actuated)) != len(self.actuated):
            raise ValueError(f"actuated joints must be distinct; got {self.actuated!r}")


def _unit(angle: Array) -> Array:
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def two_link_inverse(target: Array, base: Array, lengths: tuple[float, float], elbow: Array) -> tuple[Array, Array, Array]:
    """Closed-form inverse kinematics of a planar 2R chain.

    Parameters
    ----------
    target : Array, shape (N, 2)
    base : Array, shape (2,)
    lengths : (l1, l2)
    elbow : Array, shape (N,)
        +1 or −1: the sign of the elbow angle θ₂.

    Returns
    -------
    theta1, theta2 : Array, shape (N,)
        NaN where the target is out of reach.
    reachable : ndarray of bool, shape (N,)
    """
    first, second = lengths
    offset = target - base
    cos_elbow = (np.sum(offset**2, axis=1) - first**2 - second**2) / (2 * first * second)
    reachable = np.abs(cos_elbow) <= 1 + REACH_TOLERANCE
    theta2 = elbow * np.arccos(np.clip(cos_elbow, -1.0, 1.0))
    theta1 = np.arctan2(offset[:, 1], offset[:, 0]) - np.arctan2(second * np.sin(theta2), first + second * np.cos(theta2))
    theta1[~reachable] = np.nan
    theta2[~reachable] = np.nan
    return theta1, theta2, reachable


def _rotated(vector: tuple[float, float], angle: Array) -> Array:
    """R(φ)·b for each angle φ (N,): a platform-frame vector in the world frame, shape (N, 2)."""
    bx, by = vector
    cos, sin = np.cos(angle), np.sin(angle)
    return np.stack([cos * bx - sin * by, sin * bx + cos * by], axis=1)


def _wrap(angle: Array) -> Array:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def follow_branches(candidates: Array, reachable: npt.NDArray[np.bool_], start: int) -> tuple[Array, npt.NDArray[np.int8]]:
    """Choose, point by point, the branch that continues the path smoothly.

    Parameters
    ----------
    candidates : Array, shape (N, 2, k)
        Joint angles of the k joints of one chain for branch +1 (index 0) and
        −1 (index 1).
    reachable : ndarray of bool, shape (N,)
    start : int
        +1 or −1: the branch at the first reachable point.

    Returns
    -------
    angles : Array, shape (N, k)
        Unwrapped along the path (continuous where the path is).
    elbow : ndarray of int8, shape (N,)
        The branch chosen at each point. At a fully extended or retracted
        pose both branches coincide, and the prediction from the two previous
        points carries the path into the other branch (the elbow angle passes
        through 0 or π and its sign flips).
    """
    count, _, n_joints = candidates.shape
    angles = np.full((count, n_joints), np.nan)
    elbow = np.zeros(count, dtype=np.int8)
    history: list[Array] = []
    for k in range(count):
        if not reachable[k]:
            history = []
            continue
        if not history:
            choice = 0 if start > 0 else 1
            chosen = candidates[k, choice]
        else:
            prediction = history[-1] if len(history) == 1 else 2 * history[-1] - history[-2]
            options = [history[-1] + _wrap(candidates[k, b] - history[-1]) for b in (0, 1)]
            distances = [np.abs(option - prediction).sum() for option in options]
            choice = int(np.argmin(distances))
            chosen = options[choice]
        angles[k] = chosen
        elbow[k] = 1 if choice == 0 else -1
        history = (history + [chosen])[-2:]
    return angles, elbow


class HybridMechanism(Mechanism):
    """n planar chains acting in parallel on one object (section II).

    Parameters
    ----------
    chains : sequence of PlanarChain
    task : {'point', 'platform'}
        'point': d = 2, the chains meet at the object point (a passive
        revolute joint). 'platform': d = 3 (x, y, φ), each chain attached at
        its own point of a rigid platform.
    elbows : sequence of int, optional
        Default branch (+1/−1, the sign of each chain's elbow angle).
    name : str
    """

    def __init__(
        self,
        chains: Sequence[PlanarChain],
        *,
        task: str = "point",
        elbows: Sequence[int] | None = None,
        name: str = "hybrid",
    ) -> None:
        if task not in ("point", "platform"):
            raise ValueError(f"task must be 'point' or 'platform'; got {task!r}")
        chains = tuple(chains)
        if not chains:
            raise ValueError("a hybrid mechanism needs at least one chain")
        self.chains = chains
        self.task = task
        self.task_dim = 2 if task == "point" else 3
        self.joints_per_chain = self.task_dim
        for index, chain in enumerate(chains):
            bad = [j for j in chain.actuated if not 0 <= j < self.joints_per_chain]
            if bad:
                raise ValueError(
                    f"chain {index}: actuated joint indices {bad} do not exist; a {task} chain has joints "
                    f"0..{self.joints_per_chain - 1}"
                )
        elbows = tuple(1 for _ in chains) if elbows is None else tuple(int(e) for e in elbows)
        if len(elbows) != len(chains) or any(e not in (1, -1) for e in elbows):
            raise ValueError(f"elbows must give +1 or -1 for each of the {len(chains)} chains; got {elbows!r}")
        self.elbows = elbows
        self.name = name
        self.n_actuators = sum(len(chain.actuated) for chain in chains)

    @property
    def rotational_coordinates(self) -> tuple[int, ...]:
        """φ of a platform; none for a point."""
        return (2,) if self.task_dim == 3 else ()

    @property
    def characteristic_length(self) -> float | None:
        """A platform's radius: the farthest chain attachment from its origin (m); None for a point."""
        if self.task_dim != 3:
            return None
        radius = max(float(np.hypot(*chain.attachment)) for chain in self.chains)
        return radius if radius > 0 else None

    @property
    def actuator_labels(self) -> list[str]:
        labels, counter = [], 0
        for chain in self.chains:
            for joint in chain.actuated:
                labels.append(f"θ{counter + joint + 1}")
            counter += self.joints_per_chain
        return labels

    @property
    def chain_of_actuator(self) -> tuple[int, ...]:
        return tuple(i for i, chain in enumerate(self.chains) for _ in chain.actuated)

    def describe(self) -> str:
        parts = [
            f"chain {i + 1}: base {chain.base}, links {chain.link_lengths}, actuated {tuple(j + 1 for j in chain.actuated)}"
            for i, chain in enumerate(self.chains)
        ]
        return f"{self.name} ({self.task}, d = {self.task_dim}, r = {self.n_actuators}): " + "; ".join(parts)

    def _attachment_points(self, poses: Array) -> list[Array]:
        if self.task == "point":
            return [poses for _ in self.chains]
        return [poses[:, :2] + _rotated(chain.attachment, poses[:, 2]) for chain in self.chains]

    def inverse_kinematics(
        self, points: npt.ArrayLike, *, branch: str = "fixed", elbows: Sequence[int] | None = None
    ) -> tuple[Array, npt.NDArray[np.bool_], npt.NDArray[np.int8]]:
        """Joint angles of every chain at task points.

        Parameters
        ----------
        points : array_like, shape (N, d)
            Object positions (x, y), or platform poses (x, y, φ).
        branch : {'fixed', 'follow'}
            'fixed' keeps each chain's elbow sign; 'follow' treats the points
            as an ordered path and lets the branch follow by continuity from
            the starting signs (see :func:`follow_branches`).
        elbows : sequence of int, optional
            Elbow signs (the fixed ones, or the starting ones); default the
            mechanism's.

        Returns
        -------
        angles : Array, shape (N, n_chains · d), NaN where unreachable
        reachable : ndarray of bool, shape (N,)
        elbow : ndarray of int8, shape (N, n_chains)
        """
        if branch not in ("fixed", "follow"):
            raise ValueError(f"branch must be 'fixed' or 'follow'; got {branch!r}")
        poses = as_points(points, self.task_dim)
        signs = self.elbows if elbows is None else tuple(int(e) for e in elbows)
        if len(signs) != len(self.chains) or any(e not in (1, -1) for e in signs):
            raise ValueError(f"elbows must give +1 or -1 for each of the {len(self.chains)} chains; got {signs!r}")
        count = poses.shape[0]
        angles = np.full((count, len(self.chains) * self.joints_per_chain), np.nan)
        reachable = np.isfinite(poses).all(axis=1)
        elbow = np.zeros((count, len(self.chains)), dtype=np.int8)
        targets = self._attachment_points(poses)
        per_chain = []
        for index, (chain, target) in enumerate(zip(self.chains, targets)):
            candidates, chain_reach = [], None
            for sign in (1, -1):
                theta1, theta2, ok = two_link_inverse(target, np.array(chain.base), chain.link_lengths, np.full(count, sign))
                joints = [theta1, theta2]
                if self.task == "platform":
                    joints.append(poses[:, 2] - theta1 - theta2)
                candidates.append(np.stack(joints, axis=1))
                chain_reach = ok
            stacked = np.stack(candidates, axis=1)
            if branch == "follow":
                chosen, chosen_elbow = follow_branches(stacked, chain_reach & reachable, signs[index])
            else:
                chosen = stacked[:, 0 if signs[index] > 0 else 1]
                chosen_elbow = np.where(chain_reach, signs[index], 0).astype(np.int8)
            per_chain.append(chosen)
            elbow[:, index] = chosen_elbow
            reachable &= chain_reach
        for index, chosen in enumerate(per_chain):
            angles[:, index * self.joints_per_chain : (index + 1) * self.joints_per_chain] = chosen
        angles[~reachable] = np.nan
        elbow[~reachable] = 0
        return angles, reachable, elbow

    def joint_positions(self, angles: npt.ArrayLike) -> Array:
        """Forward kinematics: joint centres of every chain.

        Parameters
        ----------
        angles : array_like, shape (N, n_chains · d)

        Returns
        -------
        Array, shape (N, n_chains, 3, 2)
            Base joint, elbow joint and the chain's end (the object point, or
            its attachment point on the platform).
        """
        angles = np.asarray(angles, dtype=np.float64)
        if angles.ndim == 1:
            angles = angles[None]
        expected = len(self.chains) * self.joints_per_chain
        if angles.ndim != 2 or angles.shape[1] != expected:
            raise ValueError(f"angles must have shape (N, {expected}); got shape {angles.shape}")
        count = angles.shape[0]
        positions = np.empty((count, len(self.chains), 3, 2))
        for index, chain in enumerate(self.chains):
            theta = angles[:, index * self.joints_per_chain : (index + 1) * self.joints_per_chain]
            first, second = chain.link_lengths
            positions[:, index, 0] = chain.base
            positions[:, index, 1] = positions[:, index, 0] + first * _unit(theta[:, 0])
            positions[:, index, 2] = positions[:, index, 1] + second * _unit(theta[:, 0] + theta[:, 1])
        return positions

    def sketch(self, point: Array, kinematics: Kinematics, index: int) -> list[Array]:
        """Each chain as base → elbow → end, and the platform outline when there is one."""
        if not kinematics.reachable[index]:
            return []
        positions = self.joint_positions(kinematics.angles[index])[0]
        lines = [positions[chain] for chain in range(len(self.chains))]
        if self.task == "platform":
            ends = positions[:, 2]
            lines.append(np.vstack([ends, ends[:1]]))
        return lines

    def forward(self, angles: npt.ArrayLike) -> Array:
        """Task coordinates reached by each chain, shape (N, n_chains, d).

        For a consistent configuration every chain gives the same point (or
        pose); the tests use this to check the inverse kinematics.
        """
        angles = np.asarray(angles, dtype=np.float64)
        if angles.ndim == 1:
            angles = angles[None]
        ends = self.joint_positions(angles)[:, :, 2]
        if self.task == "point":
            return ends
        result = np.empty(ends.shape[:2] + (3,))
        for index, chain in enumerate(self.chains):
            theta = angles[:, index * 3 : (index + 1) * 3]
            phi = theta.sum(axis=1)
            result[:, index, :2] = ends[:, index] - _rotated(chain.attachment, phi)
            result[:, index, 2] = _wrap(phi)
        return result

    def chain_jacobians(self, angles: npt.ArrayLike) -> Array:
        """ⁱJ (eq. 1) of every chain, shape (N, n_chains, d, d).

        Column j of ⁱJ is the rate of the task coordinates per unit rate of
        joint j: for a revolute joint at q_j, the object's reference point p
        moves with (−(p − q_j)_y, (p − q_j)_x) and, for a platform, φ with 1.
        """
        angles = np.asarray(angles, dtype=np.float64)
        if angles.ndim == 1:
            angles = angles[None]
        positions = self.joint_positions(angles)
        reference = self.forward(angles)
        count = angles.shape[0]
        jacobians = np.zeros((count, len(self.chains), self.task_dim, self.joints_per_chain))
        for index in range(len(self.chains)):
            point = reference[:, index, :2]
            for joint in range(self.joints_per_chain):
                lever = point - positions[:, index, joint]
                jacobians[:, index, 0, joint] = -lever[:, 1]
                jacobians[:, index, 1, joint] = lever[:, 0]
                if self.task == "platform":
                    jacobians[:, index, 2, joint] = 1.0
        return jacobians

    def force_maps(self, kinematics: Kinematics, index: npt.NDArray[np.intp]) -> tuple[Array, Array, Array]:
        """The statics in the chains' forces at points ``index``: τ = A f, P f = 0, G f = w.

        f stacks each chain's force on the object (a force at the object
        point, or a wrench (fx, fy, m) at the platform's reference point);
        joint j of chain i carries the torque ⁱJ[:, j] · fᵢ (the transpose of
        eq. 1), and G = [I I …] sums the chains' forces. Finite at kinematic
        singularities, where Γ is not (see :mod:`distributors.methods.paper.force_form`).

        Returns
        -------
        torque_map : Array, shape (M, r, n·d)
        passive_map : Array, shape (M, n·d − r, n·d)
        grasp_map : Array, shape (M, d, n·d)
        """
        jacobians = kinematics.chain_jacobians[index]
        count, dim = len(index), self.task_dim
        actuated_rows, passive_rows = [], []
        for chain_index, chain in enumerate(self.chains):
            for joint in range(self.joints_per_chain):
                row = np.zeros((count, len(self.chains) * dim))
                row[:, chain_index * dim : (chain_index + 1) * dim] = jacobians[:, chain_index, :, joint]
                (actuated_rows if joint in chain.actuated else passive_rows).append(row)
        empty = np.zeros((count, 0, len(self.chains) * dim))
        passive = np.stack(passive_rows, axis=1) if passive_rows else empty
        grasp = np.broadcast_to(np.tile(np.eye(dim), len(self.chains)), (count, dim, len(self.chains) * dim))
        return np.stack(actuated_rows, axis=1), passive, grasp

    def _gamma_rows(self, angles: Array, jacobians: Array) -> tuple[Array, Array]:
        """Γ and the cleared Γ (rows of adj ⁱJ), here from the chain Jacobians (eq. 3)."""
        adjugates = adjugate(np.nan_to_num(jacobians))  # (N, n, m, d): row j belongs to joint j
        dets = np.linalg.det(np.nan_to_num(jacobians))
        cleared_rows, gamma_rows = [], []
        for index, chain in enumerate(self.chains):
            for joint in chain.actuated:
                row = adjugates[:, index, joint]
                cleared_rows.append(row)
                with np.errstate(divide="ignore", invalid="ignore"):
                    gamma_rows.append(row / dets[:, index, None])
        return np.stack(gamma_rows, axis=1), np.stack(cleared_rows, axis=1)

    def gamma_at(
        self, angles: npt.ArrayLike, *, reachable: npt.NDArray[np.bool_] | None = None, elbow: npt.NDArray[np.int8] | None = None
    ) -> Kinematics:
        """Γ (eq. 4) at given joint angles (N, n_chains · d).

        Rows where a chain's Jacobian is singular (σ_min/σ_max ≤
        KINEMATIC_RCOND) or an angle is not finite are NaN and masked.
        """
        angles = np.asarray(angles, dtype=np.float64)
        if angles.ndim == 1:
            angles = angles[None]
        if reachable is None:
            reachable = np.isfinite(angles).all(axis=1)
        jacobians = self.chain_jacobians(angles)
        jacobians[~reachable] = np.nan
        gamma, cleared = self._gamma_rows(angles, jacobians)
        rcond = chain_rcond(jacobians, reachable)
        kinematic_singular = reachable & (np.nan_to_num(rcond, nan=0.0) <= KINEMATIC_RCOND).any(axis=1)
        gamma[~(reachable & ~kinematic_singular)] = np.nan
        cleared[~reachable] = np.nan
        if elbow is None:
            elbow = np.zeros((angles.shape[0], len(self.chains)), dtype=np.int8)
            for index in range(len(self.chains)):
                elbow[:, index] = np.sign(np.sin(angles[:, index * self.joints_per_chain + 1])).astype(np.int8)
        return Kinematics(
            gamma=gamma,
            reachable=reachable.copy(),
            kinematic_singular=kinematic_singular,
            angles=angles,
            chain_jacobians=jacobians,
            cleared_gamma=cleared,
            chain_rcond=rcond,
            elbow=elbow,
        )

    def gamma(self, points: npt.ArrayLike, *, ordered: bool = False, elbows: Sequence[int] | None = None) -> Kinematics:
        """Γ (eq. 4) at task points; unreachable points are NaN and masked, never an exception.

        Parameters
        ----------
        points : array_like, shape (N, d)
        ordered : bool
            Treat the points as a path: branches follow by continuity
            (``branch='follow'``); otherwise each chain keeps its elbow sign.
        elbows : sequence of int, optional
            Elbow signs (fixed, or at the start of the path).
        """
        angles, reachable, elbow = self.inverse_kinematics(points, branch="follow" if ordered else "fixed", elbows=elbows)
        return self.gamma_at(angles, reachable=reachable, elbow=elbow)
