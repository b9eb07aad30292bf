"""Test a ground station or a mission script against mavsail: a real boat on UDP, or a lockstep pair.

Two ways in, documented in ``docs/testing.md``:

- :class:`UdpBoat` starts ``python -m mavsail run`` as a subprocess sending to a free loopback UDP port and
  stops it on leaving its ``with`` block. The client connects to :attr:`UdpBoat.pymavlink_url`
  (``udpin:127.0.0.1:PORT``) or :attr:`UdpBoat.mavsdk_url` (``udpin://127.0.0.1:PORT``), exactly as it
  would to ArduPilot SITL. After :meth:`UdpBoat.stop`, :meth:`UdpBoat.report` says what the client sent.
- :class:`Lockstep` is the vehicle in-process with a ground station on one link and simulated time advanced
  only by the caller: an hour of sailing takes seconds, and the same seed and inputs write the same
  telemetry log byte for byte.

Both take the same start: ``seed``, ``home``, ``params`` (name to value), ``mission`` (a QGC WPL 110 file
or items) and ``boat`` (a sailing preset's name, as ``mavsail run --boat NAME``; None, the default, is the
paper's boat). A mission is uploaded to a scratch vehicle over the real mission protocol first, so an item the
boat refuses is an error here, before anything starts. ``faults`` names entries of the protocol-failure
catalogue (``docs/faults.md``; ``mavsail run --fault NAME``), checked before anything starts (a
:class:`~mavsail.vehicle.faults.FaultError`, a ValueError, names a bad one).
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import urlencode

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.shell.paramfile import mission_state_path, save_params_file, save_state_file
from mavsail.shell.report import RETRY_WINDOW_WALL_S, Recorder
from mavsail.shell.startup import DEFAULT_HOME, Home
from mavsail.shell.tlog import TlogWriter
from mavsail.vehicle.config import VehicleConfig
from mavsail.vehicle.harness import LockstepGcs, lockstep

__all__ = ["LOCKSTEP_EPOCH_UNIX_S", "BoatStartError", "Lockstep", "UdpBoat", "free_udp_port", "load_mission",
           "mission_state"]

#: the UNIX time simulated time 0 is placed at in a lockstep run's tlog and SYSTEM_TIME (fixed, so that
#: the same run gives the same bytes on any day)
LOCKSTEP_EPOCH_UNIX_S = 1_800_000_000.0
_GLOBAL_FRAMES = {mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                  mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_INT,
                  mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT}

HomeLike = Home | str | Sequence[float]
MissionLike = str | os.PathLike[str] | Sequence[Any]


class BoatStartError(RuntimeError):
    """The boat did not start; the message ends with what it wrote on stderr."""


def free_udp_port() -> int:
    """A loopback UDP port free now (the kernel's pick for port 0), for a client to listen on."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _home(home: HomeLike | None) -> Home:
    if home is None:
        return Home(*DEFAULT_HOME)
    if isinstance(home, Home):
        return home
    if isinstance(home, str):
        from mavsail.shell.run import parse_home

        return parse_home(home)
    values = [float(v) for v in home]
    if len(values) not in (2, 3, 4):
        raise ValueError(f"home must be (lat, lon[, alt, heading]), got {home!r}")
    return Home(*values)


def _item_int(item: Any, seq: int, target_system: int) -> mavlink.MAVLink_mission_item_int_message:
    """A MISSION_ITEM_INT from a MISSION_ITEM_INT or float MISSION_ITEM (of any dialect module)."""
    x, y = item.x, item.y
    if item.get_type() == "MISSION_ITEM" and item.frame in _GLOBAL_FRAMES:
        x, y = int(round(x * 1e7)), int(round(y * 1e7))
    elif item.get_type() == "MISSION_ITEM":
        x, y = int(round(x)), int(round(y))
    return mavlink.MAVLink_mission_item_int_message(
        target_system, 1, seq, item.frame, item.command, 1 if seq == 0 else 0, item.autocontinue,
        item.param1, item.param2, item.param3, item.param4, x, y, item.z,
        getattr(item, "mission_type", mavlink.MAV_MISSION_TYPE_MISSION))


def load_mission(mission: MissionLike, home: Home, target_system: int = 1) -> list[Any]:
    """MISSION_ITEM_INT messages (item 0 is home, as ArduPilot's) from a QGC WPL 110 file, from mission
    item messages (MISSION_ITEM_INT or MISSION_ITEM, item 0 first), or from ``(lat_deg, lon_deg)`` pairs
    (waypoints after a home item at ``home``)."""
    if isinstance(mission, (str, os.PathLike)):
        from pymavlink import mavwp

        loader = mavwp.MAVWPLoader()
        try:
            loader.load(str(mission))
        except Exception as exc:  # mavwp raises bare Exceptions naming the line
            raise ValueError(f"mission {str(mission)!r}: not a QGC WPL 110 file ({exc})") from None
        items: list[Any] = [loader.wp(i) for i in range(loader.count())]
    else:
        items = list(mission)
    out = []
    for seq, item in enumerate(items):
        if hasattr(item, "get_type"):
            out.append(_item_int(item, seq, target_system))
            continue
        try:
            lat_deg, lon_deg = (float(v) for v in item)
        except (TypeError, ValueError):
            raise ValueError(f"mission item {seq}: neither a mission item message nor (lat, lon): "
                             f"{item!r}") from None
        if seq == 0:
            out.append(_waypoint(0, home.lat_deg, home.lon_deg, target_system))
        out.append(_waypoint(len(out), lat_deg, lon_deg, target_system))
    return out


def _waypoint(seq: int, lat_deg: float, lon_deg: float, target_system: int) -> Any:
    return mavlink.MAVLink_mission_item_int_message(
        target_system, 1, seq, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_WAYPOINT,
        1 if seq == 0 else 0, 1, 0, 0, 0, 0, int(round(lat_deg * 1e7)), int(round(lon_deg * 1e7)), 0,
        mavlink.MAV_MISSION_TYPE_MISSION)


def _upload(send: Callable[[Any], list[Any]], sysid: int, items: list[Any]) -> None:
    """Upload ``items`` with ``send`` (a message in, the replies out) over the mission protocol; raise
    ValueError unless the boat accepts them all."""
    count = mavlink.MAVLink_mission_count_message(sysid, 1, len(items), mavlink.MAV_MISSION_TYPE_MISSION)
    replies = send(count)
    for item in items:
        item.target_system = sysid
        replies = send(item)
        acks = [m for m in replies if m.get_type() == "MISSION_ACK"]
        if acks and acks[-1].type != mavlink.MAV_MISSION_ACCEPTED:
            result = mavlink.enums["MAV_MISSION_RESULT"][acks[-1].type].name
            raise ValueError(f"mission item {item.seq} (command {item.command}) refused by the boat: "
                             f"{result}")
    acks = [m for m in replies if m.get_type() == "MISSION_ACK"]
    if not acks or acks[-1].type != mavlink.MAV_MISSION_ACCEPTED:
        raise ValueError(f"mission of {len(items)} items not accepted by the boat")


def _sail(boat: str | None) -> Any:
    """The sailing boat ``boat`` names (a preset of ``mavsail run --boat``), or None for the paper's boat; a
    ValueError names an unknown preset and lists the known ones."""
    if boat is None:
        return None
    from mavsail.shell import sailboats
    from mavsail.vehicle.config import SailConfig

    if not isinstance(boat, str):
        raise ValueError(f"boat must be a sailing preset's name, got {boat!r}")
    return SailConfig(sailboats.load_preset(boat))


def _config(seed: int, home: Home, params: Mapping[str, float] | None, boat: str | None = None,
            **extra: Any) -> VehicleConfig:
    config = VehicleConfig(seed=seed, home_lat_deg=home.lat_deg, home_lon_deg=home.lon_deg,
                           home_alt_m=home.alt_m, home_heading_cw_deg=home.heading_cw_deg % 360.0,
                           initial_params=dict(params or {}), sail=_sail(boat), **extra)
    return config


def _check_params(vehicle: Any) -> None:
    rejected = list(getattr(vehicle, "rejected_params", []))
    if rejected:
        raise ValueError("parameters refused: " + "; ".join(f"{name} ({why})" for name, why in rejected))


def mission_state(config: VehicleConfig, mission: MissionLike) -> dict[str, Any]:
    """The boat's saved mission state (``Vehicle.mission_state()``) after uploading ``mission`` to a scratch
    vehicle built from ``config``; raises ValueError naming the item the boat refused."""
    # no fault may act on this upload: the boat is to start with the mission whole
    vehicle, gcs = lockstep(dataclasses.replace(config, faults=()), 0.0)
    home = Home(config.home_lat_deg, config.home_lon_deg, config.home_alt_m, config.home_heading_cw_deg)
    _upload(gcs.send, vehicle.sysid, load_mission(mission, home, vehicle.sysid))
    return dict(gcs.vehicle.mission_state())


def _faults(faults: Iterable[str]) -> tuple[Any, ...]:
    """The protocol faults, checked (``FaultError`` names a bad one)."""
    from mavsail.vehicle.faults import parse_faults

    if isinstance(faults, str):
        raise ValueError(f"faults must be a list of fault texts, got the text {faults!r}")
    return parse_faults(faults, source="faults")


class _GcsWire:
    """The file a ``pymavlink`` ``MAVLink`` codec writes to: each packet goes to the lockstep vehicle."""

    def __init__(self, owner: Lockstep) -> None:
        self._owner = owner

    def write(self, data: bytes) -> None:
        self._owner.send_bytes(bytes(data))


class Lockstep:
    """The vehicle and a ground station on link 0, in one process, on a clock only the caller moves.

    Built from ``config`` (a :class:`~mavsail.vehicle.config.VehicleConfig`) or from ``seed``, ``home``
    (``(lat, lon[, alt, heading])`` or ``"LAT,LON[,ALT,HEADING]"``), ``params`` and ``mission``, with the
    vehicle's clock on :data:`LOCKSTEP_EPOCH_UNIX_S`. ``tlog``: a new file to log every packet of both
    directions to (stamps on ``epoch_unix_s``), closed by :meth:`close` or the ``with`` block.

    Send with :meth:`send` (a message), :attr:`mav` (``lock.mav.param_set_send(...)``, as on a pymavlink
    connection) or :meth:`send_bytes`; advance time with :meth:`run_until`, :meth:`run_for` or
    :meth:`wait_for`. Every message received is in :attr:`received` as ``(time_s, message)``.
    """

    def __init__(self, config: VehicleConfig | None = None, *, seed: int = 0, home: HomeLike | None = None,
                 params: Mapping[str, float] | None = None, mission: MissionLike | None = None,
                 tlog: str | os.PathLike[str] | None = None, epoch_unix_s: float = LOCKSTEP_EPOCH_UNIX_S,
                 faults: Iterable[str] = (), boat: str | None = None) -> None:
        chosen = _faults(faults)
        if config is None:
            config = _config(seed, _home(home), params, boat, unix_time_at_boot_s=epoch_unix_s)
        elif home is not None or params is not None or boat is not None:
            raise ValueError("give either config or home/params/boat, not both")
        if mission is not None:
            config = dataclasses.replace(config, initial_mission=mission_state(config, mission))
        if chosen:  # after the mission's upload, which the faults would otherwise act on
            config = dataclasses.replace(config, faults=(*config.faults, *chosen))
        self.config = config
        from mavsail.vehicle.vehicle import Vehicle

        vehicle = Vehicle(config, 0.0)
        _check_params(vehicle)  # before the tlog is created: a refused start leaves no file
        if tlog is not None and Path(tlog).exists():
            raise FileExistsError(f"tlog {str(tlog)!r} exists; a lockstep log is written to a new file")
        self._tlog: TlogWriter | None = TlogWriter(tlog, epoch_unix_s) if tlog is not None else None
        # a retry is a repeat within the window of the client's clock, as the boat's link timers count it
        self.recorder = Recorder({0: "lockstep link 0"},
                                 retry_window_s=RETRY_WINDOW_WALL_S * config.link_time_scale)
        self._malformed = 0
        self.gcs = LockstepGcs(vehicle, 0.0)
        self.gcs.run_until(0.0, self._on_message)  # the boot's first messages, logged
        self.mav = mavlink.MAVLink(_GcsWire(self), srcSystem=255, srcComponent=190)
        self.mav.robust_parsing = True

    # --- what the caller sees
    @property
    def vehicle(self) -> Any:
        """The vehicle now (a reboot replaces it)."""
        return self.gcs.vehicle

    @property
    def now_s(self) -> float:
        """Simulated time, seconds since boot."""
        return self.gcs.now_s

    @property
    def received(self) -> list[tuple[float, Any]]:
        """Every message the ground station received, as ``(time_s, message)``, in order."""
        return self.gcs.received

    def last(self, msg_type: str) -> Any:
        """The latest message of ``msg_type`` received so far, or None."""
        return self.gcs.last(msg_type)

    # --- sending
    def _on_message(self, now_s: float, msg: Any) -> None:
        if self._tlog is not None:
            self._tlog.write(bytes(msg.get_msgbuf()), now_s)
        self.recorder.sent(0, msg, now_s)

    def _sent(self, msg: Any, replies: list[Any]) -> list[Any]:
        now_s = self.gcs.now_s
        if self._tlog is not None:
            self._tlog.write(bytes(msg.get_msgbuf()), now_s)
        self.recorder.received(0, msg, now_s)
        for reply in replies:
            self._on_message(now_s, reply)
        return replies

    def send(self, msg: Any) -> list[Any]:
        """Send one message now (packed and parsed as over a socket); return the vehicle's replies."""
        return self._sent(msg, self.gcs.send(msg))

    def send_bytes(self, data: bytes) -> list[Any]:
        """Feed raw bytes as one datagram; return the replies. Bytes that do not decode count as malformed."""
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        decoded = parser.parse_buffer(data) or []
        good = [m for m in decoded if not isinstance(m, (mavlink.MAVLink_bad_data, mavlink.MAVLink_unknown))]
        if len(good) != len(decoded) or parser.buf_len() > 0:
            self._malformed += 1
        replies: list[Any] = []
        for msg in good:
            replies.extend(self.send(msg))
        return replies

    def command(self, command: int, *params: float) -> Any:
        """Send COMMAND_LONG with up to seven parameters; return its COMMAND_ACK (None if none came)."""
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        replies = self.send(mavlink.MAVLink_command_long_message(self.vehicle.sysid, 1, command, 0, *p))
        acks = [m for m in replies if m.get_type() == "COMMAND_ACK" and m.command == command]
        return acks[-1] if acks else None

    def upload_mission(self, mission: MissionLike) -> None:
        """Upload a mission (a QGC WPL 110 file or items, see :func:`load_mission`) over the protocol now."""
        home = Home(self.config.home_lat_deg, self.config.home_lon_deg, self.config.home_alt_m)
        _upload(self.send, self.vehicle.sysid, load_mission(mission, home, self.vehicle.sysid))

    # --- time
    def run_until(self, t_s: float, on_message: Callable[[float, Any], None] | None = None) -> list[Any]:
        """Advance simulated time to ``t_s``; return what arrived (``on_message(time_s, msg)`` for each)."""
        if on_message is None:
            return self.gcs.run_until(t_s, self._on_message)

        def both(now_s: float, msg: Any) -> None:
            self._on_message(now_s, msg)
            on_message(now_s, msg)

        return self.gcs.run_until(t_s, both)

    def run_for(self, duration_s: float, on_message: Callable[[float, Any], None] | None = None) -> list[Any]:
        """Advance simulated time by ``duration_s``; return what arrived."""
        return self.run_until(self.gcs.now_s + duration_s, on_message)

    def wait_for(self, msg_type: str, condition: Callable[[Any], bool] | None = None,
                 timeout_s: float = 60.0, step_s: float = 0.1) -> Any:
        """Advance time in ``step_s`` steps until a ``msg_type`` message (meeting ``condition``) arrives and
        return it; None if ``timeout_s`` of simulated time pass first."""
        end_s = self.gcs.now_s + timeout_s
        while self.gcs.now_s < end_s:
            for msg in self.run_until(min(end_s, self.gcs.now_s + step_s)):
                if msg.get_type() == msg_type and (condition is None or condition(msg)):
                    return msg
        return None

    # --- the end
    def report(self) -> dict[str, Any]:
        """What the ground station sent, in the format of ``mavsail run --report`` (one link, number 0)."""
        malformed = {"datagrams": self._malformed, "unknown_ids": 0, "bad_signatures": 0}
        return self.recorder.report({0: malformed})

    def close(self) -> None:
        """Close the tlog (flushed and fsynced)."""
        if self._tlog is not None:
            self._tlog.close()
            self._tlog = None

    def __enter__(self) -> Lockstep:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class UdpBoat:
    """``mavsail run`` in a subprocess, sending to a free loopback UDP port where the client listens.

    Use it as a context manager (``with UdpBoat(speedup=10) as boat:``): the boat is started on entry
    and stopped with SIGTERM on exit; a boat that failed or exited non-zero raises :class:`BoatStartError`
    with its stderr. ``home``, ``params`` and ``mission`` are checked before the start (ValueError);
    ``link_faults`` become the query of the ``--out`` URL (``{"loss": 20}`` or ``"loss=20"`` gives
    ``...?loss=20``); ``faults`` become ``--fault NAME`` flags;
    ``extra_args`` are passed on.
    ``tlog``: where to write the telemetry log (default: none). The report (:meth:`report`) and the
    parameters file live in a temporary directory removed on exit unless ``workdir`` is given.
    """

    def __init__(self, *, speedup: float = 1.0, seed: int = 0, home: HomeLike | None = None,
                 params: Mapping[str, float] | None = None, mission: MissionLike | None = None,
                 tlog: str | os.PathLike[str] | None = None, port: int | None = None,
                 link_faults: Mapping[str, Any] | str | None = None, faults: Iterable[str] = (),
                 extra_args: Sequence[str] = (), workdir: str | os.PathLike[str] | None = None,
                 start_timeout_s: float = 30.0, boat: str | None = None) -> None:
        self.speedup = float(speedup)
        self.seed = int(seed)
        self.home = _home(home)
        self.params = dict(params or {})
        self.port = free_udp_port() if port is None else int(port)
        self.tlog = Path(tlog) if tlog is not None else None
        _faults(faults)
        self.faults = list(faults)
        if isinstance(link_faults, str):
            self._query = f"?{link_faults.lstrip('?')}" if link_faults.strip("?") else ""
        else:
            self._query = f"?{urlencode(dict(link_faults))}" if link_faults else ""
        self._extra = list(extra_args)
        self._mission_state: dict[str, Any] | None = None
        self._start_timeout_s = start_timeout_s
        self.boat = boat
        config = _config(self.seed, self.home, self.params, boat)
        from mavsail.vehicle.vehicle import Vehicle

        _check_params(Vehicle(config, 0.0))
        if mission is not None:
            self._mission_state = mission_state(config, mission)
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self.workdir = Path(workdir) if workdir is not None else None
        self.proc: subprocess.Popen[str] | None = None
        self.lines: list[str] = []
        self._reader: threading.Thread | None = None
        self._serving = threading.Event()
        self.returncode: int | None = None
        self._report: dict[str, Any] | None = None

    @property
    def pymavlink_url(self) -> str:
        """Where a pymavlink client listens: ``mavutil.mavlink_connection(boat.pymavlink_url)``."""
        return f"udpin:127.0.0.1:{self.port}"

    @property
    def mavsdk_url(self) -> str:
        """Where a MAVSDK client listens: ``Mavsdk.add_any_connection(boat.mavsdk_url)``."""
        return f"udpin://127.0.0.1:{self.port}"

    @property
    def out_url(self) -> str:
        """The boat's ``--out`` URL, with the link faults' query."""
        return f"udpout:127.0.0.1:{self.port}{self._query}"

    @property
    def stderr(self) -> str:
        """What the boat has logged so far."""
        return "\n".join(self.lines)

    @property
    def report_path(self) -> Path:
        assert self.workdir is not None, "the boat has not been started"
        return self.workdir / "report.json"

    def _argv(self) -> list[str]:
        assert self.workdir is not None
        home = self.home
        argv = [sys.executable, "-m", "mavsail", "run", "--out", self.out_url,
                "--speedup", repr(self.speedup), "--seed", str(self.seed),
                "--home", f"{home.lat_deg!r},{home.lon_deg!r},{home.alt_m!r},{home.heading_cw_deg!r}",
                "--report", str(self.report_path)]
        if self.params or self._mission_state is not None:
            params_path = self.workdir / "boat.params"
            save_params_file(params_path, self.params)
            if self._mission_state is not None:
                save_state_file(mission_state_path(params_path), self._mission_state)
            argv += ["--params", str(params_path)]
        if self.tlog is not None:
            argv += ["--tlog", str(self.tlog)]
        if self.boat is not None:
            argv += ["--boat", self.boat]
        for fault in self.faults:
            argv += ["--fault", fault]
        return argv + self._extra

    def start(self) -> UdpBoat:
        """Start the boat and wait until it serves; raise :class:`BoatStartError` (with stderr) if not."""
        if self.proc is not None:
            raise RuntimeError("the boat is already started")
        if self.workdir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="mavsail-boat-")
            self.workdir = Path(self._tmp.name)
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen(self._argv(), cwd=self.workdir, env=env, stdin=subprocess.DEVNULL,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        deadline = time.monotonic() + self._start_timeout_s
        while not self._serving.wait(0.05):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self._kill()
                self._cleanup()
                code = self.proc.returncode
                why = f"exited with code {code}" if code else f"did not start in {self._start_timeout_s:g} s"
                raise BoatStartError(f"mavsail run {why}; its stderr:\n{self.stderr}")
        return self

    def _read(self) -> None:
        assert self.proc is not None and self.proc.stderr is not None
        for line in self.proc.stderr:
            self.lines.append(line.rstrip("\n"))
            if "boat sysid" in line:  # the start line: the links are open and the loop is about to run
                self._serving.set()

    def _kill(self) -> None:
        assert self.proc is not None
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(10)
        if self._reader is not None:
            self._reader.join(5)

    def stop(self, timeout_s: float = 15.0) -> int:
        """Stop the boat with SIGTERM (its files and report are written) and return its exit code."""
        if self.proc is None:
            raise RuntimeError("the boat was never started")
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self._kill()
                raise BoatStartError(f"mavsail run ignored SIGTERM; its stderr:\n{self.stderr}") from None
        if self._reader is not None:
            self._reader.join(5)
        if self.returncode is None and self.workdir is not None:
            try:
                self._report = json.loads(self.report_path.read_text())
            except (OSError, ValueError):
                self._report = None
        self.returncode = self.proc.returncode
        return self.returncode

    def report(self) -> dict[str, Any]:
        """The boat's ``--report`` once it has stopped: what the client sent (see ``docs/testing.md``)."""
        if self.returncode is None:
            raise RuntimeError("the report is written when the boat stops: call stop() first")
        if self._report is None:
            raise BoatStartError(f"the boat wrote no report; its stderr:\n{self.stderr}")
        return self._report

    def close(self) -> int:
        """Stop the boat (if it runs) and remove its temporary directory; return its exit code."""
        try:
            return self.stop()
        finally:
            self._cleanup()

    def _cleanup(self) -> None:
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> UdpBoat:
        return self.start()

    def __exit__(self, exc_type: object, *exc: object) -> None:
        code = self.close()
        if code != 0 and exc_type is None:
            raise BoatStartError(f"mavsail run exited with code {code}; its stderr:\n{self.stderr}")
