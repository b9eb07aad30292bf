"""Benchmark: one hour of simulated sailing in lockstep with the default telemetry streams, timed.

What a user's CI pays for a one-hour mission test: :class:`mavsail.testing.Lockstep` (the vehicle, a ground
station on link 0, every message packed into MAVLink 2 bytes and decoded from them, CRC checked, as over a
socket), the boat armed in GUIDED holding a heading, simulated time advanced by the script alone. Every
message is packed by :class:`~mavsail.vehicle.packet.PacketEncoder` (the bytes and message state
pymavlink's ``msg.pack`` gives, tested byte for byte against it over every message type of the dialect) and
decoded as it arrives by :class:`~mavsail.vehicle.packet.PacketDecoder` (the message object pymavlink's
parser gives, tested attribute for attribute); nothing is decoded lazily. Prints the wall and CPU time and
their ratios to the 5 s target (below 1 meets it), and the time per message of the lockstep's packer and
decoder next to pymavlink's pack and byte parser, measured in the same run: on a shared, loaded machine
the CPU figure and those floors tell a slow machine from a slow run::

    python tools/bench_lockstep.py [--sim-s 3600] [--tlog FILE] [--repeats 1] [--boat albin-vega] [--auto]

``--boat NAME`` runs the sailing preset instead of the paper's boat (its physics steps at 20 ms, not 5 ms,
and it streams WIND too). ``--auto`` sails a mission in AUTO instead of holding a heading: a 200 m square
(``sim/missions/square.waypoints``) and a DO_JUMP back to its first corner for ever, so the navigator, the
legs and the waypoint events run all hour.

Profile it with ``python -m cProfile -s cumtime tools/bench_lockstep.py``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.model.stepper import COMPILED_CORE
from mavsail.testing import Lockstep
from mavsail.vehicle.packet import PacketDecoder, PacketEncoder

TARGET_WALL_S = 5.0
ROVER_GUIDED = 15
ROVER_AUTO = 10
SQUARE = Path(__file__).resolve().parents[1] / "sim" / "missions" / "square.waypoints"


def _square_for_ever(folder: Path) -> Path:
    """The square's file with a DO_JUMP to its first corner (repeat -1: for ever) after its last."""
    lines = SQUARE.read_text().splitlines()
    jump = f"{len(lines) - 1}\t0\t0\t{mavlink.MAV_CMD_DO_JUMP}\t1\t-1\t0\t0\t0\t0\t0\t1"
    path = folder / "square-for-ever.waypoints"
    path.write_text("\n".join([*lines, jump]) + "\n")
    return path


def run_once(sim_s: float, tlog: Path | None, boat: str | None = None,
             auto: bool = False) -> tuple[float, float, int]:
    """Wall and CPU seconds for ``sim_s`` of sailing, and the number of messages the ground station received
    (CPU time tells a run slowed by other jobs on a shared machine from a slow run)."""
    if tlog is not None and tlog.exists():
        tlog.unlink()
    start = time.perf_counter()
    start_cpu = time.process_time()
    with tempfile.TemporaryDirectory() as folder:
        mission = _square_for_ever(Path(folder)) if auto else None
        lock = Lockstep(seed=0, tlog=tlog, boat=boat, mission=mission)  # the mission is read here
    with lock:
        mode = ROVER_AUTO if auto else ROVER_GUIDED
        lock.command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)
        lock.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        if not auto:
            lock.command(mavlink.MAV_CMD_CONDITION_YAW, 135, 0, 0, 0)
        count = 0
        while lock.now_s < sim_s:  # a minute at a time, as a test waiting on its mission would
            count += len(lock.run_until(min(sim_s, lock.now_s + 60.0)))
            lock.received.clear()  # a long test keeps what it needs, not an hour of messages
    return time.perf_counter() - start, time.process_time() - start_cpu, count


def per_message_us(n: int = 20000) -> dict[str, float]:
    """CPU microseconds, here and now, to pack one ATTITUDE with pymavlink and with the lockstep's
    :class:`~mavsail.vehicle.packet.PacketEncoder`, and to decode its bytes with pymavlink's byte parser and
    with the lockstep's :class:`~mavsail.vehicle.packet.PacketDecoder`: the round trip's floor per message
    (the hour carries about 141,000)."""
    tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    msg = mavlink.MAVLink_attitude_message(1000, 0.0, 0.0, 1.0, 0.0, 0.0, 0.1)
    data = msg.pack(tx)
    rx = mavlink.MAVLink(None)
    encode = PacketEncoder(tx).encode
    decode = PacketDecoder(mavlink.MAVLink(None)).decode
    work = {"pymavlink pack": lambda: msg.pack(tx), "lockstep pack": lambda: encode(msg),
            "pymavlink parse": lambda: rx.parse_char(data), "lockstep decode": lambda: decode(data)}
    out = {}
    for name, step in work.items():
        start_cpu = time.process_time()
        for _ in range(n):
            step()
        out[name] = (time.process_time() - start_cpu) / n * 1e6
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-s", type=float, default=3600.0, help="simulated seconds (default 3600)")
    parser.add_argument("--tlog", type=Path, default=None, help="also write a tlog of both directions")
    parser.add_argument("--repeats", type=int, default=1, help="runs; the fastest is reported")
    parser.add_argument("--boat", default=None, metavar="NAME",
                        help="a sailing preset (as mavsail run --boat) instead of the paper's boat")
    parser.add_argument("--auto", action="store_true",
                        help="sail a looping square mission in AUTO instead of holding a heading in GUIDED")
    args = parser.parse_args(argv)
    runs = [run_once(args.sim_s, args.tlog, args.boat, args.auto) for _ in range(args.repeats)]
    best_s, cpu_s, count = min(runs)
    per_hour = 3600.0 / args.sim_s
    task = "AUTO, a looping square" if args.auto else "GUIDED, a heading"
    core = "compiled" if COMPILED_CORE else "pure-Python"
    what = f"{args.boat or 'the paper boat'}, {task}, {core} stepper core"
    print(f"lockstep, {what}: {args.sim_s:g} s simulated in {best_s:.2f} s wall, "
          f"{cpu_s:.2f} s CPU "
          f"({args.sim_s / best_s:.0f}x real time), "
          f"{count} messages received{' and logged' if args.tlog else ''}")
    for label, seconds in (("wall", best_s), ("CPU", cpu_s)):
        ratio = seconds * per_hour / TARGET_WALL_S
        print(f"one hour would take {seconds * per_hour:.2f} s {label}: {ratio:.2f} x the "
              f"{TARGET_WALL_S:g} s "
              f"target ({'met' if ratio <= 1.0 else 'NOT met'})")
    floors = per_message_us()
    print("on this machine now, CPU per message: "
          + ", ".join(f"{name} {us:.1f} us" for name, us in floors.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
