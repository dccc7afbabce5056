"""The vocabulary of the spec language: robots, term names and what each term needs.

The schema validates names against this catalogue without importing any simulator or numpy. Robots and objects are
declared here; terms are declared once, beside their functions in ``dexspec/core/terms/``, and read here from the
``vocabulary.json`` generated from those declarations, so a typo in a spec is caught at `validate` time and a term
that exists only on paper cannot slip through.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

# ---------------------------------------------------------------- robots


@dataclass(frozen=True)
class JointInfo:
    name: str
    low: float  # physical range, radians (metres for prismatic joints)
    high: float


def _dclaw_joints(prefix: str = "") -> tuple[JointInfo, ...]:
    joints = []
    for finger in range(3):
        joints.append(JointInfo(f"{prefix}f{finger}_base", -0.45, 1.35))
        joints.append(JointInfo(f"{prefix}f{finger}_mid", -2.0, 2.0))
        joints.append(JointInfo(f"{prefix}f{finger}_tip", -2.0, 2.0))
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
class RobotInfo:
    name: str
    joints: tuple[JointInfo, ...]
    hardware_available: bool
    default_motor_ids: tuple[int, ...] = ()

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)


ROBOTS: dict[str, RobotInfo] = {
    "dclaw": RobotInfo("dclaw", _dclaw_joints(), True, (10, 11, 12, 20, 21, 22, 30, 31, 32)),
    "allegro": RobotInfo("allegro", _allegro_joints(), False),
    # The hand's 9 joints plus the commanded horizontal wrist position (metres) of the arm.
    "sawyer_dclaw": RobotInfo("sawyer_dclaw", _dclaw_joints() + (JointInfo("wrist_x", -0.10, 0.30),), False),
}

OBJECTS = ("valve", "box", "door")

# ---------------------------------------------------------------- terms


@dataclass(frozen=True)
class TermInfo:
    """What a term is and which observations it needs (any one of ``needs_any`` must be observed)."""

    doc: str
    params: dict[str, str] = field(default_factory=dict)  # param name -> kind ("angle", "float", "int")
    needs_any: tuple[str, ...] = ()
    objects: tuple[str, ...] = OBJECTS
    # Observation terms only: dimensions in the observation vector, an int or "joints" (one per robot joint) or
    # "action" (one per action dimension). Demo files are checked against the sum of these.
    size: int | str = 1


def _load_vocabulary() -> dict[str, dict[str, TermInfo]]:
    """The terms, as their declarations in ``dexspec/core/terms/`` describe them (generated ``vocabulary.json``:
    this package imports no numpy, so it reads the declarations' facts rather than the declarations)."""
    raw = json.loads((Path(__file__).with_name("vocabulary.json")).read_text())
    return {
        kind: {
            name: TermInfo(
                doc=entry["doc"],
                params=dict(entry.get("params", {})),
                needs_any=tuple(entry.get("needs_any", ())),
                objects=tuple(entry.get("objects", OBJECTS)),
                size=entry.get("size", 1),
            )
            for name, entry in terms.items()
        }
        for kind, terms in raw.items()
    }


_VOCABULARY = _load_vocabulary()
OBSERVATION_TERMS: dict[str, TermInfo] = _VOCABULARY["observation"]
REWARD_TERMS: dict[str, TermInfo] = _VOCABULARY["reward"]
SUCCESS_SIGNALS: dict[str, TermInfo] = _VOCABULARY["success"]


def action_size(robot: str) -> int:
    """Dimensions of the normalized action: one per commanded joint (sawyer_dclaw: 9 hand joints + wrist = 10)."""
    return len(ROBOTS[robot].joints)


def term_size(term: str, robot: str) -> int:
    """Dimensions an observation term adds for ``robot`` (see ``TermInfo.size``)."""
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
