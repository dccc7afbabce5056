"""Deformable (foam) valve spokes: one small trilinear MuJoCo flex block per spoke, pinned to the rotating hub.

Each spoke is a ``flexcomp`` grid of 4x2x2 vertices whose motion is interpolated from 8 corner nodes
(``dof="trilinear"``: 12 free degrees of freedom a spoke, the hub-side face pinned to the rotor), with linear
elasticity of a soft foam. MuJoCo 4 no longer integrates flex elasticity implicitly under ``implicitfast``, so a
foam valve switches the whole model to the ``discrete`` integrator, which is stable at our 10 ms step (``Euler``
would need a much smaller one). The spokes collide with the robot only (``ROBOT_ONLY_BITS``): flex-vs-floor and
flex-vs-flex tests cost more than the rest of the contact detection together.
"""

from __future__ import annotations

import math

from dexspec.compile.assets.objects.valve import (
    HUB_RADIUS,
    SPOKE_HALF_HEIGHT,
    SPOKE_HALF_THICKNESS,
    SPOKE_LENGTH,
    SPOKE_MASS,
)
from dexspec.compile.robots.base import ROBOT_ONLY_BITS

YOUNG = 6e4  # Pa: a stiff foam
POISSON = 0.25
DAMPING = 0.002  # s, Rayleigh-like damping of the elasticity
FOAM_TIMESTEP = 0.01  # s: contact penetration is the same (~2 mm of soft foam) as at 5 ms


def add_foam_spokes(root, rotor, n: int, offset: float) -> tuple[dict[str, str], float]:
    """Add ``n`` flex spokes to ``rotor``; returns the ``<option>`` attributes and the largest stable timestep."""
    length = SPOKE_LENGTH - HUB_RADIUS + 0.005
    spacing = (length / 3, 2 * SPOKE_HALF_THICKNESS, 2 * SPOKE_HALF_HEIGHT)
    for k in range(n):
        a = offset + 2 * math.pi * k / n
        r = HUB_RADIUS - 0.005 + length / 2
        spoke = rotor.add(
            "flexcomp",
            name=f"spoke{k}",
            type="grid",
            dim=3,
            dof="trilinear",
            count=(4, 2, 2),
            spacing=spacing,
            pos=(r * math.cos(a), r * math.sin(a), 0.0),
            euler=(0, 0, a),
            mass=SPOKE_MASS,
            radius=0.002,
            rgba=(0.95, 0.85, 0.3, 1) if k else (0.95, 0.4, 0.3, 1),
        )
        spoke.elasticity.set_attributes(young=YOUNG, poisson=POISSON, damping=DAMPING)
        spoke.contact.set_attributes(
            condim=3,
            friction=(0.9, 0.01, 0.0005),
            selfcollide="none",
            contype=ROBOT_ONLY_BITS,
            conaffinity=ROBOT_ONLY_BITS,
        )
        spoke.add("pin", id=(0, 1, 2, 3))  # the four hub-side corner nodes
    return {"integrator": "discrete"}, FOAM_TIMESTEP
