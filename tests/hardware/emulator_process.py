"""The bus emulator in a process of its own, on a pty, as a robot is to dexspec: it outlives a killed host.

``python tests/hardware/emulator_process.py SPEC [OVERRIDE...]`` serves the spec's servos on a pty (the unmodified
SDK opens it as it would a USB2Dynamixel) and prints one line, ``port /dev/pts/N``. It then answers commands on
stdin, one JSON line each on stdout:

- ``state``: the servos as they are now (torque, Bus Watchdog register, when its watchdog expired, the joint
  angles) and ``now``, this host's ``time.monotonic()`` (one clock for every process);
- ``fresh``: forget a packet a killed host left half-written (a new host starts on a clean line);
- ``quit``: stop serving and exit.
"""

from __future__ import annotations

import json
import sys
import time

from dexspec.hardware.driver.connect import start_pose
from dexspec.hardware.emulator import Emulator
from dexspec.hardware.protocol import PacketReader
from dexspec.schema.loader import load_spec


def state(emu: Emulator) -> dict:
    with emu._lock:
        return {
            "now": time.monotonic(),
            "torque": {str(i): on for i, on in emu.torque_enabled().items()},
            "watchdog": {str(i): v for i, v in emu.bus_watchdogs().items()},
            "expired_at": {str(i): s.watchdog_expired_at for i, s in emu.servos.items()},
            "ids": emu.ids,  # the finger servos, in the order of positions and goals
            "positions": [float(x) for x in emu.joint_positions()],
            "goals": [emu.goal_radians(i) for i in emu.ids],
        }


def main(argv: list[str]) -> None:
    spec = load_spec(argv[0], argv[1:], require_demos=False)
    emu = Emulator(spec, plant="first_order", seed=spec.seed, q0=start_pose(spec), link="pty")
    with emu:
        print(f"port {emu.port}", flush=True)
        for line in sys.stdin:
            command = line.strip()
            if command == "state":
                print(json.dumps(state(emu)), flush=True)
            elif command == "fresh":
                with emu._lock:
                    emu._reader = PacketReader()
                print("{}", flush=True)
            elif command == "quit":
                break


if __name__ == "__main__":
    main(sys.argv[1:])
