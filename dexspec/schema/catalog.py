"""The vocabulary of the spec language: robots, term names and what each term needs.

The schema validates names against this catalogue without importing any simulator or numpy. Robots and objects are
declared here; terms are declared once, beside their functions in ``dexspec/core/terms/``, and read here from the
``vocabulary.json`` generated from those declarations, so a typo in a spec is caught at `validate` time and a term
that exists only on paper cannot slip through.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from dexspec.schema import asset_plugins, plugins

# ---------------------------------------------------------------- robots


@dataclass(frozen=True)
class JointInfo:
    name: str
    low: float  # physical range, radians (metres for prismatic joints)
    high: float


# The D'Claw's joint ranges are ROBEL's (``robel/dclaw/base_env.py``, the ``qpos_range`` of the dclaw group): base
# +-0.48 rad ("~27.5 degrees for top servos"), middle +-pi/3, tip +-pi/2. Both frames put 0 where ROBEL's does: the
# servo horn centred, the finger hanging straight down (ROBEL's reset pose [0, -pi/3, pi/3] is dexspec's knee-out
# pose, same signs). ROBEL's ranges are symmetric about that zero, so they map onto dexspec's joints unchanged
# whatever the direction of each axis (dexspec: base about the finger's radial x axis, positive swings the tip
# counter-clockwise; mid/tip about the swung y axis, positive curls the tip inwards).
DCLAW_BASE_RANGE = (-0.48, 0.48)
DCLAW_MID_RANGE = (-math.pi / 3, math.pi / 3)
DCLAW_TIP_RANGE = (-math.pi / 2, math.pi / 2)


def _dclaw_joints(prefix: str = "") -> tuple[JointInfo, ...]:
    joints = []
    for finger in range(3):
        joints.append(JointInfo(f"{prefix}f{finger}_base", *DCLAW_BASE_RANGE))
        joints.append(JointInfo(f"{prefix}f{finger}_mid", *DCLAW_MID_RANGE))
        joints.append(JointInfo(f"{prefix}f{finger}_tip", *DCLAW_TIP_RANGE))
    return tuple(joints)


def _allegro_joints() -> tuple[JointInfo, ...]:
    # Ranges of the Allegro hand v4 (right hand), radians.
    finger = ((-0.47, 0.47), (-0.196, 1.61), (-0.174, 1.709), (-0.227, 1.618))
    thumb = ((0.263, 1.396), (-0.105, 1.163), (-0.189, 1.644), (-0.162, 1.719))
    joints = []
    for name, ranges in (("index", finger), ("middle", finger), ("ring", finger), ("thumb", thumb)):
        for i, (low, high) in enumerate(ranges):
            joints.append(JointInfo(f"{name}_j{i}", low, high))
    return tuple(joints)


@dataclass(frozen=True)
class ServoProfile:
    """What one joint servo of a robot can do: the one set of numbers the simulation and the hardware task read.

    The simulation builds its actuators from it and moves their set points at most at ``max_velocity`` (the servo's
    Profile Velocity); the hardware task programs the same Profile Velocity and clamps goals with it, and a spec's
    ``hardware.safety`` may only tighten it (``dexspec validate`` says so otherwise).
    """

    kp: float  # N m / rad, position gain of the simulated servo loop
    kd: float  # N m s / rad, its damping (on the joint velocity)
    max_torque: float  # N m, the force limit (torque modes map +-1 onto it)
    max_velocity: float  # rad/s, the joint speed limit: the servos' profile velocity, also a unit velocity action
    no_load_speed: float  # rad/s, the motor's own top speed (back-EMF): what limits torque modes


# Dynamixel XM430-W210-T/R at 12 V (ROBOTIS e-manual): stall torque 3.0 N m, no-load speed 77 rpm = 8.06 rad/s.
# Joint speed limit: ROBEL's D'Claw safety limit, qvel_range +-2 pi / 3 rad/s (robel/dclaw/base_env.py).
# kp/kd: not the firmware's gains (Position P Gain 800 is PWM per encoder tick, not a torque) but the softest PD that
# still tracks ROBEL-speed motion: the finger's joint inertia is 0.004-0.0065 kg m^2 (mostly the geared rotor's
# armature), so kp 4 N m/rad with kd 0.3 (+ 0.05 joint damping) is over-critically damped at every joint and pose
# (zeta 1.1-1.4): a free finger settles within 0.02 rad of a goal 0.1-0.2 s (1-2 control steps at 10 Hz) after the
# profile has brought the set point there, overshooting it by < 1 mm, and its speed does not outrun the set point's
# by more than a few per cent (joint coupling and gravity). The old kp 8 tracked twice as stiffly; docs/dclaw.md has
# the measured step responses.
DCLAW_SERVO = ServoProfile(
    kp=4.0, kd=0.30, max_torque=3.0, max_velocity=2 * math.pi / 3, no_load_speed=77 * 2 * math.pi / 60
)
# Servo profiles a spec may name (``robot: {type: mjcf, servo: xm430_w210}``): Dynamixel models, by ROBOTIS name.
SERVO_PROFILES: dict[str, ServoProfile] = {"xm430_w210": DCLAW_SERVO}
DCLAW_DEFAULT_POSE = (0.0, -0.9, 1.5)  # base, mid, tip: knee out, tip curled up above the spokes, inside ROBEL's ranges


@dataclass(frozen=True)
class RobotInfo:
    name: str
    joints: tuple[JointInfo, ...]
    hardware_available: bool
    default_motor_ids: tuple[int, ...] = ()
    servo: ServoProfile | None = None  # the joint servos' profile, for robots whose joints are all one servo model
    default_pose: tuple[float, ...] = ()  # the pose a reset puts the joints in (before clamping to the limits)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)


ROBOTS: dict[str, RobotInfo] = {
    "dclaw": RobotInfo(
        "dclaw", _dclaw_joints(), True, (10, 11, 12, 20, 21, 22, 30, 31, 32), DCLAW_SERVO, DCLAW_DEFAULT_POSE * 3
    ),
    "allegro": RobotInfo("allegro", _allegro_joints(), False),
    # The hand's 9 joints plus the commanded horizontal wrist position (metres) of the arm.
    "sawyer_dclaw": RobotInfo("sawyer_dclaw", _dclaw_joints() + (JointInfo("wrist_x", -0.10, 0.30),), False),
}

# ---------------------------------------------------------------- assets: the one registry of robot and object types


@dataclass(frozen=True)
class Asset:
    """A robot or object type a spec may name: where its MJCF comes from and what it offers the terms.

    ``builder`` is the dotted path of a module whose ``build(spec)`` returns the part (``RobotParts`` or
    ``ObjectParts``, ``dexspec/compile/robots/base.py``, ``objects/base.py``); ``compile/model.py`` imports it lazily
    and knows no type by name. ``sites`` are the site roles the part always provides (``TermInfo.sites`` names the
    roles a term reads); ``named`` says the part's MJCF names are the spec's own, checked by ``dexspec validate``
    against its file, so terms over named joints, sites and bodies (``declare.NAME_PARAMS``) apply to it.
    """

    kind: str  # "robot" or "object"
    name: str
    builder: str
    sites: tuple[str, ...] = ()
    named: bool = False
    package: str = "dexspec"  # the distribution declaring it: dexspec, or an asset plugin (schema/asset_plugins.py)
    params: dict[str, str] | None = field(default=None, hash=False)  # a plugin type's params: name -> kind


ASSETS: dict[tuple[str, str], Asset] = {}


def register_asset(asset: Asset) -> None:
    """Add a robot or object type: the paper's shipped assets (below) and the MJCF-file types register this way."""
    key = (asset.kind, asset.name)
    if asset.kind not in ("robot", "object") or key in ASSETS:
        raise ValueError(f"cannot register {asset.kind} '{asset.name}': unknown kind or name taken")
    ASSETS[key] = asset


_SHIPPED = "dexspec.compile.assets"
for _asset in (
    Asset("robot", "dclaw", f"{_SHIPPED}.robots.dclaw"),
    Asset("robot", "allegro", f"{_SHIPPED}.robots.allegro"),
    Asset("robot", "sawyer_dclaw", f"{_SHIPPED}.robots.sawyer_dclaw", sites=("wrist",)),
    Asset("robot", "mjcf", "dexspec.compile.robots.mjcf", named=True),  # any robot written as an MJCF file
    Asset("object", "valve", f"{_SHIPPED}.objects.valve"),
    Asset("object", "box", f"{_SHIPPED}.objects.box"),
    Asset("object", "door", f"{_SHIPPED}.objects.door", sites=("handle",)),
    Asset("object", "mjcf", "dexspec.compile.objects.mjcf", named=True),  # any object written as an MJCF file
):
    register_asset(_asset)


def asset_names(kind: str) -> tuple[str, ...]:
    """The registered type names of one kind, in registration order."""
    return tuple(name for k, name in ASSETS if k == kind)


BUILTIN_OBJECTS = asset_names("object")  # the shipped types, each with its own model in schema/bodies.py
#: The installed asset plugins (``dexspec.assets`` entry points, read from metadata; nothing of them is imported).
ASSET_PLUGINS: asset_plugins.AssetScan = asset_plugins.scan_assets({"robot": ROBOTS, "object": BUILTIN_OBJECTS})
for _plugin in ASSET_PLUGINS.assets:
    register_asset(
        Asset("object", _plugin.name, _plugin.plugin.module, package=_plugin.plugin.package, params=_plugin.params)
    )
ROBOT_TYPES = asset_names("robot")
OBJECTS = asset_names("object")
PLUGIN_OBJECTS = tuple(name for name in OBJECTS if name not in BUILTIN_OBJECTS)


def unknown_object(name: str) -> str:
    """The one line for an object type nothing provides: why its plugin was refused, or that it is neither built in
    nor from an installed asset plugin (naming those installed)."""
    if ("object", name) in ASSET_PLUGINS.refused:
        return f"unknown object type '{name}': {ASSET_PLUGINS.refused[('object', name)]}"
    installed = ", ".join(ASSET_PLUGINS.installed) or "none"
    return (
        f"unknown object type '{name}' (not built in and no installed plugin provides it; installed asset plugins: "
        f"{installed}) (known: {', '.join(OBJECTS)})"
    )


# ---------------------------------------------------------------- terms


@dataclass(frozen=True)
class TermInfo:
    """What a term is and which observations it needs (any one of ``needs_any`` must be observed)."""

    doc: str
    params: dict[str, str] = field(default_factory=dict)  # param name -> kind ("angle", "float", "int")
    needs_any: tuple[str, ...] = ()
    sites: tuple[str, ...] = ()  # site roles the term reads: the spec's robot or object must provide each
    # Observation terms only: dimensions in the observation vector, an int or "joints" (one per robot joint) or
    # "action" (one per action dimension). Demo files are checked against the sum of these.
    size: int | str = 1
    package: str = "dexspec"  # the distribution declaring it: dexspec, or an installed plugin (schema/plugins.py)


def _info(entry: dict, package: str = "dexspec") -> TermInfo:
    return TermInfo(
        doc=entry["doc"],
        params=dict(entry.get("params", {})),
        needs_any=tuple(entry.get("needs_any", ())),
        sites=tuple(entry.get("sites", ())),
        size=entry.get("size", 1),
        package=package,
    )


def _load_vocabulary() -> dict[str, dict[str, TermInfo]]:
    """The terms, as their declarations in ``dexspec/core/terms/`` describe them (generated ``vocabulary.json``:
    this package imports no numpy, so it reads the declarations' facts rather than the declarations), then the
    terms of the installed plugins (their entry points and shipped facts files, ``schema/plugins.py``)."""
    raw = json.loads((Path(__file__).with_name("vocabulary.json")).read_text())
    vocabulary = {kind: {name: _info(entry) for name, entry in terms.items()} for kind, terms in raw.items()}
    for kind, terms in PLUGINS.terms.items():
        vocabulary[kind].update({n: _info(e, PLUGINS.owners[(kind, n)].package) for n, e in terms.items()})
    return vocabulary


def _builtin_names() -> dict[str, list[str]]:
    raw = json.loads((Path(__file__).with_name("vocabulary.json")).read_text())
    return {kind: list(terms) for kind, terms in raw.items()}


#: The installed term plugins as the spec language sees them: accepted ones, their terms, and refusals.
PLUGINS: plugins.PluginScan = plugins.scan(_builtin_names())
_VOCABULARY = _load_vocabulary()

OBSERVATION_TERMS: dict[str, TermInfo] = _VOCABULARY["observation"]
REWARD_TERMS: dict[str, TermInfo] = _VOCABULARY["reward"]
SUCCESS_SIGNALS: dict[str, TermInfo] = _VOCABULARY["success"]


def unknown_term(what: str, name: str, kind: str, hint: str, known: Iterable[str]) -> str:
    """The one line for a term name nothing declares: the clash that refused the plugin declaring it, or that it is
    not built in and no installed plugin provides it (naming those installed), with ``hint`` and the known names."""
    if (kind, name) in PLUGINS.refused:
        return f"unknown {what} '{name}': {PLUGINS.refused[(kind, name)]}"
    installed = ", ".join(PLUGINS.installed) or "none"
    why = f"not built in and no installed plugin provides it; installed plugins: {installed}"
    return f"unknown {what} '{name}' ({why}){hint} (known: {', '.join(known)})"


def action_size(robot: str | int) -> int:
    """Dimensions of the normalized action: one per commanded joint (sawyer_dclaw: 9 hand joints + wrist = 10).

    ``robot``: a catalogue name, or the joint count itself (an MJCF robot: ``robot_description.joint_names``)."""
    return robot if isinstance(robot, int) else len(ROBOTS[robot].joints)


def term_size(term: str, robot: str | int) -> int:
    """Dimensions an observation term adds for ``robot`` (a name or a joint count; see ``TermInfo.size``)."""
    size = OBSERVATION_TERMS[term].size
    if size == "joints" or size == "action":
        return action_size(robot)
    return int(size)


# ---------------------------------------------------------------- hardware bus

DYNAMIXEL_BAUDS = (9600, 57600, 115200, 1_000_000, 2_000_000, 3_000_000, 4_000_000, 4_500_000)


def max_bus_rate_hz(baud: int, n_motors: int, usb_latency_s: float = 1e-3) -> float:
    """Rough upper bound of control steps per second on a Dynamixel Protocol 2.0 bus.

    One control step is a sync write of goal positions (14 + 5 bytes a motor) and a sync read of present
    position, velocity and current (14 + 1 bytes out, 21 bytes back a motor); 10 bits a byte on the wire,
    plus one USB round trip a transaction.
    """
    write_bytes = 14 + 5 * n_motors
    read_bytes = 15 + n_motors + 21 * n_motors
    wire_s = 10.0 * (write_bytes + read_bytes) / baud
    return 1.0 / (wire_s + 2 * usb_latency_s)
