"""The bus emulator behind ``hardware.port: emulator://...``: a virtual D'Claw whose Dynamixel Protocol 2.0 servos
answer the driver over a pty or an in-process link, backed by a plant model of the spec.

Modules: ``bus`` (`Emulator`: the servos, the plant, the faults it injects), ``servo`` (one servo's control table),
``physics`` (the MuJoCo and first-order plants), ``link`` (the pty and in-process ends of the line). It speaks the
wire format of `dexspec.hardware.protocol` and reads its faults from the URL grammar of `dexspec.hardware.ports`;
it never imports the driver (`dexspec.hardware.driver`), so it checks the driver's bytes, not the driver's code
(a contract in pyproject.toml). Importing it loads no MuJoCo: only the MuJoCo plant does, when it is built.
"""

from __future__ import annotations

from dexspec.hardware.emulator.bus import Emulator
from dexspec.hardware.ports import Faults

__all__ = ["Emulator", "Faults"]
