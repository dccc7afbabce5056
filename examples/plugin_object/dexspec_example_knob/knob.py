"""The knob: a cylinder on a vertical hinge with a grip bar across its top, built procedurally from its params.

dexspec imports this module (through the ``dexspec.assets`` entry point ``object.knob``) when it builds the model of
a spec whose ``object.type`` is ``knob``; ``dexspec validate`` reads ``knob_asset.json`` instead, so keep ``PARAMS``
and that file's ``params`` the same (building the model refuses them when they differ). The contract is the
built-in objects' (``dexspec/compile/objects/base.py``): the state joint is ``HINGE``, its angle in radians,
positive counter-clockwise seen from above.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from dexspec.compile.objects.base import HINGE, ObjectParts, add_state_hinge

if TYPE_CHECKING:
    from dexspec.schema import Spec

# param -> default (metres; N m s / rad): what a spec's `object.params` may set, as knob_asset.json declares them
PARAMS = {"radius": 0.04, "height": 0.05, "damping": 0.02}
FRICTIONLOSS = 0.004  # N m, the bearing's dry friction
ARMATURE = 5e-4  # kg m^2, the sensing servo's reflected rotor inertia


def build(spec: Spec) -> ObjectParts:
    """The knob's MJCF, its root frame on the floor at the hinge axis (under the hand's axis)."""
    from dm_control import mjcf

    p = {**PARAMS, **getattr(spec.object, "params", {})}
    radius, height = float(p["radius"]), float(p["height"])
    root: Any = mjcf.RootElement(model="knob")  # Any: MJCF children are made at runtime
    rotor = root.worldbody.add("body", name="rotor", pos=(0, 0, height / 2))
    add_state_hinge(rotor, (0, 0, 1), damping=float(p["damping"]), frictionloss=FRICTIONLOSS, armature=ARMATURE)
    rotor.add(
        "geom", name="cap", type="cylinder", size=(radius, height / 2), mass=0.05, rgba=(0.8, 0.5, 0.2, 1), condim=3
    )
    rotor.add(
        "geom",
        name="grip",
        type="box",
        size=(radius, 0.006, 0.01),
        pos=(0, 0, height / 2 + 0.01),
        mass=0.01,
        condim=3,
        friction=(0.9, 0.01, 0.0005),
        rgba=(0.9, 0.2, 0.2, 1),
    )
    rotor.add("site", name="marker", pos=(radius, 0, height / 2), size=(0.005,), rgba=(1, 0, 0, 1))
    return ObjectParts(mjcf_root=root, joint=HINGE, sites={"marker": "marker"})
