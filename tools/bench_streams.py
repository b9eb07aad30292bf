"""Benchmark the boat's stream rates per simulated second at high --speedup, measured from a raw socket.

Runs the real ``mavsail run --speedup N`` as a subprocess sending to a plain UDP socket in this process.
During each window the socket only stores datagrams (a Python parser at 1000x would fall behind and the
kernel would drop what it could not buffer); they are parsed afterwards. For every stream of the default
set the rate per *simulated* second is the count divided by the simulated time the window spans (from the
first to the last ATTITUDE's ``time_boot_ms``), printed as a ratio to the rate asked::

    .venv/bin/python tools/bench_streams.py                 # 100x, 500x, 1000x, 6 s each
    .venv/bin/python tools/bench_streams.py --speedups 500 --window 10

A ratio of 1.00 is the boat a ground station would see at real time; the achieved speedup (simulated
seconds per wall second over the window) shows what a machine too slow for a factor gave up instead.
"""

from __future__ import annotations

import os
import socket
import sys
import time
from collections import Counter

os.environ.setdefault("MAVLINK20", "1")

# the same start, stop and --speedup list as the live benchmark's (tools/ is on sys.path when a tool runs
# as a script)
from bench_live import speedups_arg, start_boat, stop_boat  # noqa: E402
from pymavlink.dialects.v20 import ardupilotmega as mavlink2  # noqa: E402

from mavsail.cli import OneLineErrorParser  # noqa: E402
from mavsail.vehicle.streams import DEFAULT_INTERVALS_S  # noqa: E402

#: the streams printed, by name, with the rate asked per simulated second (the boat's defaults)
ASKED_HZ = {
    mavlink2.mavlink_map[msg_id].msgname: 1.0 / interval_s
    for msg_id, interval_s in DEFAULT_INTERVALS_S.items()
    if interval_s != float("inf")
}


def record(sock: socket.socket, window_s: float) -> tuple[list[bytes], float]:
    """Every datagram arriving within ``window_s`` (after the first), unparsed; and the wall span."""
    sock.settimeout(20.0)
    datagrams = [sock.recv(65535)]
    start = time.monotonic()
    sock.settimeout(0.05)
    while time.monotonic() - start < window_s:
        try:
            datagrams.append(sock.recv(65535))
        except TimeoutError:
            pass
    return datagrams, time.monotonic() - start


def stream_ratios(datagrams: list[bytes]) -> tuple[dict[str, float], float]:
    """Per stream, messages per simulated second / asked, between the first and the last ATTITUDE; and
    the simulated seconds that spans."""
    mav = mavlink2.MAVLink(None)
    mav.robust_parsing = True
    messages = [m for data in datagrams for m in mav.parse_buffer(data) or []]
    attitude_at = [i for i, m in enumerate(messages) if m.get_type() == "ATTITUDE"]
    if len(attitude_at) < 2:
        raise SystemExit("fewer than two ATTITUDE messages arrived: is the boat running?")
    first, last = attitude_at[0], attitude_at[-1]
    sim_s = (messages[last].time_boot_ms - messages[first].time_boot_ms) / 1000.0
    # [first, last) holds one period of ATTITUDE per interval; the other streams counted over the same span
    counts = Counter(m.get_type() for m in messages[first:last])
    return {name: counts[name] / sim_s / hz for name, hz in ASKED_HZ.items()}, sim_s


def bench(speedup: float, window_s: float) -> dict:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 16 << 20)
    sock.bind(("127.0.0.1", 0))
    proc = start_boat(sock.getsockname()[1], speedup)
    try:
        record(sock, 1.0)  # start-up and settling, not measured
        datagrams, wall_s = record(sock, window_s)
    except TimeoutError:
        raise SystemExit(f"the boat sent nothing; its stderr:\n{stop_boat(proc)}") from None
    finally:
        err = stop_boat(proc) if proc.poll() is None else ""
        sock.close()
    ratios, sim_s = stream_ratios(datagrams)
    return {"speedup": speedup, "achieved": sim_s / wall_s, "ratios": ratios, "datagrams": len(datagrams),
            "said": [line for line in err.splitlines() if "sustain" in line]}


def main(argv: list[str] | None = None) -> int:
    parser = OneLineErrorParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--speedups", type=speedups_arg, default="100,500,1000",
                        help="the factors to measure, comma-separated (default 100,500,1000)")
    parser.add_argument("--window", type=float, default=6.0, help="wall seconds measured per factor (6)")
    args = parser.parse_args(argv)
    if not 0.5 <= args.window <= 600:
        parser.error("--window must be between 0.5 and 600 s")
    try:
        results = [bench(s, args.window) for s in args.speedups]
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    names = list(ASKED_HZ)
    print("rate per simulated second / asked, from a raw socket")
    print(f"{'speedup':>8} {'achieved':>9} " + " ".join(f"{n[:10]:>10}" for n in names))
    for r in results:
        print(f"{r['speedup']:>7g}x {r['achieved']:>8.0f}x "
              + " ".join(f"{r['ratios'][n]:>10.2f}" for n in names))
    for r in results:
        for line in r["said"]:
            print(f"{r['speedup']:g}x, the boat said: {line}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
