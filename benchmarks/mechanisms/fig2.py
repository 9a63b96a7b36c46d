"""The six singular configurations of Fig. 2 (Table I), found on our geometry of the dual arm.

Table I names, for each primary set S, the three joint axes that are coplanar
when det Γ_S = 0; in the plane, the three joint centres are collinear. The
joints are numbered as in the paper: 1 and 2 the base and elbow of arm 1, 3
and 4 those of arm 2, 5 the object point. For each set this module finds one
reachable configuration on the set's zero locus, as far as it can from every
other set's singularity, so that a sketch shows that singularity alone:

- static sets (B–E): det of the set's cleared Γ (rows of adj ⁱJ, finite
  everywhere) changes sign across the locus; on horizontal lines of a grid
  over the workspace every sign change is bracketed and bisected to the root;
- kinematic sets (A, F): the arm is fully extended (θ = 0 at its elbow) or
  fully retracted (θ = π), so its tip lies on a circle about its base; the
  circles are sampled and the other arm's inverse kinematics closes the chain.

The candidate whose smallest row-normalised reciprocal condition number over
the other sets is largest is chosen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmarks.mechanisms.dual_arm import TABLE_I, DualArm2R
from benchmarks.mechanisms.singularities import row_normalised_rcond
from distributors.core.problem import Array
from distributors.geometry.primary_sets import primary_set_labels

COLLINEAR_JOINTS: dict[str, tuple[int, int, int]] = {
    "1,2": (1, 2, 5),
    "1,3": (2, 4, 5),
    "1,4": (2, 3, 5),
    "2,3": (1, 4, 5),
    "2,4": (1, 3, 5),
    "3,4": (3, 4, 5),
}
"""Table I's coplanar axes, by primary set: the joints (1–5) whose centres are collinear when det Γ_S = 0."""

GRID_LINES = 121
"""Horizontal lines (and points per line) of the search grid for the static loci."""

CIRCLE_SAMPLES = 720
"""Samples of each extended or retracted circle for the kinematic loci."""


@dataclass(frozen=True)
class SingularConfiguration:
    """One configuration of Fig. 2.

    Attributes
    ----------
    set_label : str
        The primary set, e.g. '1,3'.
    case : str
        Its letter in Table I (A–F).
    kind : str
        'kinematic' or 'static'.
    point : Array, shape (2,)
        The object point.
    angles : Array, shape (4,)
        θ1..θ4 (relative angles).
    joints : Array, shape (5, 2)
        Centres of joints 1–5.
    collinear : tuple of int
        The joints (1–5) that Table I says are aligned.
    clearance : float
        The smallest row-normalised reciprocal condition number of the other sets' cleared Γ_S here.
    """

    set_label: str
    case: str
    kind: str
    point: Array
    angles: Array
    joints: Array
    collinear: tuple[int, int, int]
    clearance: float


def joint_centres(mechanism: DualArm2R, angles: Array) -> Array:
    """Centres of joints 1–5 (base 1, elbow 1, base 2, elbow 2, object), shape (N, 5, 2)."""
    positions = mechanism.joint_positions(angles)  # (N, 2 chains, 3, 2)
    return np.stack([positions[:, 0, 0], positions[:, 0, 1], positions[:, 1, 0], positions[:, 1, 1], positions[:, 0, 2]], axis=1)


def _set_determinant(mechanism: DualArm2R, points: Array, set_index: int) -> Array:
    kinematics = mechanism.gamma(points)
    cleared = np.nan_to_num(kinematics.cleared_gamma)
    members = [int(x) - 1 for x in primary_set_labels(mechanism.n_actuators, mechanism.task_dim)[set_index].split(",")]
    sub = cleared[:, members]
    value = sub[:, 0, 0] * sub[:, 1, 1] - sub[:, 0, 1] * sub[:, 1, 0]
    return np.where(kinematics.reachable, value, np.nan)


def _static_candidates(mechanism: DualArm2R, set_index: int, box: tuple[float, float, float, float]) -> Array:
    """Object points on the zero locus of det (cleared Γ_S), bisected from the sign changes along grid lines, shape (K, 2)."""
    xs, ys = np.linspace(box[0], box[1], GRID_LINES), np.linspace(box[2], box[3], GRID_LINES)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    values = _set_determinant(mechanism, grid, set_index).reshape(GRID_LINES, GRID_LINES)
    row, column = np.nonzero(np.sign(values[:, :-1]) * np.sign(values[:, 1:]) < 0)
    low, high = xs[column].copy(), xs[column + 1].copy()
    y = ys[row]
    low_value = values[row, column]
    for _ in range(60):
        middle = 0.5 * (low + high)
        value = _set_determinant(mechanism, np.stack([middle, y], axis=1), set_index)
        same = np.sign(value) == np.sign(low_value)
        low, low_value = np.where(same, middle, low), np.where(same, value, low_value)
        high = np.where(same, high, middle)
    return np.stack([0.5 * (low + high), y], axis=1)


def _kinematic_candidates(mechanism: DualArm2R, chain: int) -> Array:
    """Joint angles (K, 4) with arm ``chain`` fully extended or retracted and the other arm closing the chain."""
    base = np.array(mechanism.chains[chain].base)
    angle = np.linspace(-np.pi, np.pi, CIRCLE_SAMPLES, endpoint=False)
    first, second = mechanism.chains[chain].link_lengths
    candidates = []
    for elbow_angle in (0.0, np.pi):
        reach = np.hypot(first + second * np.cos(elbow_angle), second * np.sin(elbow_angle))
        tips = base + reach * np.stack([np.cos(angle), np.sin(angle)], axis=1)
        angles = mechanism.inverse_kinematics(tips)[0]
        heading = angle if elbow_angle == 0.0 else angle + np.pi * (first < second)
        angles[:, 2 * chain] = heading
        angles[:, 2 * chain + 1] = elbow_angle
        candidates.append(angles[np.isfinite(angles).all(axis=1)])
    return np.concatenate(candidates)


def singular_configurations(mechanism: DualArm2R, box: tuple[float, float, float, float]) -> list[SingularConfiguration]:
    """One configuration per primary set of Table I, each on its set's singular locus and clear of the others.

    Parameters
    ----------
    mechanism : DualArm2R
    box : (x0, x1, y0, y1)
        Where to search for the static loci (e.g. the reachable box of the workspace grid).
    """
    labels = primary_set_labels(mechanism.n_actuators, mechanism.task_dim)
    found = []
    for set_index, label in enumerate(labels):
        letter, kind, _ = TABLE_I[label]
        if kind == "kinematic":
            angles = _kinematic_candidates(mechanism, 0 if label == "1,2" else 1)
        else:
            points = _static_candidates(mechanism, set_index, box)
            angles = mechanism.inverse_kinematics(points)[0]
            angles = angles[np.isfinite(angles).all(axis=1)]
        if not len(angles):
            continue
        kinematics = mechanism.gamma_at(angles)
        rcond = row_normalised_rcond(kinematics.cleared_gamma)  # (K, C)
        others = np.delete(rcond, set_index, axis=1).min(axis=1)
        best = int(np.argmax(others))
        joints = joint_centres(mechanism, angles[best : best + 1])[0]
        found.append(
            SingularConfiguration(
                set_label=label,
                case=letter,
                kind=kind,
                point=joints[4],
                angles=angles[best],
                joints=joints,
                collinear=COLLINEAR_JOINTS[label],
                clearance=float(others[best]),
            )
        )
    return found
