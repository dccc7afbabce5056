"""The robot and object sections: unions chosen by ``type``, one model per robot or object of the catalogue.

A field belongs to the types that have it: ``spokes`` on a box is an unknown field of ``Box``, and the error says
that it belongs to ``valve``. The ``type`` literals are the catalogue's names (checked at import).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal, Union

from pydantic import Discriminator, Field, SerializerFunctionWrapHandler, Tag, model_serializer, model_validator

from dexspec.schema.base import AngleRange, Range, StrictModel
from dexspec.schema.catalog import (
    ASSETS,
    BUILTIN_OBJECTS,
    PLUGIN_OBJECTS,
    ROBOT_TYPES,
    SERVO_PROFILES,
    unknown_object,
)
from dexspec.schema.units import _LENGTH_SCHEMA, Angle, Frequency, Length, parse_angle, parse_length

PositiveFloat = Annotated[float, Field(gt=0)]


class Gains(StrictModel):
    kp: PositiveFloat | None = Field(default=None, description="position gain of the low-level PD, N m / rad")
    kd: Annotated[float, Field(ge=0)] | None = Field(default=None, description="damping gain, N m s / rad")


class _RobotBase(StrictModel):
    control_rate: Frequency = Field(
        default=10.0, gt=0, le=1000, description="policy steps per second (10Hz, 40Hz, ...)"
    )
    joint_limits: dict[str, AngleRange] = Field(
        default_factory=dict, description="commanded range per joint name, overriding the robot's default"
    )
    gains: Gains = Field(default_factory=Gains)

    @property
    def anchors_goals_to_measured(self) -> bool:
        """Whether each goal is kept within one control step of the measured angles (``goal_anchor: measured``);
        robots without the field never are."""
        return False


class _ServoHand(_RobotBase):
    goal_anchor: Literal["previous", "measured"] = Field(
        default="previous",
        description="what the joint-speed limit counts from. previous: each servo's set point ramps from where it "
        "was at the Profile Velocity (a Dynamixel's trajectory generator), so a finger held back by contact may "
        "trail its set point. measured: ROBEL's D'Claw rule (robel/components/robot/robot.py, "
        "_apply_action_bounds): each control step's goal, and the set point, stay within max_velocity x control "
        "period of the measured joint angle, so a finger never has more than one step of motion to catch up on",
    )

    @property
    def anchors_goals_to_measured(self) -> bool:
        return self.goal_anchor == "measured"

    @model_serializer(mode="wrap")
    def _omit_default_anchor(self, handler: SerializerFunctionWrapHandler) -> dict:
        """Left out of the resolved spec at its default: the spec_sha256 of earlier runs stays what it was."""
        data = handler(self)
        if data.get("goal_anchor") == "previous":
            data.pop("goal_anchor")
        return data


class DClaw(_ServoHand):
    """The 9-DoF three-finger Dynamixel claw (D'Claw)."""

    type: Literal["dclaw"] = Field(default="dclaw", description="the hand (and arm)")


class Allegro(_RobotBase):
    """The 16-DoF Allegro hand (simulation only)."""

    type: Literal["allegro"] = Field(description="the hand (and arm)")


class SawyerDClaw(_ServoHand):
    """A D'Claw on an articulated arm (simulation only): 9 hand joints plus the wrist's x."""

    type: Literal["sawyer_dclaw"] = Field(description="the hand (and arm)")


class ServoOverrides(StrictModel):
    """Numbers of the named servo profile a robot changes (kp and kd are ``robot.gains``)."""

    max_torque: PositiveFloat | None = Field(default=None, description="N m, the actuator force limit")
    max_velocity: PositiveFloat | None = Field(
        default=None, description="rad/s, the joint speed limit (the servos' Profile Velocity)"
    )
    no_load_speed: PositiveFloat | None = Field(default=None, description="rad/s, the motor's top speed")


class MjcfRobot(_ServoHand):
    """A hand or claw written as an MJCF file: its joints in action order, each driven by a servo of a profile.

    The file (relative to the spec file) holds a ``<mujoco>`` model whose worldbody is the robot, its root frame
    at ``pos`` (the hand's axis at x = y = 0). Joint ranges are the file's (``robot.ranges`` for a joint the file
    leaves unlimited); ``robot.joint_limits`` narrows them, as for every robot. Each joint gets one PD position
    servo of the ``servo`` profile (``dexspec show`` lists them), so the D'Claw's safety and profile rules apply
    on hardware: one Dynamixel per joint (``hardware.motor_ids``, in ``joints`` order).
    """

    type: Literal["mjcf"]
    file: str = Field(min_length=1, description="MJCF file of the robot, relative to the spec file")
    joints: list[str] = Field(min_length=1, description="the commanded hinge or slide joints, in action order")
    servo: str = Field(
        default="xm430_w210",
        description="servo profile of every joint: " + ", ".join(SERVO_PROFILES) + "; file: the file's own PD "
        "position actuators, one per joint (simulation only; servo_overrides.max_velocity required)",
    )
    servo_overrides: ServoOverrides = Field(default_factory=ServoOverrides)
    ranges: dict[str, AngleRange] = Field(
        default_factory=dict, description="physical range of a joint the file leaves unlimited, rad (deg accepted)"
    )
    default_pose: list[Angle] | None = Field(
        default=None, description="one angle per joint that a reset puts the robot in (default: each range's middle)"
    )
    fingertip_sites: list[str] = Field(default_factory=list, description="one site per finger tip, by name")
    pos: list[float] = Field(
        default_factory=lambda: [0.0, 0.0, 0.25],
        min_length=3,
        max_length=3,
        description="where the robot's root frame is mounted, metres (the object sits at x = y = 0 on the floor)",
    )
    max_timestep: PositiveFloat = Field(
        default=0.01, le=0.02, description="s, the largest physics step the robot's servos and contacts are stable at"
    )


class _ObjectBase(StrictModel):
    initial_angle: AngleRange = Field(default_factory=lambda: AngleRange(low=0.0, high=0.0))

    @property
    def initial_state(self) -> Range:
        """Where the state joint starts each episode, in its own unit (radians for every built-in hinge)."""
        return self.initial_angle


class Valve(_ObjectBase):
    """A valve turned about its vertical axis; rigid or with deformable foam spokes."""

    type: Literal["valve"] = "valve"
    material: Literal["rigid", "foam"] = "rigid"
    spokes: int = Field(default=3, ge=2, le=6, description="number of valve spokes")


class Box(_ObjectBase):
    """A box flipped about its long, horizontal axis."""

    type: Literal["box"]


class Door(_ObjectBase):
    """A door on a hinge, opened by its flexible handle."""

    type: Literal["door"]


class LengthRange(Range):
    """An interval of lengths ``[low, high]``; each end accepts units (``2cm``, ``15mm``; a bare number is metres)."""

    low: Length
    high: Length
    _END_SCHEMA: ClassVar[dict[str, Any]] = _LENGTH_SCHEMA


class JointSensor(StrictModel):
    """What measures a state joint on hardware: a Dynamixel servo on the fingers' bus, as the valve's station servo.

    It is the joint's sensing-and-reset servo: between episodes the reset engages it, drives the joint to the start
    and disengages it, so the joint moves freely during the episode (``dexspec.hardware``'s reset). A slide is read
    through a pinion or pulley on the servo: ``metres_per_rad`` is the travel of one servo radian."""

    dynamixel_id: int = Field(ge=0, le=252, description="the servo's Dynamixel id on the hardware bus")
    metres_per_rad: Length | None = Field(
        default=None, description="a slide's travel per servo radian (a pinion's radius, 1cm); a hinge: none"
    )


class MjcfObject(_ObjectBase):
    """Any object written as an MJCF file: its bodies, the joint whose position is the task state, its mount.

    The file (relative to the spec file) holds a ``<mujoco>`` model whose worldbody is the object, meshes and
    textures next to it. ``joint`` is the state joint (a hinge: radians, ``initial_angle``; a slide: metres,
    ``initial_position``; a free joint: its pose, a goal orientation, ``initial_angle`` a turn about the vertical);
    ``dexspec validate`` compiles the file and checks every name against it.
    """

    type: Literal["mjcf"]
    file: str = Field(min_length=1, description="MJCF file of the object, relative to the spec file")
    joint: str = Field(min_length=1, description="the state joint (hinge, slide or free) the goal and terms refer to")
    pos: list[float] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0],
        min_length=3,
        max_length=3,
        description="where the object's frame is mounted at the station (metres; the hand's axis at x = y = 0)",
    )
    euler: list[Angle] | None = Field(
        default=None, min_length=3, max_length=3, description="mount orientation, xyz Euler angles (or quat)"
    )
    quat: list[float] | None = Field(
        default=None, min_length=4, max_length=4, description="mount orientation, w x y z (or euler)"
    )
    sites: list[str] = Field(default_factory=list, description="sites of the file the terms may read, by name")
    initial_position: LengthRange | None = Field(
        default=None, description="a slide state joint's start position range, metres (2cm, 15mm)"
    )
    sensors: dict[str, JointSensor] = Field(
        default_factory=dict,
        description="on hardware, what measures the state joint, by joint name: {JOINT: {dynamixel_id: N}}",
    )

    @model_serializer(mode="wrap")
    def _omit_no_sensors(self, handler: SerializerFunctionWrapHandler) -> dict:
        """Left out while empty, so a simulation spec resolves (and hashes) as before the field existed."""
        data = handler(self)
        if not data.get("sensors"):
            data.pop("sensors", None)
        return data

    @property
    def initial_state(self) -> Range:
        return self.initial_position if self.initial_position is not None else self.initial_angle


class PluginObject(_ObjectBase):
    """An object type an installed package adds (``dexspec.assets`` entry point, docs/plugins.md): its generator
    module builds it from ``params``, which are checked against the plugin's facts file (``<module>_asset.json``)
    without importing the module. The state joint is the generator's hinge, so ``initial_angle`` applies."""

    type: str = Field(  # the JSON schema's enum: the installed plugins' types (none installed: none matches)
        description="the object type an installed asset plugin declares", json_schema_extra={"enum": [*PLUGIN_OBJECTS]}
    )
    params: dict[str, int | float] = Field(
        default_factory=dict, description="the generator's parameters, as its plugin declares them (angles in rad)"
    )

    @model_validator(mode="before")
    @classmethod
    def _plugin_params(cls, value: Any) -> Any:
        """The type must be an accepted plugin's; each param one it declares, in its kind's unit (radians, metres)."""
        if not isinstance(value, dict) or not isinstance(value.get("type"), str):
            return value
        name = value["type"]
        asset = ASSETS.get(("object", name))
        if asset is None or asset.params is None:
            raise ValueError(unknown_object(name))
        given = value.get("params", {})
        if not isinstance(given, dict):
            return value
        declared = ", ".join(f"{k} ({v})" for k, v in asset.params.items()) or "none"
        params: dict[str, Any] = {}
        for key, raw in given.items():
            kind = asset.params.get(str(key))
            if kind is None:
                raise ValueError(
                    f"params.{key}: object type '{name}' ({asset.package}) has no such param; its params: {declared}"
                )
            if isinstance(raw, bool) or (kind == "int" and not isinstance(raw, int)):
                raise ValueError(f"params.{key}: expected {'an integer' if kind == 'int' else 'a number'}, got {raw!r}")
            try:
                params[key] = parse_angle(raw) if kind == "angle" else parse_length(raw) if kind == "length" else raw
            except ValueError as exc:
                raise ValueError(f"params.{key}: {exc}") from None
            if kind == "float" and not isinstance(raw, (int, float)):
                raise ValueError(f"params.{key}: expected a number, got {raw!r}")
        return {**value, "params": params}


def _tagged_union(
    models: Mapping[str, type[StrictModel]], default: str, fallback: type[StrictModel] | None = None
) -> Any:
    """A union discriminated by ``type`` (absent = ``default``), its members tagged by class name so that error
    locations read ``object.spokes`` and a field of another type is an unknown field of this one. Any other type
    name goes to ``fallback`` (the plugin types' model, which names an unknown type in its own error)."""
    tags = {name: model.__name__ for name, model in models.items()}

    def pick(value: Any) -> str | None:
        kind = value.get("type", default) if isinstance(value, dict) else getattr(value, "type", default)
        if not isinstance(kind, str):
            return None
        return tags.get(kind, fallback.__name__ if fallback is not None else None)

    unique = {model.__name__: model for model in (*models.values(), *([fallback] if fallback else []))}
    members = tuple(Annotated[model, Tag(tag)] for tag, model in unique.items())
    known = ", ".join(models)
    discriminator = Discriminator(
        pick,
        custom_error_type="unknown_type",
        custom_error_message=f"unknown type; expected one of: {known}",
        custom_error_context={"expected": known},
    )
    return Annotated[Union[members], discriminator]  # noqa: UP007


ROBOT_MODELS: dict[str, type[_RobotBase]] = {
    "dclaw": DClaw,
    "allegro": Allegro,
    "sawyer_dclaw": SawyerDClaw,
    "mjcf": MjcfRobot,  # any robot written as an MJCF file
}
OBJECT_MODELS: dict[str, type[_ObjectBase]] = {"valve": Valve, "box": Box, "door": Door, "mjcf": MjcfObject}
if set(ROBOT_MODELS) != set(ROBOT_TYPES) or set(OBJECT_MODELS) != set(BUILTIN_OBJECTS):  # the catalogue's names
    raise ImportError("schema.models: robot/object sections out of step with schema.catalog")
SECTION_MEMBERS = frozenset(m.__name__ for m in (*ROBOT_MODELS.values(), *OBJECT_MODELS.values(), PluginObject))
if TYPE_CHECKING:  # what a type checker sees: the plain union (the runtime one is built, with its discriminator)
    Robot = Union[DClaw, Allegro, SawyerDClaw, MjcfRobot]  # noqa: UP007
    Obj = Union[Valve, Box, Door, MjcfObject, PluginObject]  # noqa: UP007
else:
    Robot = _tagged_union(ROBOT_MODELS, "dclaw")
    Obj = _tagged_union(OBJECT_MODELS, "valve", PluginObject)
