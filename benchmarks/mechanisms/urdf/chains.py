"""Spatial chains from URDF models, through Pinocchio: each chain's Jacobian ⁱJ (6 × 6) and its place in Γ.

Conventions (every spatial mechanism):

- a twist is (v, ω): v the velocity of the object's reference point, ω its
  angular velocity, both in world axes; a wrench is (force, moment about that
  point), in world axes, so that power is wrench · twist;
- a pose is (x, y, z, roll, pitch, yaw) with R = Rx·Ry·Rz.

A chain's joint rates map to the object's twist by ⁱJ (eq. 1), a 6 × 6 matrix
whose columns are the twists of its actuated joints, then of its passive ones.
A ``"rigid"`` contact welds the tip to the object; a ``"point"`` contact is a
passive spherical joint at the contact point (3 passive rotations after the
chain's own joints), so the chain transmits a pure force there; a ``"soft"``
finger turns freely only about the two tangents (2 passive rotations), so it
also transmits a moment about the normal, limited by ``torsion`` times the
normal force. ⁱJ is 6 × n_i
for a chain of n_i joints in all (its own and the contact's): square for a
6-joint arm or a 3-joint finger, whose actuated rows of (ⁱJ)⁻¹ are the chain's
rows of Γ (eqs. 3–4); wider for a 7-joint arm or a 4-joint finger (self-motion)
and narrower for a 2-joint leg (a share of the load carried by the structure),
for which :mod:`benchmarks.mechanisms.urdf.statics` generalises Γ.

A chain runs one of two ways (``mount``):

- ``"ground"`` (an arm, a finger): the URDF's root is fixed in the world at
  ``base``, and the tip meets the object;
- ``"object"`` (a leg): the URDF's root rides on the object (the body), placed
  at ``base`` in the body frame, and the tip (the foot) meets the ground at a
  fixed world point. The body's twist is then the *negative* of the foot's
  twist relative to the body, moved to the reference point.

In both, τ·q̇ = W·t by virtual work, where W is the wrench the chain exerts on
the object, so Γᵀτ = Σ W_i = w (eq. 7) with the same signs everywhere.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from distributors.core.problem import Array

CONTACTS = ("rigid", "point", "soft")
"""A weld; a point contact with friction (force only); a soft finger (force and a moment about the normal)."""
PASSIVE_ROTATIONS = {"rigid": 0, "point": 3, "soft": 2}
"""The contact's own passive rotations, after the chain's joints: a soft finger cannot turn about its normal."""
MOUNTS = ("ground", "object")


def pinocchio_module():
    """The ``pinocchio`` module, imported on first use (it takes a second to load, and only URDF chains need it)."""
    import pinocchio

    return pinocchio


MAX_URDF_DEPTH = 1000
"""The deepest chain of links a URDF may have. The parser recurses once per link, and a file 5,000 fixed links deep
crashes the process (a segmentation fault, no message); real robots are a few dozen links deep."""


def urdf_depth(path: Path) -> int:
    """The number of joints on the longest root-to-leaf path of a URDF's link tree, read from its ``<joint>``
    elements' ``<parent>`` and ``<child>`` links by the standard XML parser (no recursion; a file that is not XML is
    a ValueError)."""
    from xml.etree import ElementTree

    parent_of: dict[str, str] = {}
    try:
        for _, element in ElementTree.iterparse(str(path), events=("end",)):
            if element.tag == "joint":
                parent, child = element.find("parent"), element.find("child")
                if parent is not None and child is not None:
                    parent_of[str(child.get("link"))] = str(parent.get("link"))
                element.clear()
    except ElementTree.ParseError as error:
        raise ValueError(f"urdf: {path} is not valid XML ({error})") from None
    depth: dict[str, int] = {}
    for start in parent_of:
        trail, link = [], start
        while link in parent_of and link not in depth and len(trail) <= len(parent_of):
            trail.append(link)
            link = parent_of[link]
        base = depth.get(link, 0)
        for offset, visited in enumerate(reversed(trail), start=1):
            depth[visited] = base + offset
    return max(depth.values(), default=0)


def load_model(urdf: str):
    """The Pinocchio model of a URDF file (kinematics only: no meshes are read); cached by path and content, so that
    an edited file is read again. A file deeper than :data:`MAX_URDF_DEPTH` joints is refused with its depth before
    the parser sees it."""
    path = Path(urdf)
    if not path.is_file():
        raise ValueError(f"urdf: no such file {urdf!r}")
    return _parsed_model(str(path), hashlib.sha256(path.read_bytes()).hexdigest())


@functools.cache
def _parsed_model(urdf: str, content: str):
    """:func:`load_model`'s parse, once per path and content hash."""
    path = Path(urdf)
    depth = urdf_depth(path)
    if depth > MAX_URDF_DEPTH:
        raise ValueError(f"urdf: {urdf!r} is {depth} joints deep; at most {MAX_URDF_DEPTH} are read (real robots: a few dozen)")
    return pinocchio_module().buildModelFromUrdf(str(path))


def skew(vector: Array) -> Array:
    """[v]× for vectors (..., 3), shape (..., 3, 3)."""
    x, y, z = vector[..., 0], vector[..., 1], vector[..., 2]
    zero = np.zeros_like(x)
    return np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=-1).reshape(vector.shape[:-1] + (3, 3))


def moved_twists(columns: Array, origin: Array, reference: Array) -> Array:
    """Twists (6, k) given at point ``origin`` moved to ``reference``: v' = v + ω × (reference − origin)."""
    x, y, z = reference - origin
    moved = columns.copy()
    moved[:3] -= np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]]) @ columns[3:]  # ω × d = −[d]× ω
    return moved


def tangent_axes(normal: Array) -> tuple[Array, Array]:
    """Two unit vectors that complete the unit ``normal`` (3,) to a right-handed frame."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    first = np.cross(normal, helper)
    first /= np.linalg.norm(first)
    return first, np.cross(normal, first)


def _homogeneous(matrix: npt.ArrayLike, name: str) -> Array:
    array = np.asarray(matrix, dtype=np.float64)
    if array.shape != (4, 4) or not np.isfinite(array).all():
        raise ValueError(f"{name} must be a finite 4 × 4 homogeneous matrix; got shape {array.shape}")
    rotation = array[:3, :3]
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9) or abs(np.linalg.det(rotation) - 1) > 1e-9:
        raise ValueError(f"{name}: its top-left 3 × 3 block must be a rotation; got {rotation.tolist()}")
    if not np.allclose(array[3], [0, 0, 0, 1]):
        raise ValueError(f"{name}: its last row must be (0, 0, 0, 1); got {array[3].tolist()}")
    return array


@dataclass(frozen=True)
class SpatialChain:
    """One chain of a spatial mechanism, as data.

    Parameters
    ----------
    urdf : str
        The model file.
    base : array_like, shape (4, 4)
        Where the URDF's root sits: in the world (``mount='ground'``) or in the
        object's frame (``mount='object'``, a leg on a body).
    tip_frame : str
        The URDF frame that meets the object (or, for a leg, the ground).
    actuated : tuple of str
        The chain's actuated joints, by URDF name, in the order of its rows of Γ.
    contact : {'rigid', 'point'}
        A 6-D weld, or a point contact with friction (a passive spherical joint).
    mount : {'ground', 'object'}
        Which end is fixed: see the module's docstring.
    contact_point : array_like, shape (3,)
        Point contacts: where the tip meets the object, in the object frame
        (``mount='ground'``), or the ground, in the world (``mount='object'``).
        Rigid contacts: the tip frame's origin in the object frame.
    contact_rotation : array_like, shape (3, 3)
        Rigid contacts: the tip frame's orientation in the object frame.
    normal : array_like, shape (3,)
        Point contacts: the axis of the friction cone of the force the chain
        exerts on the object: the object's inward surface normal (object frame)
        for ``mount='ground'``, the ground's upward normal (world) for a leg.
    friction : float
        Point and soft contacts: the friction coefficient μ > 0.
    torsion : float
        Soft contacts: γ > 0 (m), the largest moment about the normal per newton of normal force (|m_n| ≤ γ f_n).
    min_normal : float
        Point contacts: the least normal force.
    rest : tuple of float, optional
        Joint angles to start the inverse kinematics from (default: midway in the URDF's limits).
    name : str
    """

    urdf: str
    base: Array
    tip_frame: str
    actuated: tuple[str, ...]
    contact: str = "rigid"
    mount: str = "ground"
    contact_point: Array = field(default_factory=lambda: np.zeros(3))
    contact_rotation: Array = field(default_factory=lambda: np.eye(3))
    normal: Array = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    friction: float = 0.5
    min_normal: float = 0.0
    torsion: float = 0.0
    rest: tuple[float, ...] | None = None
    name: str = "chain"

    def __post_init__(self) -> None:
        object.__setattr__(self, "urdf", str(self.urdf))
        object.__setattr__(self, "base", _homogeneous(self.base, f"chain {self.name!r}: base"))
        self._check_joint_lists()
        for label in ("contact_point", "normal"):
            value = np.asarray(getattr(self, label), dtype=np.float64)
            if value.shape != (3,) or not np.isfinite(value).all():
                raise ValueError(f"chain {self.name!r}: {label} must be 3 finite numbers; got {getattr(self, label)!r}")
            object.__setattr__(self, label, value)
        rotation = np.asarray(self.contact_rotation, dtype=np.float64)
        if rotation.shape != (3, 3) or not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9):
            raise ValueError(f"chain {self.name!r}: contact_rotation must be a rotation matrix; got {self.contact_rotation!r}")
        object.__setattr__(self, "contact_rotation", rotation)
        if self.contact not in CONTACTS:
            raise ValueError(f"chain {self.name!r}: contact must be one of {CONTACTS}; got {self.contact!r}")
        if self.mount not in MOUNTS:
            raise ValueError(f"chain {self.name!r}: mount must be one of {MOUNTS}; got {self.mount!r}")
        if self.contact != "rigid":
            self._check_point_contact()
        if self.contact == "soft" and not (np.isfinite(self.torsion) and self.torsion > 0):
            raise ValueError(
                f"chain {self.name!r}: a soft contact needs torsion > 0 (m: |m_n| ≤ torsion · f_n); got {self.torsion!r}"
            )
        self._check_against_model()

    def _check_joint_lists(self) -> None:
        """``actuated``: at least one joint, each once; ``rest``: finite joint angles (its length is checked against
        the URDF)."""
        object.__setattr__(self, "actuated", tuple(str(name) for name in self.actuated))
        if not self.actuated:
            raise ValueError(f"chain {self.name!r}: actuated must name at least one joint")
        repeated = sorted({name for name in self.actuated if self.actuated.count(name) > 1})
        if repeated:
            raise ValueError(f"chain {self.name!r}: actuated names joints {repeated} more than once")
        if self.rest is None:
            return
        try:
            rest = np.array(self.rest, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"chain {self.name!r}: rest must be joint angles (numbers); got {self.rest!r}") from None
        if rest.ndim != 1 or not np.isfinite(rest).all():
            raise ValueError(f"chain {self.name!r}: rest must be a list of finite joint angles; got {self.rest!r}")
        object.__setattr__(self, "rest", tuple(rest.tolist()))

    def _check_point_contact(self) -> None:
        """A point contact's friction, least normal force and unit normal."""
        for name, least in (("friction", None), ("min_normal", 0.0)):
            value = getattr(self, name)
            number = isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_)
            if not (number and np.isfinite(value) and (value > 0 if least is None else value >= least)):
                bound = "> 0" if least is None else ">= 0"
                raise ValueError(f"chain {self.name!r}: {name} must be a number {bound}; got {value!r}")
        norm = np.linalg.norm(self.normal)
        if norm == 0:
            raise ValueError(f"chain {self.name!r}: normal must not be zero")
        object.__setattr__(self, "normal", self.normal / norm)

    def _check_against_model(self) -> None:
        """The tip frame and the joints exist in the URDF, move the tip, and are as many as the contact needs."""
        model = load_model(self.urdf)
        if not model.existFrame(self.tip_frame):
            frames = ", ".join(frame.name for frame in model.frames)
            raise ValueError(f"chain {self.name!r}: tip_frame {self.tip_frame!r} is not in {self.urdf}; its frames: {frames}")
        missing = [joint for joint in self.actuated if not model.existJointName(joint)]
        if missing:
            names = ", ".join(model.names[1:])
            raise ValueError(f"chain {self.name!r}: joints {missing} are not in {self.urdf}; its joints: {names}")
        moving = self._moving_joints()
        self._check_joint_types(moving)
        strays = [joint for joint in self.actuated if joint not in moving]
        if strays:
            raise ValueError(f"chain {self.name!r}: joints {strays} do not move {self.tip_frame!r}; the joints that do: {moving}")
        if not moving:
            raise ValueError(f"chain {self.name!r}: no joint moves {self.tip_frame!r}; a chain needs at least one")
        if self.rest is not None and len(self.rest) != len(moving):
            raise ValueError(
                f"chain {self.name!r}: rest must give {len(moving)} angles (actuated, then passive); got {self.rest!r}"
            )

    def _check_joint_types(self, moving: list[str]) -> None:
        """Refuse what the chain cannot model, naming the joint: joints of more than one degree of freedom (floating,
        planar, spherical) and mimic joints (coupled to another: taken as independent they would be a wrong robot)."""
        pin = pinocchio_module()
        coupled = pin.buildModelFromUrdf(str(Path(self.urdf)), True)  # with mimic joints as Pinocchio models them
        for name in moving:
            joint = self.model.joints[self.model.getJointId(name)]
            kind = joint.shortname().removeprefix("JointModel")
            if joint.nv != 1:
                raise ValueError(
                    f"chain {self.name!r}: joint {name!r} of {self.urdf} has {joint.nv} degrees of freedom ({kind}); "
                    "only one-axis joints (revolute, continuous, prismatic) are modelled"
                )
            if coupled.existJointName(name) and "Mimic" in coupled.joints[coupled.getJointId(name)].shortname():
                raise ValueError(
                    f"chain {self.name!r}: joint {name!r} of {self.urdf} mimics another joint; coupled joints are not "
                    "modelled (taken as independent they would give a different robot): make it fixed or drop the tag"
                )

    def _moving_joints(self) -> list[str]:
        """The joints between the URDF's root and the tip frame, root first."""
        model = self.model
        parent = model.frames[model.getFrameId(self.tip_frame)].parentJoint
        return [model.names[j] for j in model.supports[parent] if j > 0 and model.joints[j].nv > 0]

    @property
    def joints(self) -> tuple[str, ...]:
        """The chain's joints: the actuated ones (in their order), then the passive ones of the URDF, root first."""
        return self.actuated + tuple(joint for joint in self._moving_joints() if joint not in self.actuated)

    @property
    def passive(self) -> tuple[str, ...]:
        """The URDF's passive joints of this chain (besides a point contact's three rotations)."""
        return self.joints[len(self.actuated) :]

    @functools.cached_property
    def model(self):
        """The chain's Pinocchio model, read when the chain is built (:func:`load_model`: a chain built after an edit
        of its URDF reads the edited file)."""
        return load_model(self.urdf)

    def _configuration(self, angles: Array) -> Array:
        """Pinocchio's q with the chain's joints at ``angles`` (the rest of the model neutral): an angle in the slot of
        a revolute or prismatic joint, and (cos θ, sin θ) in the two slots of a continuous joint (an unbounded
        revolute), as Pinocchio stores it."""
        q = pinocchio_module().neutral(self.model)
        index_q = self._indices[0]
        angles = np.asarray(angles, dtype=np.float64)
        unbounded = self._unbounded
        q[index_q[~unbounded]] = angles[~unbounded]
        q[index_q[unbounded]] = np.cos(angles[unbounded])
        q[index_q[unbounded] + 1] = np.sin(angles[unbounded])
        return q

    @functools.cached_property
    def _unbounded(self) -> npt.NDArray[np.bool_]:
        """Per joint (actuated, then passive): a continuous joint, stored by Pinocchio as (cos θ, sin θ)."""
        model = self.model
        return np.array([model.joints[model.getJointId(name)].nq == 2 for name in self.joints], dtype=bool)

    @functools.cached_property
    def _indices(self) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp], int]:
        model = self.model
        joints = [model.getJointId(name) for name in self.joints]
        return (
            np.array([model.joints[j].idx_q for j in joints]),
            np.array([model.joints[j].idx_v for j in joints]),
            model.getFrameId(self.tip_frame),
        )

    @functools.cached_property
    def _data(self):
        """Pinocchio's work space for this chain's model (one per chain; a forked worker gets its own copy)."""
        return self.model.createData()

    @property
    def limits(self) -> tuple[Array, Array]:
        """The URDF's joint position limits of the chain's joints (actuated, then passive); ±∞ for a continuous joint
        (Pinocchio's limits of its cos and sin slots are not angles)."""
        index_q = self._indices[0]
        low, high = self.model.lowerPositionLimit[index_q].copy(), self.model.upperPositionLimit[index_q].copy()
        low[self._unbounded], high[self._unbounded] = -np.inf, np.inf
        return low, high

    @property
    def rest_angles(self) -> Array:
        if self.rest is not None:
            return np.asarray(self.rest, dtype=np.float64)
        low, high = self.limits
        return np.where(np.isfinite(low) & np.isfinite(high), 0.5 * (low + high), 0.0)

    def gravity_torques(self, angles: Array, gravity: Array) -> Array:
        """g(q) of the chain's joints (actuated, then passive), the torques that hold its links against ``gravity``
        (m/s², root axes): Pinocchio's generalised gravity of the URDF's inertias, the other joints of the model at
        their neutral positions (they move no link of this chain's)."""
        pin = pinocchio_module()
        model, data = self.model, self._data
        index_q, index_v, _ = self._indices
        q = self._configuration(angles)
        saved = model.gravity.linear.copy()
        model.gravity.linear = np.asarray(gravity, dtype=np.float64)
        try:
            torques = pin.computeGeneralizedGravity(model, data, q)
        finally:
            model.gravity.linear = saved
        return torques[index_v].copy()

    def moving_mass(self, angles: Array) -> tuple[float, Array]:
        """The mass (kg) of the links the chain's joints move, and their centre of mass (root frame): what a leg adds
        to the body's weight."""
        pin = pinocchio_module()
        model, data = self.model, self._data
        index_q, _, _ = self._indices
        q = self._configuration(angles)
        pin.centerOfMass(model, data, q, True)  # with every subtree's mass and centre
        first = model.getJointId(self._moving_joints()[0])
        return float(data.mass[first]), data.oMi[first].act(data.com[first])  # the subtree's centre is in its joint's frame

    def effort_limits(self) -> Array:
        """The URDF's effort limits of the actuated joints (placeholders in some models: cite real ones instead)."""
        index_v = self._indices[1][: len(self.actuated)]
        return self.model.effortLimit[index_v].copy()

    def joint_origins(self, angles: Array) -> Array:
        """The origins of the chain's joints, root first, and of the tip frame, in root coordinates, shape (k, 3)."""
        self.tip_in_root(angles)  # forward kinematics into this chain's data
        model, data = self.model, self._data
        frame = self._indices[2]
        parent = model.frames[frame].parentJoint
        joints = [j for j in model.supports[parent] if j > 0]
        return np.array([data.oMi[j].translation for j in joints] + [data.oMf[frame].translation])

    def tip_in_root(self, angles: Array) -> tuple[Array, Array, Array]:
        """The tip frame at the chain's joint positions (n,): its position (3,), rotation (3, 3) and Jacobian (6, n), root axes.

        The Jacobian's columns are the twists (v of the tip frame's origin, ω) of :attr:`joints`, actuated first.
        """
        pin = pinocchio_module()
        model = self.model
        data = self._data
        index_q, index_v, frame = self._indices
        q = self._configuration(angles)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        placement = data.oMf[frame]
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        return placement.translation.copy(), placement.rotation.copy(), jacobian[:, index_v]
