"""Drive a vehicle in-process on a fake clock, every message round-tripped through real MAVLink 2 encoding.

:class:`LockstepGcs` plays a ground station on one link: what it sends is packed with its own ``MAVLink``
codec's identity and parsed by the vehicle side's parser, and what the vehicle sends back is packed with the
vehicle's identity and decoded again from those bytes, CRC checked, exactly as over a socket but without
one. Both directions pack with :class:`~mavsail.vehicle.packet.PacketEncoder` (the bytes pymavlink's
``msg.pack`` gives, for less); each packet arrives whole, so
:class:`~mavsail.vehicle.packet.PacketDecoder` decodes it at once into the message pymavlink's parser would
give, and a packet it does not take goes through that parser. Simulated time advances only when the caller
says so (:meth:`LockstepGcs.run_until`), which makes protocol tests and users' CI deterministic.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.vehicle.config import VehicleConfig
from mavsail.vehicle.outbox import Outgoing
from mavsail.vehicle.packet import PacketDecoder, PacketEncoder
from mavsail.vehicle.vehicle import Vehicle, after_reboot


def lockstep(config: VehicleConfig | None = None, now_s: float = 0.0) -> tuple[Vehicle, LockstepGcs]:
    """A vehicle booted at ``now_s`` and a :class:`LockstepGcs` on link 0, brought to ``now_s`` (the boot's
    first messages are in its ``received``): the usual start of an in-process test or script."""
    vehicle = Vehicle(config if config is not None else VehicleConfig(), now_s)
    gcs = LockstepGcs(vehicle, now_s)
    gcs.run_until(now_s)
    return vehicle, gcs


class LockstepGcs:
    """A ground station wired to ``vehicle`` on link ``link`` with simulated time under the caller's control.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle to talk to.
    now_s : float
        Simulated time to start at (the vehicle's boot time or later).
    sysid, compid : int
        This ground station's MAVLink identity (MAVProxy uses 255/230, QGC 255/190, MAVSDK 245/190).
    link : int
        The link number the vehicle sees the messages arrive on.
    """

    def __init__(
        self, vehicle: Vehicle, now_s: float, sysid: int = 255, compid: int = 190, link: int = 0
    ) -> None:
        self.vehicle = vehicle
        self.now_s = float(now_s)
        self.link = link
        self._gcs_codec = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._gcs_codec.robust_parsing = True
        self._gcs_decoder = PacketDecoder(self._gcs_codec)
        self._gcs_encoder = PacketEncoder(self._gcs_codec)
        self._vehicle_rx = mavlink.MAVLink(None)
        self._vehicle_rx.robust_parsing = True
        self._vehicle_tx = mavlink.MAVLink(None, srcSystem=vehicle.sysid, srcComponent=1)
        self._vehicle_encoder = PacketEncoder(self._vehicle_tx)
        #: every message received from the vehicle, in order, as ``(time_s, message)``
        self.received: list[tuple[float, Any]] = []
        #: messages the vehicle addressed to another link (not delivered to this ground station)
        self.not_for_me: list[Outgoing] = []

    def _deliver(self, outgoing: list[Outgoing]) -> list[Any]:
        got: list[Any] = []
        if not outgoing:
            return got
        self._vehicle_tx.srcSystem = self.vehicle.sysid
        encode = self._vehicle_encoder.encode
        decode = self._gcs_decoder.decode
        received = self.received
        now_s = self.now_s
        for link, msg in outgoing:
            if link is not None and link != self.link:
                self.not_for_me.append((link, msg))
                continue
            data = encode(msg)
            parsed = decode(data)
            if parsed is None:  # not for the whole-packet decoder: pymavlink's parser, as over a socket
                for parsed in self._gcs_codec.parse_buffer(data) or ():
                    got.append(parsed)
                    received.append((now_s, parsed))
                continue
            got.append(parsed)
            received.append((now_s, parsed))
        return got

    def send(self, msg: Any) -> list[Any]:
        """Send one message now; return the vehicle's replies (decoded)."""
        data = self._gcs_encoder.encode(msg)
        return self._receive_all(self._vehicle_rx.parse_buffer(data) or [])

    def _receive_all(self, parsed: list[Any]) -> list[Any]:
        """Hand each parsed message to the vehicle, deliver its replies, then apply the reboot rule."""
        replies: list[Outgoing] = []
        for msg in parsed:
            replies.extend(self.vehicle.receive(msg, self.now_s, self.link))
        got = self._deliver(replies)
        self.vehicle = after_reboot(self.vehicle, self.now_s)
        return got

    def send_bytes(self, data: bytes) -> list[Any]:
        """Feed raw bytes as one datagram (a fresh parser, nothing carries over); return the replies."""
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        return self._receive_all(parser.parse_buffer(data) or [])

    def command_long(
        self, command: int, *params: float, target_system: int | None = None, target_component: int = 1
    ) -> list[Any]:
        """Send a COMMAND_LONG with up to seven parameters; return the replies."""
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        target = self.vehicle.sysid if target_system is None else target_system
        return self.send(mavlink.MAVLink_command_long_message(target, target_component, command, 0, *p))

    def run_until(self, t_s: float, on_message: Callable[[float, Any], None] | None = None) -> list[Any]:
        """Advance simulated time to ``t_s``, polling the vehicle at each deadline; return what arrived."""
        got: list[Any] = []
        while True:
            deadline = self.vehicle.next_deadline()
            if deadline > t_s:
                break
            self.now_s = max(self.now_s, deadline)
            msgs = self._deliver(self.vehicle.poll(self.now_s))
            self.vehicle = after_reboot(self.vehicle, self.now_s)  # a reboot the boat's own timer asked for
            if on_message is not None:
                for m in msgs:
                    on_message(self.now_s, m)
            got.extend(msgs)
        self.now_s = max(self.now_s, t_s)
        msgs = self._deliver(self.vehicle.poll(self.now_s))
        self.vehicle = after_reboot(self.vehicle, self.now_s)
        if on_message is not None:
            for m in msgs:
                on_message(self.now_s, m)
        got.extend(msgs)
        return got

    def run_for(self, duration_s: float, on_message: Callable[[float, Any], None] | None = None) -> list[Any]:
        """Advance simulated time by ``duration_s``; return what arrived."""
        return self.run_until(self.now_s + duration_s, on_message)

    def last(self, msg_type: str) -> Any:
        """The latest message of ``msg_type`` received so far, or None."""
        for _, msg in reversed(self.received):
            if msg.get_type() == msg_type:
                return msg
        return None
