"""A redundantly actuated planar 3-RRR platform: 3 chains × 2 actuated joints, d = 3."""

from __future__ import annotations

import numpy as np

from benchmarks.mechanisms.planar_chains import HybridMechanism, PlanarChain


class PlanarPlatform3RRR(HybridMechanism):
    """Three RRR chains on a triangular platform; base and elbow joints actuated.

    r = 6 actuators for the platform pose (x, y, φ), d = 3, so C(6, 3) = 20
    primary sets. The joint at the platform is passive.

    Parameters
    ----------
    base_radius : float
        The base joints sit on a circle of this radius.
    platform_radius : float
        The attachment points sit on a circle of this radius in the platform frame.
    link_lengths : (float, float)
        Proximal and distal link lengths (the same for the three chains).
    angles_deg : (float, float, float)
        Polar angles of the chains, in degrees (base and attachment alike).
    elbows : (int, int, int)
        Default elbow signs.
    """

    case_file_type = "platform-3rrr"
    """What a TOML case file calls it (``mechanism = "platform-3rrr"``)."""

    def __init__(
        self,
        base_radius: float = 1.0,
        platform_radius: float = 0.3,
        link_lengths: tuple[float, float] = (0.7, 0.6),
        angles_deg: tuple[float, float, float] = (90.0, 210.0, 330.0),
        elbows: tuple[int, int, int] = (1, 1, 1),
        name: str = "3-RRR platform",
    ) -> None:
        for label, value in (("base_radius", base_radius), ("platform_radius", platform_radius)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{label} must be positive; got {value!r}")
        chains = []
        for angle in np.radians(angles_deg):
            direction = (float(np.cos(angle)), float(np.sin(angle)))
            chains.append(
                PlanarChain(
                    base=(base_radius * direction[0], base_radius * direction[1]),
                    link_lengths=link_lengths,
                    actuated=(0, 1),
                    attachment=(platform_radius * direction[0], platform_radius * direction[1]),
                )
            )
        super().__init__(chains, task="platform", elbows=elbows, name=name)
        self.base_radius = float(base_radius)
        self.platform_radius = float(platform_radius)

    @classmethod
    def default(cls) -> PlanarPlatform3RRR:
        """Symmetric geometry: base radius 1, platform radius 0.3, links 0.7 and 0.6,
        chains at 90°, 210°, 330°, all elbows +1. At the home pose (0, 0, 0)
        each chain spans 0.7, well inside its reach [0.1, 1.3]."""
        return cls()
