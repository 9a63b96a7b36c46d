"""Built-in cases whose contacts are made and broken along the path (:mod:`benchmarks.suite.schedules`).

- ``solo12-crawl-path``: Solo12 crawling in place, one foot in the air at a time (a crawl: duty factor 0.85), its
  body circling over the support triangle of the three feet down, so that its weight moves between support polygons.
- ``dual-ur5-release-path``: two UR5 carry the box together, then arm 2 lets go and arm 1 takes the whole load.
- ``allegro-regrasp-path``: an Allegro hand (4-joint fingers, each with a self-motion) turns an object in its grasp
  while the index finger lets go and grasps again; the thumb, middle and ring fingers hold the object meanwhile.

Why a hand of four fingers and not TriFinger's three: with point contacts, two fingers cannot hold a cube against
gravity. The line through their contacts is an axis the grasp cannot resist turning about (the grasp has rank 5); where
it misses the cube's centre the weight turns the cube about it, and where it passes through the centre Γ is still of
rank 5, which no primary set can invert. Soft fingertips would hold it by torsion, but a soft fingertip's chain has 5
joints, whose structure carries the torsion, and lifting one changes d (:meth:`ContactSchedule.kinematics`).

All three carry the chains' own weight and the object's inertia along the timed path. What is simplified is said in each
description: a lifted foot or a released flange stays where its contact was, and a lifted fingertip follows its contact
point on the moving object without touching it (no swing motion, so no swing dynamics), each holding itself with its
own gravity torques.
"""

from __future__ import annotations

import numpy as np

from benchmarks.mechanisms.cable_platform import GRAVITY
from benchmarks.mechanisms.urdf.robots import (
    ALLEGRO_TORQUE,
    SOLO12_MASS,
    SOLO12_TORQUE,
    UR5_TORQUE,
    allegro_hand,
    dual_ur5,
    solo12,
)
from benchmarks.suite.cable_cases import weight_disturbances
from benchmarks.suite.case import Case
from benchmarks.suite.schedules import ContactSchedule, gait
from benchmarks.suite.spatial_cases import SKIP_MANY_SETS, SKIP_SLOW, allegro_motion
from benchmarks.suite.trajectories import waypoint_trajectory

CRAWL_POINTS = 241
CRAWL_SECONDS = 4.0
"""One crawl cycle: each foot in the air for 0.6 s."""
CRAWL_DUTY = 0.85
CRAWL_RADIUS = 0.05
"""m: the body's circle about the stance centre; the centre of mass stays about this far inside each support triangle."""
CRAWL_HEIGHT = 0.22
CRAWL_WINDOW = 0.04
"""The transition window in s (0.16 s): over it a foot is loaded after touch-down and unloaded before lift-off."""
CRAWL_ORDER = ("FL", "FR", "HR", "HL")
"""The feet lift in turn around the body, clockwise seen from above, each when the body is farthest from it."""

TRANSITION_REMEDIES = ("socp-normal-ramp", "socp-weight-ramp", "socp-smooth")


def _circle(count: int, seconds: float, radius: float, start_angle: float, height: float):
    """Poses, velocities, accelerations of the body on a horizontal circle, clockwise, one turn in ``seconds``."""
    s = np.linspace(0.0, 1.0, count)
    omega = -2 * np.pi / seconds
    angle = start_angle + omega * s * seconds
    poses = np.zeros((count, 6))
    poses[:, 0], poses[:, 1], poses[:, 2] = radius * np.cos(angle), radius * np.sin(angle), height
    velocities, accelerations = np.zeros_like(poses), np.zeros_like(poses)
    velocities[:, 0], velocities[:, 1] = -radius * omega * np.sin(angle), radius * omega * np.cos(angle)
    accelerations[:, 0], accelerations[:, 1] = -radius * omega**2 * np.cos(angle), -radius * omega**2 * np.sin(angle)
    return s, s * seconds, poses, velocities, accelerations


def solo12_crawl_path(
    window: float = CRAWL_WINDOW, *, friction: float = 0.6, radius: float = CRAWL_RADIUS, height: float = CRAWL_HEIGHT
) -> Case:
    """Solo12 crawling in place: one cycle, each foot lifted for 15 % of it, made and broken over ``window`` of s.

    ``friction`` (μ of the feet), ``radius`` of the body's circle and its ``height`` (m) are those of the built-in case
    by default; :mod:`benchmarks.analysis.variants` changes them one at a time to measure the transition claim again.
    """
    mechanism = solo12(friction=friction)
    legs = [chain.name for chain in mechanism.chains]
    # foot k lifts when the body is opposite it: the body starts between HL and FL and turns clockwise
    feet = {leg: np.arctan2(*reversed(mechanism.chains[legs.index(leg)].contact_point[:2])) for leg in legs}
    start = feet["FL"] + np.pi + np.pi / 4  # a quarter turn before the body is opposite FL
    s, time, poses, velocities, accelerations = _circle(CRAWL_POINTS, CRAWL_SECONDS, radius, start, height)
    centres = {leg: (number + 0.5) / len(CRAWL_ORDER) for number, leg in enumerate(CRAWL_ORDER)}
    phases = [(centres[leg] - (1 + CRAWL_DUTY) / 2) % 1.0 for leg in legs]
    schedule = gait(len(legs), 1.0, CRAWL_DUTY, phases, window)
    loads, labels = weight_disturbances(round(0.05 * SOLO12_MASS * GRAVITY, 3), 0.25)
    upper = np.full(mechanism.n_actuators, float(SOLO12_TORQUE))
    description = (
        f"{mechanism.name} (r = 12, d = 6, with the chains' own weight), crawling in place in {CRAWL_SECONDS:g} s: the body "
        f"circles {radius * 100:g} cm about the stance centre at {height * 100:g} cm (with its inertia) while "
        f"each foot in turn ({', '.join(CRAWL_ORDER)}) is lifted when the body is farthest from it; {schedule.describe(legs)}; "
        "a lifted foot stays at its footprint holding its own weight (no swing motion modelled); "
        f"{len(loads)} loads, |τ| ≤ {SOLO12_TORQUE:g} N·m, μ = {friction:g}"
    )
    inertial = mechanism.inertial_wrench(poses, velocities, accelerations)
    return Case(
        "solo12-crawl-path", description, mechanism, poses, "path", loads, labels, -upper, upper, parameter=s,
        follow_branch=True, weight=True, skip={**SKIP_SLOW, **SKIP_MANY_SETS}, distributors=(), time=time, inertial=inertial,
        schedule=schedule,
    )  # fmt: skip


RELEASE_POINTS = 121
RELEASE_SECONDS = 2.0
RELEASE_AT = 0.5
"""s: arm 2 lets go halfway along the carry."""


def dual_ur5_release_path() -> Case:
    """Two UR5 carry the box 10 cm forward and 10 cm up in 2 s; at s = 0.5 arm 2 lets go (instantly) and arm 1 carries
    the rest alone (r = 6 = d: its torques are then unique)."""
    mechanism = dual_ur5()
    path = ((0.4, 0.0, 0.3, 0.0, 0.0, 0.0), (0.5, 0.0, 0.4, 0.0, 0.0, 0.0))
    timed = waypoint_trajectory(list(path), [RELEASE_SECONDS], RELEASE_SECONDS / (RELEASE_POINTS - 1))
    schedule = ContactSchedule(((), ((RELEASE_AT, 1.0),)), 0.0)
    loads, labels = weight_disturbances(3.0, 1.0)
    upper = np.tile(UR5_TORQUE, 2)
    description = (
        f"{mechanism.name} (r = 12, d = 6, with the chains' own weight), the box carried 10 cm forward and up in "
        f"{RELEASE_SECONDS:g} s (quintic, with its inertia); {schedule.describe(('arm 1', 'arm 2'))}: arm 1 then "
        "carries the box alone (r = 6 = d); a released arm holds its flange where it let go (its own weight only); "
        f"{len(loads)} loads, |τ| ≤ {sorted(set(UR5_TORQUE))} N·m"
    )
    inertial = mechanism.inertial_wrench(timed.poses, timed.velocities, timed.accelerations)
    return Case(
        "dual-ur5-release-path", description, mechanism, timed.poses, "path", loads, labels, -upper, upper,
        parameter=timed.parameter, follow_branch=True, weight=True, skip={**SKIP_SLOW, **SKIP_MANY_SETS}, time=timed.time,
        inertial=inertial, schedule=schedule,
    )  # fmt: skip


REGRASP_POINTS = 41
"""As the hand's other path: at r = 16, d = 10 the paper's averages visit 8,008 primary sets at every point."""
REGRASP_SECONDS = 2.0
REGRASP_LIFTED = (0.4, 0.6)
"""s: the index finger is off the object for a fifth of the path, in its middle."""
REGRASP_WINDOW = 0.15
"""s: the index finger is unloaded over 0.3 s before it lets go and loaded over 0.3 s after it grasps again (6 points)."""
REGRASP_CROSS_CHECKS = (
    "the same eqs. (14) and (15) as mu and mu2 by another kernel and the printed typo: 8,008 primary sets per point, run "
    "on allegro-grasp-path"
)


def allegro_regrasp_path() -> Case:
    """The Allegro hand turns the object by 0.1 rad and moves it 1 cm forward and up in 2 s (quintic, with its
    inertia), as on ``allegro-grasp-path``, while the index finger lets go at s = 0.4 and grasps again at s = 0.6."""
    mechanism = allegro_hand()
    fingers = [chain.name for chain in mechanism.chains]
    path = allegro_motion(mechanism)
    timed = waypoint_trajectory(list(path), [REGRASP_SECONDS], REGRASP_SECONDS / (REGRASP_POINTS - 1))
    schedule = ContactSchedule(tuple((REGRASP_LIFTED,) if name == "index" else () for name in fingers), REGRASP_WINDOW)
    loads, labels = weight_disturbances(0.2, 0.005)
    upper = np.full(mechanism.n_actuators, float(ALLEGRO_TORQUE))
    description = (
        f"{mechanism.name} (r = 16, d = 10: 6 + one self-motion per 4-joint finger, with the chains' own weight), "
        f"the object turned 0.1 rad and moved 1 cm forward and up in {REGRASP_SECONDS:g} s (quintic, with its inertia); "
        f"{schedule.describe(fingers)}: the thumb, middle and ring fingers hold it meanwhile; a lifted fingertip follows "
        "its contact point without touching it, holding its own weight (no swing motion modelled); "
        f"{len(loads)} loads, |τ| ≤ {ALLEGRO_TORQUE:g} N·m, μ = {mechanism.chains[0].friction:g}"
    )
    inertial = mechanism.inertial_wrench(timed.poses, timed.velocities, timed.accelerations)
    skip = {**SKIP_SLOW, **SKIP_MANY_SETS, "mu-adjugate": REGRASP_CROSS_CHECKS, "eq15-as-printed": REGRASP_CROSS_CHECKS}
    return Case(
        "allegro-regrasp-path", description, mechanism, timed.poses, "path", loads, labels, -upper, upper,
        parameter=timed.parameter, follow_branch=True, weight=True, skip=skip, time=timed.time, inertial=inertial,
        schedule=schedule,
    )  # fmt: skip


TRANSITION_CASES = (
    ("solo12-crawl-path", solo12_crawl_path, "Solo12 crawling in place: each foot lifted in turn, the body over the support"),
    ("dual-ur5-release-path", dual_ur5_release_path, "two UR5 carrying a box, then one lets go and the other takes the load"),
    ("allegro-regrasp-path", allegro_regrasp_path, "an Allegro hand turning an object while its index finger lets go and regrasps"),
)
"""(name, factory, description) of the built-in transition cases, registered by :mod:`benchmarks.suite.cases`."""
