"""The contract between the model assembler (``model.py``) and an object module.

An object module (the paper's shipped generators in ``assets/objects/``, ``objects/mjcf.py`` for an MJCF file),
registered in the catalogue (``schema/catalog.py``, ``register_asset``), exposes::

    def build(spec: Spec) -> ObjectParts

building the object as its own ``dm_control.mjcf.RootElement``; the assembler attaches it at ``attach_pos`` and
renames its model to ``"object"``, so names are prefixed ``object/`` in the compiled model. Rules:

- ``joint`` names the hinge whose angle is the task state, read "as a sensing servo measures it": its qpos in
  radians, 0 at the object's reference pose, increasing in the direction the goal lies (a turned object:
  counter-clockwise seen along the hinge axis; an opened one: opening). The spec's initial angle is written to
  this qpos at reset.
- ``sites`` maps roles to unprefixed site names; an object registered with the ``handle`` site role
  provides ``sites["handle"]`` (use ``HANDLE_SITE``):
  its world position is the ``handle_position`` observation and the handle end of ``arm_handle_distance``.
- ``option`` holds MJCF ``<option>`` attributes the object needs (a flex needs ``integrator="Euler"`` or
  ``"discrete"``), ``max_timestep`` the largest physics step it is stable at; the assembler takes the strictest of
  robot and object.
- Friction-bearing geoms of the object use condim 3 and plausible friction; joint damping/frictionloss of the
  object's joint are what the ``damping`` randomization multiplies.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

HANDLE_SITE = "handle"
HINGE = "hinge"  # every object's state joint is named so (``ObjectParts.joint``)


@dataclass
class ObjectParts:
    """A built object, ready to be attached to the arena."""

    mjcf_root: Any  # dm_control.mjcf.RootElement; Any: its children (.worldbody) are made at runtime
    joint: str  # unprefixed name of the object's state hinge
    sites: dict[str, str] = field(default_factory=dict)  # role ("handle") -> unprefixed site name
    attach_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    attach_quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    option: dict[str, str] = field(default_factory=dict)  # <option> attributes the object requires
    max_timestep: float = 0.01  # seconds
    angle_range: tuple[float, float] = (-3.1416, 3.1416)  # one servo revolution: noise is a fraction of it
    # A free state joint: MuJoCo allows one only on a top-level body, so the assembler adds it to the attachment
    # frame (named ``joint``, unprefixed), whose pose (``attach_pos``, ``attach_quat``) is then the object's pose.
    free: bool = False


def add_state_hinge(
    body: Any,  # mjcf body element
    axis: tuple[float, float, float],
    *,
    damping: float,
    frictionloss: float,
    armature: float,
    **extra: object,
) -> None:
    """Add the object's state hinge ``HINGE`` to ``body``: the sensing servo's axis, bearing damping and friction.

    One place for the joint every object shares, so the ``damping`` randomization and the reset always find the same
    attributes. ``extra`` holds the rest (a limited hinge's ``range``/``limited``/``stiffness``); without it the
    hinge is unlimited (the object turns freely).
    """
    attributes: dict[str, object] = {"limited": False, **extra}
    body.add(
        "joint",
        name=HINGE,
        type="hinge",
        axis=axis,
        damping=damping,
        frictionloss=frictionloss,
        armature=armature,
        **attributes,
    )
