"""Pydantic v2 models of a dexspec experiment spec.

Every model forbids unknown keys, so a misspelt field is an error rather than a silently ignored default. Quantities
with units are normalized here (radians, seconds, hertz). Cross-field rules that need the whole spec (a reward term
that needs an observation the spec does not produce, DAPG without demos, ...) live in ``semantic.py``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Annotated, Literal

from pydantic import (
    Field,
    SerializerFunctionWrapHandler,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)

from dexspec.schema.base import AngleRange, Range, StrictModel  # noqa: F401 - re-exported: the spec's models
from dexspec.schema.bodies import (  # noqa: F401
    OBJECT_MODELS,
    ROBOT_MODELS,
    SECTION_MEMBERS,
    Allegro,
    Box,
    DClaw,
    Door,
    Gains,
    LengthRange,
    MjcfObject,
    Obj,
    Robot,
    SawyerDClaw,
    Valve,
)
from dexspec.schema.catalog import OBSERVATION_TERMS, REWARD_TERMS, SUCCESS_SIGNALS
from dexspec.schema.goal import Goal  # noqa: F401 - re-exported: the spec's models
from dexspec.schema.migrate import FORMAT_VERSION, KEY, FormatVersionError, upgrade, version_of
from dexspec.schema.run_logging import Logging  # noqa: F401 - re-exported: the spec's models
from dexspec.schema.training import (  # noqa: F401 - re-exported: the spec's models
    FVP_SUBSAMPLE,
    WILSON_Z,
    Algorithm,
    Dapg,
    Evaluation,
    Hold,
    PolicyNet,
    ValueNet,
)
from dexspec.schema.units import Angle, Duration

PositiveFloat = Annotated[float, Field(gt=0)]
MAX_SEED = 2**32 - 1  # what every generator accepts (numpy's legacy seeding, torch.manual_seed, derived seeds)
_NAME = re.compile(r"[A-Za-z0-9_.+-]{1,100}")
UnitInterval = Annotated[float, Field(ge=0, le=1)]
NAME_PARAMS = ("joint", "site", "body")  # term param kinds that name an MJCF element (checked against the model)


# ---------------------------------------------------------------- observation, action


class ObservationTerm(StrictModel):
    name: str

    @field_validator("name")
    @classmethod
    def _known(cls, name: str) -> str:
        return _check_name(name, OBSERVATION_TERMS, "observation term", "observation")


class Observation(StrictModel):
    terms: list[ObservationTerm] = Field(min_length=1)
    noise: UnitInterval = Field(default=0.0, description="uniform noise, as a fraction of each term's range")

    @model_validator(mode="before")
    @classmethod
    def _names_as_strings(cls, value: object) -> object:
        if isinstance(value, dict) and isinstance(value.get("terms"), list):
            value = dict(value)
            value["terms"] = [{"name": t} if isinstance(t, str) else t for t in value["terms"]]
        return value

    @property
    def names(self) -> list[str]:
        return [t.name for t in self.terms]


class Action(StrictModel):
    mode: Literal["position", "velocity", "acceleration", "torque", "torque_rate"] = "position"
    scale: PositiveFloat = Field(default=1.0, description="multiplier of the normalized action for derivative modes")
    noise: UnitInterval = Field(default=0.0, description="uniform noise, as a fraction of the action range")


# ---------------------------------------------------------------- reward, success


class RewardTerm(StrictModel):
    term: str
    weight: float = 1.0
    params: dict[str, float | int | str] = Field(default_factory=dict)

    @field_validator("term")
    @classmethod
    def _known(cls, term: str) -> str:
        return _check_name(term, REWARD_TERMS, "reward term", "reward")

    @field_validator("params")
    @classmethod
    def _params(cls, params: dict[str, float | int | str], info: ValidationInfo) -> dict[str, float | int | str]:
        # A field validator (not a model validator) so the error points at `params`, not the whole term.
        from dexspec.schema.units import parse_angle

        term = info.data.get("term")
        if term not in REWARD_TERMS:
            return params  # the term name itself is the error, reported on `term`
        expected = REWARD_TERMS[term].params
        params = dict(params)
        for key, value in params.items():
            if key not in expected:
                allowed = ", ".join(expected) or "none"
                raise ValueError(f"unknown param '{key}' for reward term '{term}'; expected: {allowed}")
            if expected[key] == "angle":
                params[key] = parse_angle(value)
            elif expected[key] in NAME_PARAMS and not isinstance(value, str):
                raise ValueError(
                    f"param '{key}' of reward term '{term}' is the name of a {expected[key]}, got {value!r}"
                )
        missing = [k for k in expected if k not in params]
        if missing:
            raise ValueError(f"reward term '{term}' needs params: {', '.join(missing)}")
        return params


class Success(StrictModel):
    signal: str = "object_angle_error"
    criterion: Literal["fraction_below", "any_above"] = "fraction_below"
    threshold: Angle = Field(default=0.3490658503988659, description="20deg by default")
    min_fraction: UnitInterval = Field(default=0.2, description="fraction_below: share of steps that must be below")

    @field_validator("signal")
    @classmethod
    def _known(cls, signal: str) -> str:
        return _check_name(signal, SUCCESS_SIGNALS, "success signal")


#: The plant effects a held-out "real" plant has and no sim2real training strategy randomizes (all off by default).
PLANT_EFFECTS = ("action_latency", "deadband", "max_torque")
MAX_ACTION_LATENCY = 1000  # control steps: the delay line holds one (N, joints) control array per step


class Randomization(StrictModel):
    """The simulated plant: multiplier ranges drawn per environment per reset (a range ``[x, x]`` or a bare number
    is the fixed plant ``x``), and fixed plant effects (latency, deadband) for held-out sim-to-real plants."""

    kp: Range | None = Field(default=None, description="multiplier range of the PD position gain")
    kd: Range | None = Field(default=None, description="multiplier range of the PD damping gain")
    friction: Range | None = Field(default=None, description="multiplier range of contact friction")
    damping: Range | None = Field(default=None, description="multiplier range of joint damping")
    max_torque: Range | None = Field(
        default=None,
        description="multiplier range of the actuators' force limit: a weaker or stronger servo (torque modes: "
        "the motor's whole torque-speed line)",
    )
    action_latency: int = Field(
        default=0,
        ge=0,
        le=MAX_ACTION_LATENCY,
        description="control steps from an action to the plant applying it (the first steps hold the start controls)",
    )
    deadband: Angle = Field(
        default=0.0,
        ge=0,
        description="rad: servo deadband, position errors below it are ignored (PD action modes)",
    )
    previous_action_in_state: bool = Field(default=False, description="sim2real C: last action is observed")

    @model_serializer(mode="wrap")
    def _omit_effects_that_are_off(self, handler: SerializerFunctionWrapHandler) -> dict:
        # A plant effect at its default is left out of the dump, so a spec that does not use one resolves to the
        # spec.yaml (and spec_sha256) it had before the effects existed: old run folders still resume and evaluate.
        data = handler(self)
        for name in PLANT_EFFECTS:
            if name in data and getattr(self, name) == Randomization.model_fields[name].default:
                del data[name]
        return data


# ---------------------------------------------------------------- hardware


class Calibration(StrictModel):
    scale: list[float] | None = None
    offset: list[float] | None = None


class Safety(StrictModel):
    max_velocity: PositiveFloat = Field(
        default=2.094,
        description="rad/s per joint: the servos' Profile Velocity and the command rate limit; at most the robot "
        "profile's joint speed limit (the D'Claw's 2pi/3, ROBEL), which the simulation enforces too",
    )
    max_current_ma: PositiveFloat = 1200.0
    max_temperature_c: PositiveFloat = 70.0
    watchdog_timeout: Duration = Field(
        default=0.2, gt=0, description="time without a bus reply before torque off (200ms)"
    )
    reset_tolerance: Angle = Field(default=0.1, description="joint error accepted after a scripted reset")
    reset_retries: int = Field(default=3, ge=0)


class Hardware(StrictModel):
    port: str = "/dev/ttyUSB0"
    baud: int = Field(default=1_000_000, description="bus baud rate; bounds the control rate")
    motor_ids: list[int] = Field(
        default_factory=lambda: [10, 11, 12, 20, 21, 22, 30, 31, 32], description="Dynamixel id of each joint"
    )
    object_motor_id: int = 50
    model_number: int | None = Field(default=None, description="expected Dynamixel model number of every finger servo")
    calibration: Calibration = Field(default_factory=Calibration)
    safety: Safety = Field(default_factory=Safety)


MIN_TIMESTEP, MAX_TIMESTEP = 0.0001, 0.02  # seconds: sim.timestep's bounds


class Sim(StrictModel):
    """Which physics engine steps the compiled model, and on what.

    ``engine: warp`` runs the same compiled MjModel, task core, randomization, resets and set-point ramp on MuJoCo
    Warp (``pip install 'dexspec[warp]'``), so that ``device: cuda`` can step thousands of worlds on a GPU. Its
    float32 arithmetic and its own contact pipeline make trajectories agree with the C engine's only to a
    tolerance, which is why the engine is part of the spec (and of its hash) while ``threads`` never changes a
    result. The engine fields are left out of the resolved spec while they hold their defaults, so a spec that
    does not name them hashes as it did before they existed (old run folders still resume and evaluate).
    """

    threads: int | None = Field(
        default=None,
        ge=1,
        description="simulation threads; null: every core this process may use (a sweep divides them among its jobs)",
    )
    engine: Literal["mujoco", "warp"] = Field(
        default="mujoco",
        description="physics engine: mujoco (the C engine, float64) | warp (MuJoCo Warp, float32; CPU or GPU)",
    )
    device: Literal["cpu", "cuda"] = Field(
        default="cpu", description="where engine warp runs: cpu | cuda (a GPU); the mujoco engine runs on the CPU"
    )
    timestep: float | None = Field(
        default=None,
        description="physics step in seconds, 0.0001-0.02, the control period a whole multiple of it; null: the "
        "largest step <= 10 ms (and <= the robot's and object's stable limits) that divides the control period",
    )

    @field_validator("timestep")
    @classmethod
    def _timestep_in_range(cls, value: float | None) -> float | None:
        # ROBEL's own scenes step at 2.5 ms, dexspec's default is 10 ms (the models' contacts were checked stable
        # up to it); below 0.1 ms a run is only slower, 20 ms is twice the largest step checked
        if value is not None and not (MIN_TIMESTEP <= value <= MAX_TIMESTEP):
            raise ValueError(
                f"expected a physics step from {MIN_TIMESTEP} to {MAX_TIMESTEP} s (0.1-20 ms), got {value:g}"
            )
        return value

    @model_serializer(mode="wrap")
    def _omit_default_engine(self, handler: SerializerFunctionWrapHandler) -> dict:
        data = handler(self)
        for name, default in (("engine", "mujoco"), ("device", "cpu"), ("timestep", None)):
            if name in data and data.get(name) == default:
                data.pop(name)
        return data


# ---------------------------------------------------------------- the spec


class Spec(StrictModel):
    format_version: int = Field(
        default=FORMAT_VERSION,
        exclude=True,  # not in the resolved spec's dump, nor its hash: it says how to read a file, not what is trained
        description="the spec format the file is written in (dexspec show writes it; absent: the current format, "
        "or format 1 in a run folder's spec.yaml); an earlier format is migrated (schema/migrate.py)",
    )
    name: str = Field(min_length=1, description="experiment name, used for run folders and logs")
    seed: int = Field(default=0, ge=0, le=MAX_SEED, description="same spec + seed -> same result")
    backend: Literal["sim", "hardware"] = Field(default="sim", description="sim (MuJoCo) or hardware (Dynamixel)")
    description: str = ""
    robot: Robot = Field(default_factory=DClaw)
    object: Obj = Field(default_factory=Valve)
    goal: Goal = Field(default_factory=Goal)
    observation: Observation
    action: Action = Field(default_factory=Action)
    reward: dict[str, RewardTerm] = Field(min_length=1)
    success: Success = Field(default_factory=Success)
    algorithm: Algorithm = Field(default_factory=Algorithm)
    evaluation: Evaluation = Field(default_factory=Evaluation)
    randomization: Randomization = Field(default_factory=Randomization)
    hardware: Hardware | None = None
    logging: Logging = Field(default_factory=Logging)
    sim: Sim = Field(
        default_factory=Sim, description="physics engine and simulation resources (threads: no effect on results)"
    )

    @model_validator(mode="before")
    @classmethod
    def _migrated(cls, value: object) -> object:
        """A spec that names an earlier format is brought to the current one first (`migrate.upgrade`); a format
        this dexspec cannot read is left for the ``format_version`` check to report on its field."""
        if isinstance(value, dict) and KEY in value:
            try:
                return upgrade(value)
            except FormatVersionError:
                return value
        return value

    @field_validator("format_version", mode="before")
    @classmethod
    def _current_format(cls, value: object) -> object:
        try:  # after `_migrated`, anything but the current format is one this dexspec cannot read
            version_of({KEY: value})
        except FormatVersionError as error:
            raise ValueError(str(error).removeprefix(f"{KEY}: ").removeprefix(f"{KEY} ")) from None
        return value

    @property
    def control_period(self) -> float:
        return 1.0 / self.robot.control_rate

    @model_validator(mode="after")
    def _control_period_a_multiple_of_the_timestep(self) -> Spec:
        step = self.sim.timestep
        if step is not None:
            ratio = self.control_period / step
            if abs(ratio - round(ratio)) > 1e-6 * ratio:
                raise ValueError(
                    f"sim.timestep: the control period {self.control_period:g} s (robot.control_rate "
                    f"{self.robot.control_rate:g} Hz) is not a whole multiple of {step:g} s (it is {ratio:.4g} steps)"
                )
        return self

    @property
    def chance_level(self) -> bool:
        """Whether the run measures the chance level: ``evaluation.chance``, where ``auto`` means yes in simulation
        and no on hardware (there its 2 x confirm_rollouts episodes are robot time spent before any training)."""
        chance = self.evaluation.chance
        return self.backend != "hardware" if chance == "auto" else bool(chance)

    @field_validator("name")
    @classmethod
    def _safe_name(cls, name: str) -> str:
        # The name becomes Hydra's job name (an override: ',' would start a sweep), the MuJoCo model name (XML: a
        # NUL is an error) and log prefixes.
        if name and not _NAME.fullmatch(name):
            bad = sorted({c for c in name if not _NAME.fullmatch(c)})
            shown = ", ".join(repr(c) for c in bad[:5])
            raise ValueError(
                f"may hold only letters, digits and _ - . + (at most 100), got {len(name)} characters with {shown}"
                if bad
                else f"may be at most 100 characters, got {len(name)}"
            )
        return name


def _check_name(name: str, known: Mapping[str, object], what: str, kind: str | None = None) -> str:
    """``name`` if ``known`` has it; else one line with the closest name (and, for a ``kind`` of term plugins may
    add, why no installed plugin provides it: ``catalog.unknown_term``)."""
    if name in known:
        return name
    import difflib

    from dexspec.schema.catalog import unknown_term

    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.5)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    if kind is not None:
        raise ValueError(unknown_term(what, name, kind, hint, known))
    raise ValueError(f"unknown {what} '{name}'{hint} (expected one of: {', '.join(known)})")
