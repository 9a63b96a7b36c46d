"""The paper's example: two planar 2R arms holding a small cylinder (section III-C).

The object is the passive joint 5 of a closed five-bar; the actuators are the
relative joint angles θ1..θ4 (eqs. 12–13), so r = 4 and d = 2, and there are
C(4, 2) = 6 primary sets with the singularities of Table I.
"""

from __future__ import annotations

import numpy as np

from benchmarks.mechanisms.planar_chains import HybridMechanism, PlanarChain
from distributors.core.problem import Array

TABLE_I: dict[str, tuple[str, str, str]] = {
    "1,2": ("A", "kinematic", "axes 1, 2, 5 coplanar: arm 1 fully extended or retracted (sin θ2 = 0)"),
    "1,3": ("B", "static", "axes 2, 4, 5 coplanar: the distal links aligned (sin(θ1+θ2−θ3−θ4) = 0)"),
    "1,4": ("C", "static", "axes 2, 3, 5 coplanar: l4 sin(θ1+θ2−θ3−θ4) + l3 sin(θ1+θ2−θ3) = 0"),
    "2,3": ("D", "static", "axes 1, 4, 5 coplanar: l2 sin(θ1+θ2−θ3−θ4) + l1 sin(θ1−θ3−θ4) = 0"),
    "2,4": ("E", "static", "axes 1, 3, 5 coplanar: the bases and the object collinear"),
    "3,4": ("F", "kinematic", "axes 3, 4, 5 coplanar: arm 2 fully extended or retracted (sin θ4 = 0)"),
}
"""Table I of the paper: primary set → (case, kind, geometric meaning)."""


class DualArm2R(HybridMechanism):
    """Two planar 2R arms meeting at the object point (Fig. 1), Γ from eq. (13).

    Parameters
    ----------
    base1, base2 : (float, float)
        Base joints of arm 1 (joints 1, 2) and arm 2 (joints 3, 4).
    lengths : (l1, l2, l3, l4)
        Link lengths: l1, l2 of arm 1, l3, l4 of arm 2.
    elbows : (int, int)
        Default signs of θ2 and θ4.

    Notes
    -----
    The paper gives no dimensions. :meth:`paper` uses a geometry of ours,
    chosen because it reproduces the crossings the text describes.
    """

    case_file_type = "dual-arm-2r"
    """What a TOML case file calls it (``mechanism = "dual-arm-2r"``)."""

    def __init__(
        self,
        base1: tuple[float, float] = (0.0, -0.3),
        base2: tuple[float, float] = (1.0, -1.0),
        lengths: tuple[float, float, float, float] = (1.0, 1.4, 1.5, 1.25),
        elbows: tuple[int, int] = (-1, 1),
        name: str = "dual-arm-2R",
    ) -> None:
        if len(lengths) != 4:
            raise ValueError(f"lengths must be (l1, l2, l3, l4); got {lengths!r}")
        chains = [
            PlanarChain(base=base1, link_lengths=(lengths[0], lengths[1]), actuated=(0, 1)),
            PlanarChain(base=base2, link_lengths=(lengths[2], lengths[3]), actuated=(0, 1)),
        ]
        super().__init__(chains, task="point", elbows=elbows, name=name)
        self.lengths = tuple(float(x) for x in lengths)

    @classmethod
    def paper(cls) -> DualArm2R:
        """Our geometry for the paper's example (the paper gives none).

        Base of arm 1 at (0, −0.3), base of arm 2 at (1, −1); l1 = 1.0,
        l2 = 1.4, l3 = 1.5, l4 = 1.25; arm 1 in the branch θ2 < 0 and arm 2 in
        θ4 > 0. With it the horizontal path (−0.5 ≤ x ≤ 0.5, y = 0.1) meets
        case A at x = 0 (arm 1 fully retracted: its base is 0.4 = l2 − l1 below
        the path) and no other singularity, and the vertical path (x = 0.5,
        −0.5 ≤ y ≤ 1.5) crosses cases C, D and B in that order, as Figs. 3
        and 4 describe.
        """
        return cls(name="dual-arm-2R (paper)")

    def singularity_labels(self) -> dict[str, str]:
        return {key: value[0] for key, value in TABLE_I.items()}

    def _gamma_rows(self, angles: Array, jacobians: Array) -> tuple[Array, Array]:
        """Γ from eq. (13) in closed form, and its rows times det ⁱJ of their arm."""
        return eq13_gamma(angles, self.lengths)


def eq13_gamma(angles: Array, lengths: tuple[float, float, float, float]) -> tuple[Array, Array]:
    """Γ of eq. (13) and the same rows multiplied by det ⁱJ of their arm.

    Parameters
    ----------
    angles : Array, shape (N, 4)
        θ1, θ2 (arm 1), θ3, θ4 (arm 2), relative angles.
    lengths : (l1, l2, l3, l4)

    Returns
    -------
    gamma : Array, shape (N, 4, 2)
        inf/NaN where sin θ2 or sin θ4 is 0 (the caller masks those).
    cleared : Array, shape (N, 4, 2)
        Rows times det ¹J = l1 l2 sin θ2 (rows 1, 2) or det ²J = l3 l4 sin θ4.
    """
    l1, l2, l3, l4 = lengths
    t1, t2, t3, t4 = (angles[:, k] for k in range(4))
    c1, s1, c12, s12 = np.cos(t1), np.sin(t1), np.cos(t1 + t2), np.sin(t1 + t2)
    c3, s3, c34, s34 = np.cos(t3), np.sin(t3), np.cos(t3 + t4), np.sin(t3 + t4)
    s2, s4 = np.sin(t2), np.sin(t4)
    cleared = np.stack(
        [
            np.stack([l2 * c12, l2 * s12], axis=1),
            np.stack([-(l1 * c1 + l2 * c12), -(l1 * s1 + l2 * s12)], axis=1),
            np.stack([l4 * c34, l4 * s34], axis=1),
            np.stack([-(l3 * c3 + l4 * c34), -(l3 * s3 + l4 * s34)], axis=1),
        ],
        axis=1,
    )
    det1, det2 = l1 * l2 * s2, l3 * l4 * s4
    divisor = np.stack([det1, det1, det2, det2], axis=1)[:, :, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        gamma = cleared / divisor
    return gamma, cleared
