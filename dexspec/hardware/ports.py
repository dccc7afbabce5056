"""The port names of ``spec.hardware.port`` that are not a serial device, shared by the driver and the emulator.

``emulator://PLANT?FAULTS`` names the bus emulator (`dexspec.hardware.emulator`) and the faults it injects: lost and
corrupt packets, late replies, a dead return line, missing servos, overload/overheating, spontaneous reboots, wrong
models, miscalibrated encoders. They can be set on a running emulator (``emu.faults.drop_rate = 0.1``) or written
into the port URL of a spec, ``hardware.port: "emulator://first_order?missing=21&drop=0.1"``, so
`dexspec validate --hardware` and `dexspec run` can be tried against a faulty robot without code.

``inproc://NAME`` is a running in-process emulator's end of the line (`InProcessLink`), looked up by name in
`open_link` when the driver's port handler opens it.

Why this module is shared rather than the emulator's: the driver checks an emulator URL before a run (one parser,
one message, and no emulator or MuJoCo loaded to refuse a typo), and opens an ``inproc://`` name without importing
the emulator. The emulator imports it for `Faults`; neither side imports the other through it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol
from urllib.parse import parse_qsl, urlencode

from dexspec.core.task import TaskError
from dexspec.hardware.section import hardware_section

if TYPE_CHECKING:
    from dexspec.schema import Spec


@dataclass
class Faults:
    """Fault injection; change fields at any time while the emulator runs (reads are atomic enough)."""

    drop_rate: float = 0.0  # share of instruction packets that get no reply at all
    crc_error_rate: float = 0.0  # share of replies sent with a corrupted CRC
    late_rate: float = 0.0  # share of replies delayed by late_s
    late_s: float = 0.0
    dead: bool = False  # no reply reaches the host any more (broken return line); servos still obey commands
    missing_ids: set[int] = field(default_factory=set)  # servos not on the bus
    overload_ids: set[int] = field(default_factory=set)  # report overload (torque off, alert bit)
    overheat_ids: set[int] = field(default_factory=set)  # report overheating (temperature, torque off)
    wrong_model: dict[int, int] = field(default_factory=dict)  # id -> model number it reports
    reboot_ids: set[int] = field(default_factory=set)  # servos that spontaneously reboot (once each) ...
    reboot_after_goals: int = 30  # ... once they have received this many goal positions (mid-episode, not in reset)
    position_bias: dict[int, float] = field(default_factory=dict)  # id -> rad added to what the encoder reads

    @classmethod
    def from_query(cls, query: str, ids: list[int] | None = None) -> Faults:
        """Faults from a port URL's query, e.g. ``emulator://first_order?missing=21&drop=0.1&bias=11:3.0``.

        Keys: missing, overload, overheat, reboot (comma-separated ids), drop, crc (rates in [0, 1]), late
        (rate:seconds), dead (1/0), bias (id:rad,...), model (id:number,...). Anything else, or a value of the wrong
        form, raises `EmulatorURLError` naming the key and what was expected; with ``ids`` (the bus's servo ids) an
        id that is not on the bus is an error too, since such a fault would silently inject nothing.
        """
        f = cls()
        sets = {"missing": "missing_ids", "overload": "overload_ids", "overheat": "overheat_ids"}
        sets["reboot"] = "reboot_ids"
        pairs_in = parse_qsl(query, keep_blank_values=True)
        _refuse_repeats([k for k, _ in pairs_in])
        for key, value in pairs_in:
            if key in sets:
                setattr(f, sets[key], {_id(key, v, ids) for v in value.split(",") if v.strip()})
            elif key == "drop":
                f.drop_rate = _rate(key, value)
            elif key == "crc":
                f.crc_error_rate = _rate(key, value)
            elif key == "late":
                rate, _, secs = value.partition(":")
                f.late_rate = _rate(key, rate)
                f.late_s = _number(key, secs, "RATE:SECONDS with SECONDS >= 0 (e.g. late=0.3:0.05)") if secs else 0.05
                if f.late_s < 0:
                    raise EmulatorURLError(f"{key}: expected SECONDS >= 0 after the colon, got '{secs}'")
            elif key == "dead":
                if value.strip().lower() not in _BOOLS:
                    raise EmulatorURLError(f"dead: expected 1 or 0, got '{value}'")
                f.dead = _BOOLS[value.strip().lower()]
            elif key in ("bias", "model"):
                what = "ID:RAD" if key == "bias" else "ID:MODEL_NUMBER"
                pairs = {}
                for item in (p for p in value.split(",") if p.strip()):
                    k, sep, v = item.partition(":")
                    if not sep:
                        raise EmulatorURLError(f"{key}: expected {what}[,{what}...], got '{item}'")
                    dxl_id = _id(key, k, ids)
                    if dxl_id in pairs:
                        raise EmulatorURLError(f"{key}: servo {dxl_id} is given twice, expected one {what} per servo")
                    pairs[dxl_id] = v
                if key == "bias":
                    f.position_bias = {k: _bias(v) for k, v in pairs.items()}
                else:
                    f.wrong_model = {k: _model_number(v) for k, v in pairs.items()}
            else:
                raise EmulatorURLError(f"unknown emulator fault '{key}' (expected one of: {', '.join(KNOWN_KEYS)})")
        return f


_ID_KEYS = ("missing", "overload", "overheat", "reboot", "bias", "model")
MAX_MODEL_NUMBER = 0xFFFF  # Model Number (0) is two bytes
KNOWN_KEYS = ("missing", "overload", "overheat", "reboot", "drop", "crc", "late", "dead", "bias", "model", "lockstep")
_BOOLS = {"1": True, "true": True, "yes": True, "0": False, "false": False, "no": False, "": False}


class EmulatorURLError(TaskError, ValueError):
    """An ``emulator://`` port URL that cannot be honoured; the message names the key and what it expects.

    A `TaskError`, as the driver's `BusError` is: every command that reports a port it cannot use reports this one
    in one line too.
    """


def _number(key: str, text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise EmulatorURLError(f"{key}: expected {what}, got '{text}'") from None
    if not math.isfinite(value):
        raise EmulatorURLError(f"{key}: expected a finite {what}, got '{text}'")
    return value


def _integer(key: str, text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise EmulatorURLError(f"{key}: expected {what} (whole numbers), got '{text}'") from None


def _refuse_repeats(keys: list[str]) -> None:
    """A key given twice is refused: a parse into fields keeps only the last value, so ``missing=10&missing=11``
    would inject one missing servo, not the two the URL seems to ask for."""
    for key in dict.fromkeys(keys):
        if keys.count(key) > 1:
            hint = f" (several servos go in one value: {key}=10,11)" if key in _ID_KEYS else ""
            raise EmulatorURLError(f"{key}: given {keys.count(key)} times, expected it once{hint}")


def _model_number(text: str) -> int:
    """Model Number (address 0) is a uint16: a value outside 0..65535 would wrap on the wire (66566 -> 1030)."""
    value = _integer("model", text, "ID:MODEL_NUMBER")
    if not 0 <= value <= MAX_MODEL_NUMBER:
        raise EmulatorURLError(f"model: expected a model number in 0..{MAX_MODEL_NUMBER} (a uint16), got '{text}'")
    return value


def _bias(text: str) -> float:
    """An encoder offset within half a turn: the X series' absolute encoder reads one turn, so a larger slip is the
    same reading as a smaller one the other way, and an absurd value (1e308) would overflow the position register."""
    value = _number("bias", text, "ID:RAD")
    if abs(value) > math.pi:
        raise EmulatorURLError(f"bias: expected an offset in [-pi, pi] rad (half a turn), got '{text}'")
    return value


def _rate(key: str, text: str) -> float:
    value = _number(key, text, "a rate between 0 and 1")
    if not 0.0 <= value <= 1.0:
        raise EmulatorURLError(f"{key}: expected a rate between 0 and 1, got '{text}'")
    return value


def _id(key: str, text: str, ids: list[int] | None) -> int:
    dxl_id = _integer(key, text.strip(), "servo ids")
    if ids is not None and dxl_id not in ids:
        raise EmulatorURLError(
            f"{key}: servo {dxl_id} is not on this bus (hardware.motor_ids and object_motor_id: "
            f"{', '.join(map(str, ids))})"
        )
    return dxl_id


def parse_emulator_url(port: str, ids: list[int] | None = None) -> tuple[str, Faults, bool]:
    """``emulator``, ``emulator://``, ``emulator://mujoco?lockstep=1&drop=0.1`` -> (plant kind, faults, lockstep).

    The one parser of these URLs: `dexspec validate --hardware`, `dexspec run` (before a run folder is made) and the
    emulator itself all call it, so they accept and refuse the same URLs with the same message, which starts with
    ``hardware.port '<url>':``.
    """
    rest = port.split("://", 1)[1] if "://" in port else ""
    plant, _, query = rest.partition("?")
    try:
        if plant not in ("", "auto", "mujoco", "first_order"):
            raise EmulatorURLError(f"unknown emulator plant '{plant}' (expected mujoco or first_order)")
        pairs = parse_qsl(query, keep_blank_values=True)
        _refuse_repeats([k for k, _ in pairs])
        lockstep = False
        for k, v in pairs:
            if k == "lockstep":
                if v.strip().lower() not in _BOOLS:
                    raise EmulatorURLError(f"lockstep: expected 1 or 0, got '{v}'")
                lockstep = _BOOLS[v.strip().lower()]
        faults = Faults.from_query(urlencode([(k, v) for k, v in pairs if k != "lockstep"]), ids)
    except EmulatorURLError as exc:
        raise EmulatorURLError(f"hardware.port '{port}': {exc}") from None
    return plant or "auto", faults, lockstep


def is_emulator_port(port: str) -> bool:
    """Whether ``hardware.port`` names the emulator (``emulator`` or an ``emulator://`` URL) rather than a device."""
    return port == "emulator" or port.startswith("emulator://")


def check_port(spec: Spec) -> None:
    """Raise `EmulatorURLError` if ``spec.hardware.port`` is an emulator URL that `parse_emulator_url` refuses."""
    hw = getattr(spec, "hardware", None)
    if hw is not None and is_emulator_port(hw.port):
        hw = hardware_section(spec)  # object_motor_id: an MJCF object's declared sensor (object.sensors)
        parse_emulator_url(hw.port, [*hw.motor_ids, hw.object_motor_id])


class InProcessPort(Protocol):
    """What the driver's port handler uses of an in-process link: pyserial's names (`emulator.link.InProcessLink`)."""

    is_open: bool

    def write(self, data: bytes | list[int]) -> int: ...

    def read(self, size: int = 1) -> bytes: ...


_LINKS: dict[str, InProcessPort] = {}


def register_link(name: str, link: InProcessPort | None) -> None:
    """Make an in-process link reachable at ``name`` (``inproc://...``), or unreachable with ``link=None``."""
    if link is None:
        _LINKS.pop(name, None)
    else:
        _LINKS[name] = link


def open_link(name: str) -> InProcessPort:
    """The link of a running in-process emulator; `OSError` (what pyserial raises) if none has that name."""
    link = _LINKS.get(name)
    if link is None:
        raise OSError(f"no in-process emulator is running at {name}")
    link.is_open = True
    return link
