"""Telemetry: the stream tables (one per link) and one builder per message id, from the boat's state now.

:data:`mavsail.vehicle.streams.DEFAULT_INTERVALS_S` says what is streamed and how often; :class:`Telemetry`
keeps a builder for each of those ids in ``builders`` (``{msg_id: builder}``), so a stream and what it sends
are looked up the same way. A message due on several links is built once and sent on each.

Stream intervals are per link, as ArduPilot keeps one set per serial port: what one ground station asks for
(SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM) changes what its own link gets; the shell names the links with
:meth:`Telemetry.set_links` (until then, one table serves every link).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail import angles
from mavsail.vehicle.arming import Arming
from mavsail.vehicle.core import SERVO_CHANNELS, BoatCore, Part
from mavsail.vehicle.failsafe import GcsFailsafe
from mavsail.vehicle.modes import ROVER_MODE_NUMBERS
from mavsail.vehicle.outbox import ALL_LINKS, Outgoing
from mavsail.vehicle.pilot import Pilot
from mavsail.vehicle.services import Services
from mavsail.vehicle.streams import StreamTable, group_members

m = mavlink

CAPABILITIES = (
    m.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | m.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | m.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | m.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    | m.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | m.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    | m.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
    | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
)
#: reported as ArduPilot 4.5.0 official (major << 24 | minor << 16 | patch << 8 | FIRMWARE_VERSION_TYPE)
FLIGHT_SW_VERSION = (4 << 24) | (5 << 16) | (0 << 8) | m.FIRMWARE_VERSION_TYPE_OFFICIAL
#: the autopilot battery's voltage in SYS_STATUS and BATTERY_STATUS, millivolts (a 3S pack, full)
BATTERY_MV = 12600
#: its current, centiamps: the electronics alone (a sailing boat has no motor to draw more)
BATTERY_CA = 30
#: its charge, percent: kept full (a solar panel tops it up), as SITL's simulated battery starts; scripts
#: that RTL below some percentage misread the MAVLink "unknown" (-1) as empty
BATTERY_REMAINING_PCT = 100
_SENSORS = (
    m.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | m.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | m.MAV_SYS_STATUS_SENSOR_3D_MAG
    | m.MAV_SYS_STATUS_SENSOR_GPS
    | m.MAV_SYS_STATUS_AHRS
)
_PREARM = m.MAV_SYS_STATUS_PREARM_CHECK
#: EKF_STATUS_REPORT flags of a settled EKF with a GPS fix, as ArduPilot's SITL reports them (831):
#: attitude, velocities and positions good, predicted positions good, not in constant-position mode
EKF_FLAGS_GOOD = (
    m.EKF_ATTITUDE
    | m.EKF_VELOCITY_HORIZ
    | m.EKF_VELOCITY_VERT
    | m.EKF_POS_HORIZ_REL
    | m.EKF_POS_HORIZ_ABS
    | m.EKF_POS_VERT_ABS
    | m.EKF_PRED_POS_HORIZ_REL
    | m.EKF_PRED_POS_HORIZ_ABS
)
#: its innovation test ratios (velocity, horizontal and vertical position, compass, terrain): the levels
#: Rover's SITL reports with a settled EKF (about 0.006, 0.005, 0.01-0.03, 0.005, 0); 1 would be the EKF's
#: rejection threshold
EKF_VARIANCES = (0.006, 0.005, 0.015, 0.005, 0.0)
_PWM_CENTRE = 1500
#: SERVO_OUTPUT_RAW's outputs after the throttle's (servo4..16): DO_SET_SERVO's, 0 until it moves them
_SPARE_CHANNELS = tuple(range(4, SERVO_CHANNELS + 1))
_NO_SPARES = (0,) * len(_SPARE_CHANNELS)
#: RC_CHANNELS 5..18: no pilot input
_NO_RC = (0,) * 14
#: how often a sailing boat sends WIND by default, seconds
WIND_INTERVAL_S = 1.0


class Telemetry(Part):
    """The per-link stream tables, REQUEST_DATA_STREAM, and the builders of every streamed message."""

    MESSAGES = ("REQUEST_DATA_STREAM",)

    def __init__(
        self, core: BoatCore, failsafe: GcsFailsafe, arming: Arming, pilot: Pilot, services: Services
    ) -> None:
        self.core = core
        self.failsafe = failsafe
        self.arming = arming
        self.pilot = pilot
        self.services = services
        self._boot_s = core.boot_s
        #: stream tables by link number; the key None (before set_links) serves every link at once
        self._tables: dict[int | None, StreamTable] = {None: StreamTable(core.boot_s)}
        #: the tables as a tuple, and the one table while a single one serves every link (polled at every
        #: deadline: no dict walk)
        self._table_list = tuple(self._tables.values())
        self._single: StreamTable | None = self._tables[None]
        self.builders: dict[int, Callable[[float], Any]] = {
            m.MAVLINK_MSG_ID_HEARTBEAT: lambda now_s: self.heartbeat(),
            m.MAVLINK_MSG_ID_ATTITUDE: self._attitude,
            m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: self._global_position_int,
            m.MAVLINK_MSG_ID_LOCAL_POSITION_NED: self._local_position_ned,
            m.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: self._extended_sys_state,
            m.MAVLINK_MSG_ID_VFR_HUD: self._vfr_hud,
            m.MAVLINK_MSG_ID_GPS_RAW_INT: self._gps_raw_int,
            m.MAVLINK_MSG_ID_SYS_STATUS: self._sys_status,
            m.MAVLINK_MSG_ID_BATTERY_STATUS: self._battery_status,
            m.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: self._servo_output_raw,
            m.MAVLINK_MSG_ID_RC_CHANNELS: self._rc_channels,
            m.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: self._nav_controller_output,
            m.MAVLINK_MSG_ID_MISSION_CURRENT: lambda now_s: self.pilot.mission_current(),
            m.MAVLINK_MSG_ID_HOME_POSITION: self.home_position,
            m.MAVLINK_MSG_ID_SYSTEM_TIME: self._system_time,
            m.MAVLINK_MSG_ID_EKF_STATUS_REPORT: self._ekf_status_report,
        }
        if core.sailing:
            # a wind vane: ArduPilot's sailboat streams WIND; WIND_COV (which ArduPilot's Rover does not
            # send) is the one MAVSDK's telemetry reads. 1 Hz each by default.
            self.builders[m.MAVLINK_MSG_ID_WIND] = self._wind
            self.builders[m.MAVLINK_MSG_ID_WIND_COV] = self._wind_cov
            for msg_id in (m.MAVLINK_MSG_ID_WIND, m.MAVLINK_MSG_ID_WIND_COV):
                self._tables[None].add_stream(msg_id, WIND_INTERVAL_S, core.boot_s)
        stop = core.faults.first("connection.heartbeat_stop")
        if stop is not None:  # the builder itself is swapped: the stream loop stays as it is
            self.builders[m.MAVLINK_MSG_ID_HEARTBEAT] = self._stopping_heartbeat(
                stop, float(stop["at_s"]), float(stop["at_s"]) + float(stop["seconds"]))

    # --- stream tables ------------------------------------------------------------------------------------
    def set_links(self, link_numbers: Iterable[int]) -> None:
        """Name the shell's links, so that each gets its own stream rates (ArduPilot's SRn_ per port).

        One link (or none) keeps the single table that serves every link; what was already asked for is
        carried over to each link's table.
        """
        numbers = sorted({int(n) for n in link_numbers})
        if len(numbers) <= 1:
            return
        template = next(iter(self._tables.values()))
        self._tables = {n: template.copy() for n in numbers}
        self._table_list = tuple(self._tables.values())
        self._single = None

    @property
    def streams(self) -> StreamTable:
        """The stream table of the first link (of every link, until :meth:`set_links` names several)."""
        return next(iter(self._tables.values()))

    def stream_table(self, link: int) -> StreamTable:
        """The stream table serving ``link`` (a link the shell never named is served by the first table)."""
        table = self._tables.get(link)
        return table if table is not None else self.streams

    def handle(self, msg: Any, now_s: float, link: int) -> list[Outgoing]:
        """REQUEST_DATA_STREAM: a group of streams on or off at a rate, on the sender's link."""
        rate_hz = int(msg.req_message_rate)
        if msg.start_stop == 0:
            interval = math.inf
        elif rate_hz <= 0:
            return []
        else:
            interval = 1.0 / rate_hz
        for msg_id in group_members(int(msg.req_stream_id)):
            self.stream_table(link).set_interval(msg_id, interval, now_s)
        return []

    def poll(self, now_s: float) -> list[Outgoing]:
        out: list[Outgoing] = []
        single = self._single
        if single is not None:  # one table serves every link (the usual case): each message once
            builders = self.builders
            for msg_id in single.due(now_s):
                builder = builders.get(msg_id)
                msg = None if builder is None else builder(now_s)
                if msg is not None:
                    out.append((ALL_LINKS, msg))
            return out
        built: dict[int, Any] = {}
        for link, table in self._tables.items():
            for msg_id in table.due(now_s):
                if msg_id not in built:  # built once, sent on every link it is due on
                    built[msg_id] = self.build(msg_id, now_s)
                msg = built[msg_id]
                if msg is not None:
                    out.append((link, msg))
        return out

    def next_deadline(self) -> float:
        single = self._single
        if single is not None:
            return single.next_deadline()
        deadline = math.inf  # asked at every poll: a loop, no generator
        for table in self._table_list:
            table_s = table.next_deadline()
            if table_s < deadline:
                deadline = table_s
        return deadline

    def build(self, msg_id: int, now_s: float) -> Any:
        """One telemetry message from the state now; None for ids this vehicle does not send."""
        builder = self.builders.get(msg_id)
        return None if builder is None else builder(now_s)

    # --- builders -----------------------------------------------------------------------------------------
    def _stopping_heartbeat(self, fault: Any, start_s: float, end_s: float) -> Callable[[float], Any]:
        """The HEARTBEAT builder under ``connection.heartbeat_stop``: None (nothing sent) in [start, end)."""

        def build(now_s: float) -> Any:
            if start_s <= now_s < end_s:
                self.core.faults.hit(fault)
                return None
            return self.heartbeat()

        return build

    def _time_boot_ms(self, now_s: float) -> int:
        return int((now_s - self._boot_s) * 1000.0) & 0xFFFFFFFF

    def _time_boot_us(self, now_s: float) -> int:
        return int((now_s - self._boot_s) * 1e6)

    def autopilot_version(self) -> mavlink.MAVLink_autopilot_version_message:
        """AUTOPILOT_VERSION: capabilities, ArduPilot's version number, a uid from the sysid."""
        uid = 0x4D415653_00000000 | self.core.sysid  # "MAVS" + sysid
        return m.MAVLink_autopilot_version_message(
            CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, list(b"mavsail\x00"), [0] * 8, [0] * 8, 0, 0, uid
        )

    def heartbeat(self) -> mavlink.MAVLink_heartbeat_message:
        """HEARTBEAT: a surface boat run by ArduPilot, the mode's flags and number, the system state."""
        mode = self.core.mode
        base = m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if mode.autopilot:
            base |= m.MAV_MODE_FLAG_GUIDED_ENABLED
        if mode.manual_input:
            base |= m.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if mode.stabilized:
            base |= m.MAV_MODE_FLAG_STABILIZE_ENABLED
        if self.core.armed:
            base |= m.MAV_MODE_FLAG_SAFETY_ARMED
        if self.failsafe.active:
            status = m.MAV_STATE_CRITICAL
        elif mode.number == ROVER_MODE_NUMBERS["HOLD"]:
            status = m.MAV_STATE_STANDBY
        else:
            status = m.MAV_STATE_ACTIVE
        return m.MAVLink_heartbeat_message(
            m.MAV_TYPE_SURFACE_BOAT, m.MAV_AUTOPILOT_ARDUPILOTMEGA, base, mode.number, status, 3
        )

    def _attitude(self, now_s: float) -> Any:
        physics = self.core.physics
        return m.MAVLink_attitude_message(
            self._time_boot_ms(now_s),
            math.radians(physics.roll_deg()),  # the heel
            0.0,
            math.radians(angles.wrap_180(physics.heading_cw_deg)),
            0.0,
            0.0,
            math.radians(angles.rate_wfn_to_cw_deg_s(physics.rate_wfn_deg_s)),
        )

    def _global_position_int(self, now_s: float) -> Any:
        core = self.core
        physics = core.physics
        lat, lon = core.lat_lon_deg
        vn, ve = physics.ground_velocity_ne_m_s()  # over the ground: with leeway and current
        return m.MAVLink_global_position_int_message(
            self._time_boot_ms(now_s),
            round(lat * 1e7),
            round(lon * 1e7),
            round(core.home_alt_m * 1000.0),
            0,
            round(vn * 100.0),
            round(ve * 100.0),
            0,
            round(physics.heading_cw_deg * 100.0) % 36000,
        )

    def _local_position_ned(self, now_s: float) -> Any:
        # north/east of the tangent plane's origin (the first home, like ArduPilot's EKF origin); z 0
        physics = self.core.physics
        vn, ve = physics.ground_velocity_ne_m_s()
        return m.MAVLink_local_position_ned_message(
            self._time_boot_ms(now_s), physics.north_m, physics.east_m, 0.0, vn, ve,
            0.0
        )

    def _extended_sys_state(self, now_s: float) -> Any:
        # what ArduPilot's Rover says: neither a VTOL nor a lander
        return m.MAVLink_extended_sys_state_message(m.MAV_VTOL_STATE_UNDEFINED, m.MAV_LANDED_STATE_UNDEFINED)

    def _vfr_hud(self, now_s: float) -> Any:
        # airspeed: the speed through the water (a boat's log); groundspeed over the ground (GPS)
        core = self.core
        physics = core.physics
        return m.MAVLink_vfr_hud_message(
            physics.speed_m_s, physics.ground_speed_m_s(), round(physics.heading_cw_deg) % 360, 0,
            core.home_alt_m, 0.0
        )

    def _gps_raw_int(self, now_s: float) -> Any:
        core = self.core
        physics = core.physics
        lat, lon = core.lat_lon_deg
        return m.MAVLink_gps_raw_int_message(
            self._time_boot_us(now_s),
            m.GPS_FIX_TYPE_3D_FIX,
            round(lat * 1e7),
            round(lon * 1e7),
            round(core.home_alt_m * 1000.0),
            80,
            120,
            round(physics.ground_speed_m_s() * 100.0),
            round(physics.course_cw_deg() * 100.0) % 36000,  # course over the ground
            14,
        )

    def sys_status_bits(self) -> tuple[int, int, int]:
        """SYS_STATUS sensor bits ``(present, enabled, health)``, the fence reported as ArduPilot does.

        ArduPilot (``GCS_MAVLINK::update_sensor_status_flags`` with ``AC_Fence::sys_status_*``) marks the
        GEOFENCE sensor present when a fence is loaded, enabled when it is also switched on (FENCE_ENABLE)
        with an action other than report-only, and *healthy unless a loaded fence is breached*, so a boat
        without a fence is healthy. Ground stations read a cleared health bit as a breach: MAVProxy says
        "fence breach" and QGroundControl shows the fence red.
        """
        core = self.core
        present = enabled = _SENSORS | _PREARM
        health = _SENSORS | (0 if self.arming.prearm_failure() else _PREARM)
        fence = m.MAV_SYS_STATUS_GEOFENCE
        nav = core.navigator
        nav.sync(core.mission)  # a fence uploaded while disarmed counts before the first guidance update
        if not nav.has_fence:
            return present, enabled, health | fence
        present |= fence
        if core.param("FENCE_ENABLE") != 0 and int(core.param("FENCE_ACTION")) != 0:
            enabled |= fence
        if not nav.fence_breach_active:
            health |= fence
        return present, enabled, health

    def _sys_status(self, now_s: float) -> Any:
        present, enabled, health = self.sys_status_bits()
        return m.MAVLink_sys_status_message(
            present, enabled, health, 50, BATTERY_MV, BATTERY_CA, BATTERY_REMAINING_PCT, 0, 0, 0, 0, 0, 0
        )

    def _battery_status(self, now_s: float) -> Any:
        # the autopilot's own battery, as SYS_STATUS says: 12.6 V, 0.3 A, full; consumption not counted
        # (QGroundControl 4 draws its battery widget from this message, not from SYS_STATUS)
        return m.MAVLink_battery_status_message(
            0,
            m.MAV_BATTERY_FUNCTION_ALL,
            m.MAV_BATTERY_TYPE_LIPO,
            32767,
            [BATTERY_MV] + [65535] * 9,
            BATTERY_CA,
            -1,
            -1,
            BATTERY_REMAINING_PCT,
            0,
            m.MAV_BATTERY_CHARGE_STATE_OK,
        )

    def _rudder_pwm(self) -> int:
        core = self.core
        pwm = _PWM_CENTRE - 500.0 * core.physics.rudder_left_deg / core.param("RUDDER_LIMIT")
        return round(min(2000.0, max(1000.0, pwm)))

    def _servo_output_raw(self, now_s: float) -> Any:
        spare = self.core.servo_pwm
        return m.MAVLink_servo_output_raw_message(
            self._time_boot_us(now_s) & 0xFFFFFFFF,
            0,
            self._rudder_pwm(),
            spare.get(2, 0),
            _PWM_CENTRE,
            *([spare.get(ch, 0) for ch in _SPARE_CHANNELS] if spare else _NO_SPARES),
        )

    def _rc_channels(self, now_s: float) -> Any:
        core = self.core
        ch1 = core.manual_pwm if now_s < core.manual_until_s else _PWM_CENTRE
        centre = _PWM_CENTRE
        return m.MAVLink_rc_channels_message(
            self._time_boot_ms(now_s), 4, ch1, centre, centre, centre, *_NO_RC, 255
        )

    def _nav_controller_output(self, now_s: float) -> Any:
        nav = self.core.mode.nav_output()
        bearing = nav.nav_bearing_cw_deg
        sailor = self.pilot.sailor
        if sailor is not None and sailor.sailed_cw_deg is not None and self.core.mode.autopilot:
            bearing = sailor.sailed_cw_deg  # the tack's heading, beside the waypoint's bearing
        return m.MAVLink_nav_controller_output_message(
            0.0,
            0.0,
            round(bearing) % 360,
            round(nav.target_bearing_cw_deg) % 360,
            min(65535, round(nav.wp_dist_m)),
            0.0,
            0.0,
            float(nav.xtrack_error_m),
        )

    def home_position(self, now_s: float) -> mavlink.MAVLink_home_position_message:
        """HOME_POSITION: home, and where it lies on the tangent plane."""
        core = self.core
        n, e = core.plane.to_ne(core.home_lat_deg, core.home_lon_deg)
        return m.MAVLink_home_position_message(
            round(core.home_lat_deg * 1e7),
            round(core.home_lon_deg * 1e7),
            round(core.home_alt_m * 1000.0),
            n,
            e,
            0.0,
            [1.0, 0.0, 0.0, 0.0],
            0.0,
            0.0,
            0.0,
            self._time_boot_us(now_s),
        )

    def _wind(self, now_s: float) -> Any:
        # as ArduPilot's wind vane sends it: the true wind over the ground, the direction it comes from
        wind = self.core.physics.wind  # type: ignore[attr-defined]  # a sailing boat's WindField
        return m.MAVLink_wind_message(angles.wrap_360(wind.direction_from_deg), wind.speed_m_s, 0.0)

    def _wind_cov(self, now_s: float) -> Any:
        # the air's velocity over the ground, north and east (where it blows to); accuracies unknown (0)
        wind = self.core.physics.wind  # type: ignore[attr-defined]
        a = math.radians(wind.direction_from_deg)
        return m.MAVLink_wind_cov_message(self._time_boot_us(now_s), -wind.speed_m_s * math.cos(a),
                                          -wind.speed_m_s * math.sin(a), 0.0, 0.0, 0.0, self.core.home_alt_m,
                                          0.0, 0.0)

    def _system_time(self, now_s: float) -> Any:
        unix_us = self.services.unix_time_us(now_s)
        return m.MAVLink_system_time_message(0 if unix_us is None else unix_us, self._time_boot_ms(now_s))

    def _ekf_status_report(self, now_s: float) -> Any:
        # the model's position is the truth and the simulated GPS always has a fix: the EKF is settled from
        # boot (DroneKit's is_armable and ekf_ok read the PRED_POS_HORIZ_ABS and POS_HORIZ_ABS bits)
        return m.MAVLink_ekf_status_report_message(EKF_FLAGS_GOOD, *EKF_VARIANCES, 0.0)
