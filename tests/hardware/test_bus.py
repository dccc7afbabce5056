"""The bus driver's own contract (the emulator and safety tests drive it through a task)."""

from __future__ import annotations

import numpy as np
import pytest

from dexspec.hardware import protocol as P
from dexspec.hardware.driver.bus import BusError, DynamixelBus
from hardware.hardware_helpers import hw_spec


@pytest.mark.parametrize(
    "use",
    [
        lambda bus: bus.ping(1),
        lambda bus: bus.read(1, P.XTable.PRESENT_POSITION),
        lambda bus: bus.write_goals(np.zeros(len(bus.ids))),
    ],
)
def test_a_bus_used_before_open_says_so(use):
    bus = DynamixelBus(hw_spec(), "/dev/ttyUSB0")
    with pytest.raises(BusError, match=r"bus on /dev/ttyUSB0 is not open: call open\(\) first"):
        use(bus)
