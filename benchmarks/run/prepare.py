"""A case made ready to run: Γ at every point, the singularity analysis, the crossings, and the case's files.

What depends only on the case (not on any distributor) is computed once
here and written once per run: ``cases/<case>.json`` (what the report needs
to draw it) and ``analysis/<case>.csv.gz`` (per point, the singularity
indices of every primary set and chain, and the basic solutions u_S).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.analysis.workspace import friction_feasibility, workspace_columns
from benchmarks.mechanisms import Kinematics, SingularityAnalysis, analyse_singularities, crossings
from benchmarks.mechanisms.dual_arm import DualArm2R
from benchmarks.mechanisms.fig2 import singular_configurations
from benchmarks.mechanisms.singularities import Crossing
from benchmarks.run.fingerprints import case_fingerprint, cone_arrays
from benchmarks.run.pool import forked_map
from benchmarks.suite.cases import PAPER_SUBFIGURES, Case
from distributors.core.problem import Array
from distributors.geometry.cones import FrictionCones
from distributors.geometry.primary_sets import basic_solutions, primary_sets
from distributors.kernels.warmup import EVERYTHING, Scope
from run_format import RunPaths, write_csv, write_json

SKETCH_POSITIONS = (0.0, 0.25, 0.5, 0.75, 1.0)
"""Where along a path the report draws the mechanism (nearest solvable point)."""


@dataclass
class PreparedCase:
    """A case with its kinematics, singularity analysis and path crossings, computed once."""

    case: Case
    kinematics: Kinematics
    analysis: SingularityAnalysis
    crossings: list[Crossing]
    fingerprint: str = ""
    """:func:`benchmarks.run.fingerprints.case_fingerprint` of the case and its Γ."""
    cones: FrictionCones | None = None
    """The friction cones of the mechanism's point contacts at every point, or None (:meth:`Mechanism.friction_cones`)."""
    windows: dict[int, Any] = field(default_factory=dict, repr=False, compare=False)
    """Refined coarse intervals of the path (points, s, kinematics), kept for every load and method whose windows
    cover them (:mod:`benchmarks.analysis.continuity`)."""
    load_cones: dict[int, FrictionCones | None] = field(default_factory=dict, repr=False, compare=False)
    """The cones of each load where they depend on it (:meth:`cones_for`)."""

    def cones_for(self, load_index: int) -> FrictionCones | None:
        """The cones of load ``load_index``: :attr:`cones`, or where the contact forces depend on the load
        (:attr:`Mechanism.cones_depend_on_load`), the cones at that load's task wrench (made once per load)."""
        mechanism = self.case.mechanism
        if not mechanism.cones_depend_on_load:
            return self.cones
        if load_index not in self.load_cones:
            wrench = self.case.task_wrench(load_index)
            self.load_cones[load_index] = self.case.scheduled_cones(
                mechanism.friction_cones(self.kinematics, self.case.points, wrench)
            )
        return self.load_cones[load_index]

    def lifted_torques(self) -> tuple[np.ndarray, Array] | None:
        """Where the schedule lifts chains (N, r) and their torques there, g(q) (:mod:`benchmarks.suite.schedules`);
        None without a schedule."""
        case = self.case
        if case.schedule is None:
            return None
        return case.schedule.lifted_torques(self.kinematics, case.chain_actuators, case.parameter)

    @property
    def crossing_s(self) -> Array:
        """The path parameter s of every crossing (empty for grids)."""
        if self.case.layout != "path" or self.case.parameter is None:
            return np.zeros(0)
        positions = np.array([crossing.position for crossing in self.crossings])
        return np.interp(positions, np.arange(self.case.count), self.case.parameter) if positions.size else positions


def prepare_case(case: Case) -> PreparedCase:
    """Γ, the singularity analysis and (for paths) the singularity crossings of ``case``."""
    return _prepared(case, _derived(case))


def _prepared(case: Case, parts: tuple) -> PreparedCase:
    kinematics, analysis, found, fingerprint, cones, load_cones = parts
    return PreparedCase(case, kinematics, analysis, found, fingerprint, cones, load_cones=load_cones)


def _derived(case: Case) -> tuple:
    """What :func:`prepare_case` computes, arrays only, so that a worker process can send them back: the kinematics,
    the analysis, the crossings, the fingerprint, the cones, and the cones of each load where they depend on it
    (made here once: the fingerprint hashes them, and :meth:`PreparedCase.cones_for` hands them out)."""
    kinematics = case.kinematics()
    analysis = analyse_singularities(case.mechanism, kinematics)
    found = crossings(case.mechanism, analysis) if case.layout == "path" else []
    mechanism = case.mechanism
    cones = None if mechanism.cones_depend_on_load else case.scheduled_cones(mechanism.friction_cones(kinematics, case.points))
    load_cones = {}
    if mechanism.cones_depend_on_load:
        load_cones = {
            k: case.scheduled_cones(mechanism.friction_cones(kinematics, case.points, case.task_wrench(k)))
            for k in range(len(case.loads))
        }
    fingerprint = case_fingerprint(case, kinematics.gamma, problem_arrays(case, kinematics, cones, load_cones))
    return kinematics, analysis, found, fingerprint, cones, load_cones


def problem_arrays(
    case: Case, kinematics: Kinematics, cones: FrictionCones | None, load_cones: dict[int, FrictionCones | None] | None = None
) -> list[Array]:
    """What the distributors are handed besides Γ and the limits, for the case's fingerprint: each load's wrench as
    supplied (the object's weight and inertial load, the chains' weight) and the friction cones (``load_cones``,
    per load, where they depend on it)."""
    arrays = [np.asarray(case.wrench(k, kinematics=kinematics), dtype=np.float64) for k in range(len(case.loads))]
    for each in [cones, *(load_cones or {}).values()]:
        arrays += cone_arrays(each)
    return arrays


def prepare_cases(cases: Sequence[Case], workers: int = 1, scope: Scope = EVERYTHING) -> list[PreparedCase]:
    """:func:`prepare_case` of every case, on ``workers`` forked processes (the cases' mechanisms stay here: only the
    arrays travel back)."""
    derived = forked_map(lambda index: _derived(cases[index]), len(cases), workers, scope)
    return [_prepared(case, parts) for case, parts in zip(cases, derived)]


MAX_SET_POINTS = 2_000_000
"""Default bound on the singularity analysis of a case: primary sets C(r, d) times points. It keeps about 400 bytes
per set and point (its indices and the sets' submatrices), so the bound is about 0.8 GB; the built-in cases need at
most 0.4 million (the two Pandas' grid), and a 24-actuator robot's 134,596 sets reach it at 15 points."""


def analysis_size(case: Case) -> tuple[int, int]:
    """The primary sets of the case's Γ and the set-points (sets × points) its singularity analysis will hold, from the
    mechanism alone, before anything is computed: d is the chains' (:func:`~benchmarks.mechanisms.urdf.statics.task_dimension`)
    where they say it, and the worst d where it follows from the configuration."""
    from math import comb

    from benchmarks.mechanisms.urdf.statics import task_dimension

    mechanism = case.mechanism
    widths = getattr(mechanism, "chain_widths", None)
    columns = mechanism.task_dim if widths is None else task_dimension(widths)
    r = mechanism.n_actuators
    sets = comb(r, min(columns, r)) if columns is not None else comb(r, r // 2)
    return sets, sets * case.count


def check_analysis_sizes(cases: Sequence[Case], bound: int | None = MAX_SET_POINTS) -> None:
    """Refuse, before any work, a case whose singularity analysis would exceed ``bound`` set-points (None: no bound),
    naming the case, its C(r, d) and the option that raises the bound."""
    for case in cases if bound is not None else ():
        sets, size = analysis_size(case)
        if size > bound:
            raise ValueError(
                f"case {case.name!r}: its singularity analysis covers {sets:,} primary sets × {case.count:,} points = "
                f"{size:,} set-points, beyond the bound of {bound:,} (about 400 bytes each). Raise it with "
                "--max-set-points N (0: no bound), use fewer points, or fewer actuators"
            )


def described_loads(case: Case) -> list[str]:
    """Each load's label with what the case adds to it: the object's weight, its inertial load along a timed path,
    and the chains' own weight (so that a case with ``weight = true`` is not shown as 'w=(0, 0, 0, 0, 0, 0)')."""
    added = []
    if case.inertial is not None:
        added.append("its inertial load")
    if getattr(case.mechanism, "chain_weight", False):
        added.append("the chains' own weight")
    described = []
    for label in case.load_labels:
        parts = [label] + (["the object's weight"] if case.weight and "weight" not in label.lower() else []) + added
        described.append(" + ".join(parts))
    return described


def set_tag(label: str) -> str:
    """A primary set's label as used in column and file names: '1,3' → '1-3'."""
    return label.replace(",", "-")


def coordinate_frame(case: Case) -> dict[str, Array]:
    """The per-point columns that locate a point: ``point``, ``s`` and the task coordinates."""
    columns: dict[str, Array] = {"point": np.arange(case.count)}
    columns["s"] = case.parameter if case.parameter is not None else np.full(case.count, np.nan)
    if case.time is not None:
        columns["t"] = case.time
    for index, name in enumerate(case.mechanism.coordinate_names):
        columns[name] = case.points[:, index]
    return columns


def analysis_frame(prepared: PreparedCase) -> pd.DataFrame:
    """Per point: the singularity indices of every primary set and chain, the basic solutions u_S, and for bounded
    cases the workspace columns of :mod:`benchmarks.analysis.workspace` (capacity margin, wrench feasibility and closure).

    u_S (eq. 9) is given for the case's first load, as columns
    ``u_<set>_tau<i>`` with i the actuator (the paper's u_ij,1 and u_ij,2).
    With more than :data:`PER_SET_COLUMNS_MAX` primary sets (924 for r = 12,
    d = 6) the per-set columns and u_S are left out: the analysis still
    finds the nearest static singularity over every set (``nearest_static``,
    ``nearest_static_set``), but thousands of columns per point would make
    the file tens of MB and tell a reader nothing a figure could show.
    """
    case, analysis = prepared.case, prepared.analysis
    columns: dict[str, Any] = {"case": case.name, **coordinate_frame(case)}
    columns["kind"] = analysis.kind
    columns["nearest_static"] = analysis.nearest_static
    labels = np.array([set_tag(label) for label in analysis.set_labels] + [""])
    columns["nearest_static_set"] = labels[analysis.nearest_static_set]
    columns["nearest_kinematic"] = analysis.nearest_kinematic
    columns["nearest_kinematic_chain"] = np.where(analysis.nearest_kinematic_chain >= 0, analysis.nearest_kinematic_chain + 1, 0)
    per_set = len(analysis.set_labels) <= PER_SET_COLUMNS_MAX
    for index, label in enumerate(analysis.set_labels if per_set else ()):
        tag = set_tag(label)
        columns[f"det_{tag}"] = analysis.det[:, index]
        columns[f"cleared_det_{tag}"] = analysis.cleared_det[:, index]
        columns[f"mu_{tag}"] = analysis.mu[:, index]
        columns[f"rcond_{tag}"] = analysis.rcond[:, index]
        columns[f"static_distance_{tag}"] = analysis.static_distance[:, index]
    for chain in range(analysis.chain_rcond.shape[1]):
        columns[f"chain_det_{chain + 1}"] = analysis.chain_det[:, chain]
        columns[f"chain_rcond_{chain + 1}"] = analysis.chain_rcond[:, chain]
    columns.update(workspace_columns(case, prepared.kinematics))
    columns.update(friction_feasibility(case, prepared.kinematics, prepared.cones_for))
    columns.update(schedule_columns(case))
    gamma = prepared.kinematics.gamma
    n_actuators, task_dim = gamma.shape[-2:]
    if not per_set:
        return pd.DataFrame(columns)
    with np.errstate(invalid="ignore", divide="ignore"):
        solutions = basic_solutions(np.nan_to_num(gamma), case.wrench(0, kinematics=prepared.kinematics))
    solutions[~prepared.kinematics.valid] = np.nan
    for index, members in enumerate(primary_sets(n_actuators, task_dim)):
        tag = set_tag(analysis.set_labels[index])
        for actuator in members:
            columns[f"u_{tag}_tau{actuator + 1}"] = solutions[:, index, actuator]
    return pd.DataFrame(columns)


def schedule_columns(case: Case) -> dict[str, Any]:
    """Where the case's contacts follow a schedule: per chain, ``contact_<i>`` (1 in contact, 0 lifted) and
    ``activation_<i>``, and ``in_transition`` (1 in a transition window, or across an instant switch); none without."""
    if case.schedule is None:
        return {}
    columns: dict[str, Any] = {}
    touching, activation = case.schedule.contact(case.parameter), case.schedule.activation(case.parameter)
    for chain in range(touching.shape[1]):
        columns[f"contact_{chain + 1}"] = touching[:, chain].astype(int)
        columns[f"activation_{chain + 1}"] = activation[:, chain]
    columns["in_transition"] = case.schedule.in_transition(case.parameter).astype(int)
    return columns


PER_SET_COLUMNS_MAX = 84
"""The most primary sets whose per-set columns the analysis file holds (84 = C(9, 6), the three-finger grasp)."""


def case_metadata(prepared: PreparedCase, skipped: dict[str, str] | None = None) -> dict[str, Any]:
    """What the report needs to describe and draw a case (written to ``cases/<case>.json``).

    ``skipped`` maps the distributors of the run that the case leaves out to
    the reason (default: the case's own ``skip`` table).
    """
    case, kinematics = prepared.case, prepared.kinematics
    mechanism = case.mechanism
    sketches = []
    if case.layout == "path":
        solvable = np.flatnonzero(kinematics.valid)
        for position in SKETCH_POSITIONS:
            if solvable.size:
                index = int(solvable[np.argmin(np.abs(solvable - position * (case.count - 1)))])
                lines = mechanism.sketch(case.points[index], kinematics, index)
                sketches.append({"point": index, "lines": [line.tolist() for line in lines]})
    else:
        centre = np.flatnonzero(kinematics.valid)
        if centre.size:
            index = int(centre[centre.size // 2])
            sketches.append(
                {"point": index, "lines": [line.tolist() for line in mechanism.sketch(case.points[index], kinematics, index)]}
            )
    return {
        "name": case.name,
        "description": case.description,
        "mechanism": mechanism.describe(),
        "mechanism_type": type(mechanism).__name__,
        "ends": case.points[[0, -1]].tolist(),
        "schedule": None
        if case.schedule is None
        else {
            "lifted": [list(map(list, intervals)) for intervals in case.schedule.lifted],
            "window": case.schedule.window,
            "chains": [chain.name for chain in mechanism.chains],
            "describe": case.schedule.describe([chain.name for chain in mechanism.chains]),
        },
        "layout": case.layout,
        "figure": case.figure,
        "points": case.count,
        "coordinates": list(mechanism.coordinate_names),
        "actuators": mechanism.actuator_labels,
        "n_actuators": mechanism.n_actuators,
        "task_dim": mechanism.task_dim,
        "loads": case.loads.tolist(),
        "load_labels": described_loads(case),
        "contact_names": [
            f"{chain.name} ({chain.contact} contact)"
            for chain in getattr(mechanism, "chains", ())
            if getattr(chain, "contact", "rigid") != "rigid"
        ],
        "lower": None if case.lower is None else case.lower.tolist(),
        "upper": None if case.upper is None else case.upper.tolist(),
        "primary_sets": [set_tag(label) for label in prepared.analysis.set_labels],
        "per_set_columns": len(prepared.analysis.set_labels) <= PER_SET_COLUMNS_MAX,
        "singularity_names": {
            set_tag(label): name for label, name in zip(prepared.analysis.set_labels, prepared.analysis.case_labels)
        },
        "grid_axes": None if case.grid_axes is None else [axis.tolist() for axis in case.grid_axes],
        "grid_coordinates": None
        if case.grid_axes is None
        else [case.mechanism.coordinate_names[axis] for axis in case.grid_coordinates],
        "duration": None if case.time is None else float(case.time[-1] - case.time[0]),
        "characteristic_length": case.length,
        "dynamics": case.inertial is not None,
        "crossings": [
            {
                "s": float(s),
                "position": crossing.position,
                "set": set_tag(crossing.set_label),
                "case": crossing.case,
                "kind": crossing.kind,
            }
            for crossing, s in zip(prepared.crossings, prepared.crossing_s)
        ],
        "sketches": sketches,
        "singular_configurations": fig2_configurations(case),
        "ellipsoids": force_ellipsoids(prepared),
        "subfigures": PAPER_SUBFIGURES.get(case.figure, {}),
        "skip": dict(case.skip if skipped is None else skipped),
    }


def fig2_configurations(case: Case) -> list[dict[str, Any]] | None:
    """For a workspace grid of the dual arm: one configuration per case A–F of Table I (Fig. 2), found in the grid's box.

    None for other mechanisms, and for paths (the grids of the same mechanism carry them, once per report).
    """
    if not isinstance(case.mechanism, DualArm2R) or case.layout != "grid" or case.grid_axes is None:
        return None
    box = (float(case.grid_axes[0][0]), float(case.grid_axes[0][-1]), float(case.grid_axes[1][0]), float(case.grid_axes[1][-1]))
    return [
        {
            "set": set_tag(found.set_label),
            "case": found.case,
            "kind": found.kind,
            "point": found.point.tolist(),
            "joints": found.joints.tolist(),
            "collinear": list(found.collinear),
            "clearance": found.clearance,
        }
        for found in singular_configurations(case.mechanism, box)
    ]


ELLIPSOID_POINTS = 11
"""Points along a planar path at which the report draws each set's force ellipsoid (eq. 11)."""


def force_ellipsoids(prepared: PreparedCase) -> dict[str, Any] | None:
    """For a path with d = 2: at evenly spaced solvable points, each set's semi-axes σ₁ ≥ σ₂ and the angle of σ₁'s axis.

    Eq. (11): the wrenches that need ‖u_S‖ = 1 fill the ellipse with semi-axes
    the singular values of Γ_S along its right singular vectors. None for grids
    and for d ≠ 2 (the report draws planar ellipses only).
    """
    case, analysis = prepared.case, prepared.analysis
    if case.layout != "path" or case.mechanism.task_dim != 2:
        return None
    solvable = np.flatnonzero(prepared.kinematics.valid & np.isfinite(analysis.ellipsoid_lengths).all(axis=(1, 2)))
    if solvable.size == 0:
        return None
    targets = np.linspace(0, case.count - 1, ELLIPSOID_POINTS)
    chosen = sorted({int(solvable[np.argmin(np.abs(solvable - target))]) for target in targets})
    lengths = analysis.ellipsoid_lengths[chosen]  # (k, C, 2)
    first_axis = analysis.ellipsoid_directions[chosen][..., :, 0]  # (k, C, 2)
    angles = np.degrees(np.arctan2(first_axis[..., 1], first_axis[..., 0]))
    return {
        "points": chosen,
        "sets": {
            set_tag(label): [[float(lengths[k, c, 0]), float(lengths[k, c, 1]), float(angles[k, c])] for k in range(len(chosen))]
            for c, label in enumerate(analysis.set_labels)
        },
    }


def write_case_files(paths: RunPaths, prepared_cases: list[PreparedCase], skipped: list[dict[str, str]] | None = None) -> None:
    """``cases/<case>.json`` and ``analysis/<case>.csv.gz`` of every case (``skipped``: per case, see :func:`case_metadata`)."""
    for index, prepared in enumerate(prepared_cases):
        write_json(case_metadata(prepared, None if skipped is None else skipped[index]), paths.case_metadata(prepared.case.name))
        write_csv(analysis_frame(prepared), paths.analysis(prepared.case.name))
