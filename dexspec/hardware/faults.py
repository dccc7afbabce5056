"""Faults a real Dynamixel bus shows, for the emulator to inject: lost and corrupt packets, late replies, a dead
return line, missing servos, overload/overheating, spontaneous reboots, wrong models, miscalibrated encoders.

They can be set on a running emulator (``emu.faults.drop_rate = 0.1``) or written into the port URL of a spec,
``hardware.port: "emulator://first_order?missing=21&drop=0.1"``, so `dexspec validate --hardware` and `dexspec run`
can be tried against a faulty robot without code.
"""

from __future__ import annotations

from dataclasses import dataclass, field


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
    def from_query(cls, query: str) -> Faults:
        """Faults from a port URL's query, e.g. ``emulator://first_order?missing=21&drop=0.1&bias=11:3.0``.

        Keys: missing, overload, overheat, reboot (comma-separated ids), drop, crc (rates), late (rate:seconds),
        dead (1), bias (id:rad,...), model (id:number,...). Unknown keys are an error naming the known ones.
        """
        from urllib.parse import parse_qsl

        f = cls()
        ids = {"missing": "missing_ids", "overload": "overload_ids", "overheat": "overheat_ids", "reboot": "reboot_ids"}
        for key, value in parse_qsl(query, keep_blank_values=True):
            if key in ids:
                setattr(f, ids[key], {int(v) for v in value.split(",") if v})
            elif key == "drop":
                f.drop_rate = float(value)
            elif key == "crc":
                f.crc_error_rate = float(value)
            elif key == "late":
                rate, _, secs = value.partition(":")
                f.late_rate, f.late_s = float(rate), float(secs or 0.05)
            elif key == "dead":
                f.dead = value not in ("0", "false", "")
            elif key in ("bias", "model"):
                pairs = dict(p.split(":") for p in value.split(",") if p)
                if key == "bias":
                    f.position_bias = {int(k): float(v) for k, v in pairs.items()}
                else:
                    f.wrong_model = {int(k): int(v) for k, v in pairs.items()}
            else:
                known = ", ".join([*ids, "drop", "crc", "late", "dead", "bias", "model"])
                raise ValueError(f"unknown emulator fault '{key}' (expected: {known})")
        return f


def parse_emulator_url(port: str) -> tuple[str, Faults, bool]:
    """``emulator``, ``emulator://``, ``emulator://mujoco?lockstep=1&drop=0.1`` -> (plant kind, faults, lockstep)."""
    from urllib.parse import parse_qsl, urlencode

    rest = port.split("://", 1)[1] if "://" in port else ""
    plant, _, query = rest.partition("?")
    if plant not in ("", "auto", "mujoco", "first_order"):
        raise ValueError(f"hardware.port '{port}': unknown emulator plant '{plant}' (expected mujoco or first_order)")
    pairs = parse_qsl(query, keep_blank_values=True)
    lockstep = any(k == "lockstep" and v not in ("0", "false") for k, v in pairs)
    return plant or "auto", Faults.from_query(urlencode([(k, v) for k, v in pairs if k != "lockstep"])), lockstep
