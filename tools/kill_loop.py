"""Kill the boat with SIGKILL at random moments while a station changes parameters and uploads missions.

Each round starts the real ``mavsail run --params FILE`` (a subprocess, UDP on loopback), sends PARAM_SETs
and mission uploads one after another, each waiting for its acknowledgement (the PARAM_VALUE echo, the
MISSION_ACK), and kills the boat at a random moment. Then it reads the files: every parameter and the
mission must hold what was last acknowledged, or something sent after it (a change saved whose ACK the
kill swallowed). The next boot must leave no temporary file of an interrupted save behind::

    .venv/bin/python tools/kill_loop.py                 # 200 kills, a few minutes
    .venv/bin/python tools/kill_loop.py --kills 10 --seed 3
    .venv/bin/python tools/kill_loop.py --flood 5000      # PARAM_SET throughput instead (no kills)

Prints one summary line; exits 1 if anything acknowledged was lost or a temporary file stayed.
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import ardupilotmega as mavlink2  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from bench_live import Station  # noqa: E402  (tools/ is on sys.path when a tool runs as a script)

from mavsail.cli import OneLineErrorParser  # noqa: E402
from mavsail.shell.paramfile import load_params_file, load_state_file, mission_state_path  # noqa: E402

PARAMS = ("WP_RADIUS", "LOIT_RADIUS")
HOME_LAT_E7 = 507_800_000
HOME_LON_E7 = -12_700_000


@dataclass
class Ledger:
    """What the station was told was saved (acked) and what it sent after that (maybe saved, not acked)."""

    acked: dict[str, object] = field(default_factory=dict)
    since: dict[str, list[object]] = field(default_factory=dict)

    def sent(self, name: str, value: object) -> None:
        self.since.setdefault(name, []).append(value)

    def ack(self, name: str, value: object) -> None:
        self.acked[name] = value
        self.since[name] = []

    def allowed(self, name: str) -> list[object] | None:
        """The values the file may hold for ``name`` (None: anything, nothing was acknowledged yet)."""
        if name not in self.acked:
            return None
        return [self.acked[name], *self.since.get(name, [])]


def _set_param(station: Station, ledger: Ledger, rng: random.Random) -> None:
    name = rng.choice(PARAMS)
    value = float(rng.randrange(21, 999))
    ledger.sent(name, value)
    station.send(mavlink2.MAVLink_param_set_message(1, 1, name.encode(), value,
                                                    mavlink2.MAV_PARAM_TYPE_REAL32))
    echo = station.recv(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == name
                        and m.param_value == value, 0.5)
    if echo is not None:
        ledger.ack(name, value)


def _upload(station: Station, ledger: Ledger, rng: random.Random, upload_id: int) -> None:
    count = rng.randrange(2, 7)
    signature = (count, HOME_LAT_E7 + upload_id * 100)
    ledger.sent("mission", signature)
    station.send(mavlink2.MAVLink_mission_count_message(1, 1, count, 0))
    for seq in range(count):
        request = station.recv(lambda m, seq=seq: m.get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST")
                               and m.seq == seq, 0.5)
        if request is None:
            return
        lat = HOME_LAT_E7 + (upload_id * 100 if seq == count - 1 else seq * 1000)
        station.send(mavlink2.MAVLink_mission_item_int_message(
            1, 1, seq, 3, 16, 0, 1, 0, 0, 0, 0, lat, HOME_LON_E7 + seq * 1000, 0.0, 0))
    ack = station.recv(lambda m: m.get_type() == "MISSION_ACK", 0.5)
    if ack is not None and ack.type == 0:
        ledger.ack("mission", signature)


def _start_boat(params: Path, station: Station) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    with open(params.with_name("boat.log"), "wb") as log:  # the last boat's, for a failure's message
        return subprocess.Popen([sys.executable, "-m", "mavsail", "run", "--params", str(params),
                                 "--out", f"udpout:127.0.0.1:{station.port}"], cwd=params.parent, env=env,
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log)


def _temporaries(directory: Path, before_unix_s: float) -> list[str]:
    """Temporary files older than ``before_unix_s`` (the boot): an interrupted save's, not the boat's own."""
    found = []
    for p in directory.iterdir():
        try:
            if p.name.endswith(".tmp") and p.stat().st_mtime < before_unix_s:
                found.append(p.name)
        except FileNotFoundError:
            continue  # a save of the running boat finished meanwhile
    return sorted(found)


def _check(params: Path, ledger: Ledger) -> list[str]:
    """What the files lost of what was acknowledged (empty when nothing)."""
    lost = []
    values = load_params_file(params).values
    for name in PARAMS:
        allowed = ledger.allowed(name)
        if allowed is not None and values.get(name) not in allowed:
            lost.append(f"{name} is {values.get(name)}, acknowledged {ledger.acked[name]}")
    allowed = ledger.allowed("mission")
    if allowed is not None:
        state = load_state_file(mission_state_path(params)) or {}
        items = state.get("lists", {}).get("mission", [])
        held = (len(items), items[-1]["x"]) if items else None
        if held not in allowed:
            lost.append(f"mission is {held}, acknowledged {ledger.acked['mission']}")
    return lost


def run(kills: int, seed: int, directory: Path) -> tuple[int, list[str], list[str], int]:
    """``kills`` rounds; returns (acknowledged changes, losses, temporaries left after a boot, kills)."""
    rng = random.Random(seed)
    params = directory / "boat.parm"
    ledger, station = Ledger(), Station()
    losses: list[str] = []
    leftovers: list[str] = []
    acked_total, upload_id = 0, 0
    for _ in range(kills + 1):
        boot_unix_s = time.time()
        boat = _start_boat(params, station)
        try:
            if station.recv(lambda m: m.get_type() == "HEARTBEAT", 20.0) is None:
                log = params.with_name("boat.log").read_text(errors="replace")
                raise RuntimeError(f"the boat did not start (exit {boat.poll()}):\n{log}")
            leftovers += _temporaries(directory, boot_unix_s)  # the boot cleared what the last kill left
            if _ == kills:
                break
            timer = threading.Timer(rng.uniform(0.05, 1.0), boat.kill)
            timer.start()
            while boat.poll() is None:
                before = dict(ledger.acked)
                if rng.random() < 0.2:
                    upload_id += 1
                    _upload(station, ledger, rng, upload_id)
                else:
                    _set_param(station, ledger, rng)
                acked_total += ledger.acked != before
            timer.join()
            losses += _check(params, ledger)
        finally:
            if boat.poll() is None:
                boat.terminate()
            boat.wait(10)
    return acked_total, losses, leftovers, kills


def flood(count: int, directory: Path, window: int = 32) -> tuple[int, float]:
    """PARAM_SETs with up to ``window`` awaiting their echo; returns (echoes, seconds) for ``count`` sent."""
    station = Station()
    boat = _start_boat(directory / "boat.parm", station)
    try:
        if station.recv(lambda m: m.get_type() == "HEARTBEAT", 20.0) is None:
            raise RuntimeError("the boat did not start")
        sent = echoed = 0
        started = time.monotonic()
        while echoed < count:
            while sent < count and sent - echoed < window:
                station.send(mavlink2.MAVLink_param_set_message(1, 1, b"WP_RADIUS", float(21 + sent % 900),
                                                                mavlink2.MAV_PARAM_TYPE_REAL32))
                sent += 1
            echo = station.recv(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "WP_RADIUS", 2.0)
            if echo is None:
                break  # an echo lost to a full socket buffer: stop rather than wait for it
            echoed += 1
        return echoed, time.monotonic() - started
    finally:
        boat.terminate()
        boat.wait(10)


def main(argv: list[str] | None = None) -> int:
    parser = OneLineErrorParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kills", type=int, default=200, help="how many SIGKILLs (default 200)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the kill moments and values")
    parser.add_argument("--flood", type=int, default=0, metavar="N",
                        help="instead: send N PARAM_SETs (32 awaiting their echo) and print the rate")
    args = parser.parse_args(argv)
    if args.kills < 1:
        parser.error(f"--kills must be at least 1, got {args.kills}")
    if args.flood < 0:
        parser.error(f"--flood must be >= 0, got {args.flood}")
    if args.flood:
        with tempfile.TemporaryDirectory(prefix="mavsail-flood-") as tmp:
            echoed, seconds = flood(args.flood, Path(tmp))
        print(f"kill_loop --flood: {echoed} of {args.flood} PARAM_SETs echoed in {seconds:.2f} s "
              f"({echoed / seconds:.0f}/s)")
        return 0 if echoed == args.flood else 1
    with tempfile.TemporaryDirectory(prefix="mavsail-kill-") as tmp:
        started = time.monotonic()
        acked, losses, leftovers, kills = run(args.kills, args.seed, Path(tmp))
    print(f"kill_loop: {kills} kills, {acked} acknowledged changes, {len(losses)} lost, "
          f"{len(leftovers)} temporary files left after a boot ({time.monotonic() - started:.0f} s)")
    for line in losses + leftovers:
        print(f"  {line}")
    return 1 if losses or leftovers else 0


if __name__ == "__main__":
    sys.exit(main())
