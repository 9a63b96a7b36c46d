"""Contact schedules: which chain is in contact where along a path, and how its contact is made and broken.

A schedule gives each chain the intervals [s₀, s₁] of the path parameter in which it is lifted (a foot in swing, a
finger off the cube, an arm that has let go), and a transition window W (in s). Along the path:

- a lifted chain (s₀ < s < s₁; an interval that reaches s = 0 or s = 1 includes that end, so that a chain lifted on
  [0.5, 1] stays lifted to the end of the path) is out of the closed chain: its rows of Γ are zero, its share of the
  chains' weight term c = Σ ⁱJ⁻ᵀ g_i leaves Γᵀτ = w + c (a leg's own weight stays on the others, which now carry
  it), its contact carries nothing (force map zero, f_min = f_max = 0), and its torques are its own gravity torques
  g(q), holding it still where it is (its joint angles those of its contact point: no swing motion is modelled); the
  runner writes them into the answer, which no distributor chooses;
- a contact's activation a (:attr:`~distributors.geometry.cones.FrictionCones.activation`) is 1 while made, ramps
  1 → 0 over [s₀ − W, s₀] before it breaks and 0 → 1 over [s₁, s₁ + W] after it is made, linearly; with W = 0 the
  switch is instant. The remedies of :mod:`distributors.methods.contact.transitions` read it; every other method
  switches at once. The least normal force a contact must carry ramps with its activation (f_min a): a contact that
  is only just made is not yet required to press.

A gait pattern (:func:`gait`) gives the intervals of a periodic gait: each chain lifted for the last 1 − β of its
cycle (β the duty factor), its cycle shifted by its phase offset, as in the footfall patterns of legged locomotion.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from benchmarks.mechanisms.base import Kinematics
from distributors.core.types import Array
from distributors.geometry.cones import FrictionCones

SNAP = 1e-9
"""An activation within this of 0 or 1 is 0 or 1: the rounding of s at a switch or at a window's end."""


@dataclass(frozen=True)
class ContactSchedule:
    """The intervals of s in which each chain is lifted, and the transition window.

    Parameters
    ----------
    lifted : sequence of sequences of (float, float)
        Per chain, its lifted intervals (s₀, s₁), 0 ≤ s₀ < s₁ ≤ 1, in order and apart by more than 2W.
    window : float
        W ≥ 0, the length in s over which a contact is made or broken (0: instantly).
    """

    lifted: tuple[tuple[tuple[float, float], ...], ...]
    window: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.window, int | float) and np.isfinite(self.window) and 0 <= self.window < 1):
            raise ValueError(f"schedule: window must be a length of s in [0, 1); got {self.window!r}")
        chains = []
        for number, intervals in enumerate(self.lifted):
            checked = []
            for interval in intervals:
                try:
                    start, stop = (float(value) for value in interval)
                except (TypeError, ValueError):
                    raise ValueError(
                        f"schedule: chain {number + 1}: an interval is two numbers (s0, s1); got {interval!r}"
                    ) from None
                if not (0 <= start < stop <= 1):
                    raise ValueError(f"schedule: chain {number + 1}: an interval needs 0 <= s0 < s1 <= 1; got {interval!r}")
                if checked and start - checked[-1][1] <= 2 * self.window:
                    raise ValueError(
                        f"schedule: chain {number + 1}: intervals {checked[-1]} and {interval!r} overlap or are closer than "
                        f"two windows ({2 * self.window:g}); give them in order, apart"
                    )
                checked.append((start, stop))
            chains.append(tuple(checked))
        object.__setattr__(self, "lifted", tuple(chains))
        object.__setattr__(self, "window", float(self.window))

    @property
    def chain_count(self) -> int:
        return len(self.lifted)

    def contact(self, parameter: Array) -> np.ndarray:
        """Per point and chain (N, chains): whether the chain is in contact."""
        s = np.asarray(parameter, dtype=np.float64)
        touching = np.ones((len(s), self.chain_count), dtype=bool)
        for number, intervals in enumerate(self.lifted):
            for start, stop in intervals:  # an interval that reaches an end of the path keeps that end lifted
                touching[(s > start) & (s < stop) | (s <= start) & (start <= 0) | (s >= stop) & (stop >= 1), number] = False
        return touching

    def activation(self, parameter: Array) -> Array:
        """Per point and chain (N, chains): a ∈ [0, 1], 0 where lifted, ramped over the windows (module docstring)."""
        s = np.asarray(parameter, dtype=np.float64)
        active = self.contact(s).astype(np.float64)
        if self.window == 0:
            return active
        for number, intervals in enumerate(self.lifted):
            for start, stop in intervals:
                breaking = np.clip((start - s) / self.window, 0.0, 1.0)
                making = np.clip((s - stop) / self.window, 0.0, 1.0)
                active[:, number] *= np.where(s <= start, breaking, np.where(s >= stop, making, 0.0))
        active[active < SNAP] = 0.0  # (s − s₁)/W rounds to 1e-16 at s = s₁: a contact just made carries nothing yet
        active[active > 1.0 - SNAP] = 1.0
        return active

    def switches(self) -> list[tuple[int, float, str]]:
        """(chain, s, 'break' or 'make') of every switch, in order of s."""
        found = [(number, start, "break") for number, intervals in enumerate(self.lifted) for start, _ in intervals if start > 0]
        found += [(number, stop, "make") for number, intervals in enumerate(self.lifted) for _, stop in intervals if stop < 1]
        return sorted(found, key=lambda item: item[1])

    def in_transition(self, parameter: Array) -> np.ndarray:
        """Per point (N,): whether it lies in a transition: within a window of a switch (within one step of it with
        W = 0, so that the step across an instant switch counts), lifted chains or not."""
        s = np.asarray(parameter, dtype=np.float64)
        step = float(np.max(np.diff(s))) if len(s) > 1 else 0.0
        reach = max(self.window, step)
        inside = np.zeros(len(s), dtype=bool)
        for _, at, kind in self.switches():
            inside |= (s >= at - reach) & (s <= at) if kind == "break" else (s >= at) & (s <= at + reach)
        return inside

    def describe(self, names: Sequence[str] = ()) -> str:
        """One line: each chain's lifted intervals (by its name in ``names``, else 'chain <i>') and the window."""
        names = list(names) if len(names) == self.chain_count else [f"chain {number + 1}" for number in range(self.chain_count)]
        parts = [
            f"{names[number]} lifted on " + ", ".join(f"[{a:g}, {b:g}]" for a, b in intervals)
            for number, intervals in enumerate(self.lifted)
            if intervals
        ]
        how = f"made and broken over windows of {self.window:g} in s" if self.window else "made and broken instantly"
        return "; ".join(parts) + f" ({how})"

    # --- what the mechanism's statics become ---------------------------------------------------------------------------

    def kinematics(
        self, kinematics: Kinematics, chain_actuators: Sequence[int], parameter: Array, widths: Sequence[int] | None = None
    ) -> Kinematics:
        """``kinematics`` with each lifted chain out of the closed chain: its rows of Γ zero in the object's columns and
        its term of the chains' weight ⁱJ⁺ᵀ g_i out of c.

        ``widths`` are the chains' joint counts n_i (their columns of ⁱJ; 6 each when None). Chains of 6 joints or more
        are modelled (:mod:`benchmarks.mechanisms.urdf.statics`: Q = I, so d = 6 + Σ (n_i − 6) stays the same along the
        path). A lifted chain keeps its self-motion columns N_i (a 4-joint finger's, a 7-joint arm's): its own torques
        g(q), which the runner writes, satisfy N_iᵀ τ_i = N_iᵀ g_i, so Γ keeps its rank. A chain of fewer than 6 joints
        (a 2-joint leg, a soft fingertip) carries wrenches by its structure: lifting it changes d, which one batch
        cannot hold, and is refused.
        """
        touching = self.contact(parameter)
        if touching.shape[1] != len(chain_actuators):
            raise ValueError(f"schedule: gives {touching.shape[1]} chains; the mechanism has {len(chain_actuators)}")
        widths = [6] * len(chain_actuators) if widths is None else [int(width) for width in widths]
        narrow = [number + 1 for number, width in enumerate(widths) if width < 6]
        if narrow:
            raise ValueError(
                f"schedule: chains {narrow} have fewer than 6 joints (n_i = {[widths[k - 1] for k in narrow]}): their "
                "structure carries wrenches, and lifting one changes the task dimension d along the path; contacts that "
                "change are modelled for chains of 6 joints or more"
            )
        gamma, cleared = kinematics.gamma.copy(), kinematics.cleared_gamma.copy()
        offset = None if kinematics.wrench_offset is None else kinematics.wrench_offset.copy()
        starts, columns = np.cumsum([0, *chain_actuators]), np.cumsum([0, *widths])
        for number in range(len(chain_actuators)):
            lifted = ~touching[:, number]
            rows = slice(starts[number], starts[number + 1])
            gamma[lifted, rows, :6] = 0.0  # the object's columns; a self-motion column (d > 6) stays the chain's own
            cleared[lifted, rows, :6] = 0.0
            if offset is None or kinematics.joint_gravity is None:
                continue
            usable = lifted & np.isfinite(offset).all(axis=1)
            weights = kinematics.joint_gravity[usable, columns[number] : columns[number + 1]]
            jacobians = kinematics.chain_jacobians[usable, number, :, : widths[number]]
            if widths[number] == 6:  # ⁱJ⁻ᵀ g_i by LU, as the square statics take it
                share = np.linalg.solve(np.swapaxes(jacobians, 1, 2), weights[..., None])[..., 0]
            else:
                share = np.einsum("nji,nj->ni", np.linalg.pinv(jacobians), weights)  # ⁱJ⁺ᵀ g_i
            offset[usable, :6] -= share
        return replace(kinematics, gamma=gamma, cleared_gamma=cleared, wrench_offset=offset)

    def lifted_torques(self, kinematics: Kinematics, chain_actuators: Sequence[int], parameter: Array) -> tuple[np.ndarray, Array]:
        """Which actuators are lifted at each point (N, r), and their torques there: g(q) (zero for weightless chains)."""
        touching = self.contact(parameter)
        lifted = np.repeat(~touching, chain_actuators, axis=1)
        gravity = kinematics.gravity_torques
        return lifted, np.zeros(lifted.shape) if gravity is None else np.where(lifted, gravity, 0.0)

    def cones(self, cones: FrictionCones | None, contact_chains: Sequence[int], parameter: Array) -> FrictionCones | None:
        """The cones with each lifted contact carrying nothing (map and offset zero, f_min = f_max = 0), every
        contact's activation, and its least normal force ramped with it (f_min a: a contact just made is not yet
        required to press); ``contact_chains`` are the chains the cones' contacts belong to, in order."""
        if cones is None:
            return None
        touching, activation = self.contact(parameter)[:, contact_chains], self.activation(parameter)[:, contact_chains]
        count = len(touching)
        maps = np.array(np.broadcast_to(cones.force_maps, (count,) + cones.force_maps.shape[1:]))
        maps[~touching] = 0.0
        offsets = None
        if cones.offsets is not None:
            offsets = np.array(np.broadcast_to(cones.offsets, (count,) + cones.offsets.shape[1:]))
            offsets[~touching] = 0.0
        least = np.where(touching, np.broadcast_to(cones.min_normal, touching.shape) * activation, 0.0)
        most = np.where(touching, np.inf if cones.max_normal is None else np.broadcast_to(cones.max_normal, touching.shape), 0.0)
        torsion = cones.torsion
        if torsion is not None:
            torsion = replace(torsion, maps=np.where(touching[..., None], torsion.maps, 0.0),
                              offsets=None if torsion.offsets is None else np.where(touching, torsion.offsets, 0.0))  # fmt: skip
        return FrictionCones(maps, cones.normals, cones.friction, least, offsets, torsion, most, activation)


def gait(chains: int, cycles: float, duty: float, phases: Sequence[float], window: float = 0.0) -> ContactSchedule:
    """The schedule of a periodic gait over the path: ``cycles`` cycles, each chain in contact for the first ``duty``
    of its cycle and lifted for the rest, its cycle starting at ``phases[i]`` of a cycle (0 ≤ φ < 1).

    A crawl has duty 0.75 and phases (0, 0.5, 0.25, 0.75) (one foot in the air at a time), a trot duty 0.5 with
    diagonal pairs in phase. Intervals cut by the ends of the path are kept as they fall.
    """
    if len(phases) != chains:
        raise ValueError(f"gait: give one phase per chain ({chains}); got {len(phases)}")
    if not (0 < duty < 1):
        raise ValueError(f"gait: duty factor must be in (0, 1); got {duty!r}")
    if not (np.isfinite(cycles) and cycles > 0):
        raise ValueError(f"gait: cycles must be a number > 0; got {cycles!r}")
    if not all(0 <= phase < 1 for phase in phases):
        raise ValueError(f"gait: phases must be in [0, 1); got {list(phases)}")
    period = 1.0 / cycles
    lifted = []
    for phase in phases:
        intervals = []
        for cycle in range(-1, int(np.ceil(cycles)) + 1):
            start, stop = (cycle + phase + duty) * period, (cycle + phase + 1) * period
            start, stop = max(start, 0.0), min(stop, 1.0)
            if stop - start > 1e-12:
                intervals.append((round(start, 12), round(stop, 12)))
        lifted.append(tuple(intervals))
    return ContactSchedule(tuple(lifted), window)
