"""The ``dynamixel_sdk`` objects the bus drives: a port handler with the adapter's latency, and a Protocol 2.0 packet
handler that refuses torque-on while a safety stop is latched (the check sits below every caller, retries included).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dexspec.hardware.ports import open_link

if TYPE_CHECKING:
    from dynamixel_sdk import PortHandler, Protocol2PacketHandler

    from dexspec.hardware.driver.bus import DynamixelBus


def make_port_handler(port: str, latency_ms: float) -> PortHandler:
    from dynamixel_sdk import PortHandler

    class _Port(PortHandler):
        """SDK port whose reply timeout assumes the adapter's real latency timer (the SDK assumes 16 ms)."""

        def setPacketTimeout(self, packet_length: int) -> None:  # noqa: N802 (SDK name)
            self.packet_start_time = self.getCurrentTime()
            self.packet_timeout = self.tx_time_per_byte * packet_length + 2.0 * latency_ms + 2.0

        def setupPort(self, cflag_baud: int) -> bool:  # noqa: N802 (SDK name)
            if not str(self.port_name).startswith("inproc://"):
                return super().setupPort(cflag_baud)
            self.ser = open_link(self.port_name)  # an in-process emulator (lockstep): no serial device
            self.is_open = True
            self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
            return True

    return _Port(port)


def make_packet_handler(bus: DynamixelBus) -> Protocol2PacketHandler:
    from dynamixel_sdk import COMM_RX_CORRUPT, COMM_SUCCESS, Protocol2PacketHandler

    class _Checked(Protocol2PacketHandler):
        """The SDK's handler, but a status packet must carry exactly the bytes that were asked for.

        The SDK slices ``length`` bytes out of whatever status packet of the right id comes next; after a timeout
        that can be the late reply to an earlier, different read (a 21-byte state block read as a 7-byte flag
        block, say). Such a packet is reported as corrupt instead, and the caller retries.

        A torque-on packet (and each retry of it) goes out only after the safety latch has been checked under
        ``bus.arm_lock``, the lock the watchdog holds while it trips.
        """

        def txPacket(self, port, txpacket):  # noqa: N802 (SDK name)
            if not bus._arming:
                return super().txPacket(port, txpacket)
            with bus.arm_lock:
                bus.check_before_torque_on()
                return super().txPacket(port, txpacket)

        def readRx(self, port, dxl_id, length):  # noqa: N802 (SDK name)
            while True:
                rxpacket, result = self.rxPacket(port, False)
                if result != COMM_SUCCESS or rxpacket[4] == dxl_id:
                    break
            if result != COMM_SUCCESS:
                return [], result, 0
            if (rxpacket[5] | (rxpacket[6] << 8)) != length + 4:  # INST + ERR + params + CRC
                return [], COMM_RX_CORRUPT, 0
            return list(rxpacket[9 : 9 + length]), result, rxpacket[8]

        def readTxRx(self, port, dxl_id, address, length):  # noqa: N802 (SDK name)
            tx = [0] * 14
            tx[4], tx[5], tx[6], tx[7] = dxl_id, 7, 0, 0x02  # READ: address (2), length (2)
            tx[8:12] = [address & 0xFF, address >> 8, length & 0xFF, length >> 8]
            rxpacket, result, error = self.txRxPacket(port, tx)
            if result != COMM_SUCCESS:
                return [], result, error
            if rxpacket is None or (rxpacket[5] | (rxpacket[6] << 8)) != length + 4:  # None: a broadcast read
                return [], COMM_RX_CORRUPT, 0
            return list(rxpacket[9 : 9 + length]), result, error

    return _Checked()
