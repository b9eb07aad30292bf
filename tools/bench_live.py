"""Benchmark the live boat: real-time CPU and drift, the highest sustained --speedup, command->ACK latency.

Runs the real ``mavsail run`` as a subprocess sending to a pymavlink ground station in this process (real
UDP on loopback, free ports) and prints ratios measured in this one run::

    .venv/bin/python tools/bench_live.py            # about 70 s
    .venv/bin/python tools/bench_live.py --quick    # about 30 s, shorter windows

1. Real time, default streams: CPU of the boat process as % of one core (from /proc, after a warm-up),
   and the drift of simulated time (ATTITUDE.time_boot_ms) against this process's monotonic clock.
2. Speedup ladder: each factor runs for a few seconds; "sustained" means the ground station saw simulated
   time advance at >= 95% of the factor. Reports the highest sustained factor.
3. Command -> COMMAND_ACK on loopback at real time: DO_SET_MODE sent 200 times at 20 Hz, p50/p99 latency.
4. The sailing boat (``--boat albin-vega``) at real time: its CPU beside the paper boat's of step 1 (target
   at most 1% of a core), and the sailing model's step in microseconds beside the paper stepper's
   (``tools/bench_sailing.py``'s ``bench_step``, in this process).
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import ardupilotmega as mavlink2  # noqa: E402

from mavsail.cli import OneLineErrorParser  # noqa: E402

CLK_TCK = os.sysconf("SC_CLK_TCK")
PHYSICS_DT_S = 0.005


class Station:
    """A pymavlink ground station: a UDP socket on a free port, the generated codec parsing everything."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        self.mav.robust_parsing = True
        self.peer: tuple[str, int] | None = None
        self.messages = 0

    def read(self, timeout_s: float) -> list:
        """Parse whatever arrives within ``timeout_s``; returns (arrival monotonic, message) pairs."""
        self.sock.settimeout(timeout_s)
        out = []
        try:
            data, self.peer = self.sock.recvfrom(65535)
        except TimeoutError:
            return out
        now = time.monotonic()
        self.sock.settimeout(0)
        while True:
            for msg in self.mav.parse_buffer(data) or []:
                out.append((now, msg))
            try:
                data, self.peer = self.sock.recvfrom(65535)
            except (BlockingIOError, TimeoutError):
                break
            now = time.monotonic()
        self.messages += len(out)
        return out

    def recv(self, accept: Callable[[Any], bool], timeout_s: float):
        """The first message within ``timeout_s`` that ``accept`` takes, or None; one datagram at a time,
        so what arrived after it stays in the socket for the next call."""
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            self.sock.settimeout(left)
            try:
                data, self.peer = self.sock.recvfrom(65535)
            except OSError:  # the timeout too
                return None
            for msg in self.mav.parse_buffer(data) or []:
                if msg.get_type() != "BAD_DATA" and accept(msg):
                    return msg
        return None

    def send(self, msg) -> None:
        assert self.peer is not None
        self.sock.sendto(msg.pack(self.mav), self.peer)
        self.mav.seq = (self.mav.seq + 1) % 256

    def close(self) -> None:
        self.sock.close()


def start_boat(port: int, speedup: float, extra: tuple[str, ...] = ()) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "mavsail", "run", "--out", f"udpout:127.0.0.1:{port}",
                             "--speedup", str(speedup), "--log-level", "WARNING", *extra],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)


def stop_boat(proc: subprocess.Popen) -> str:
    """SIGTERM (unless it has already exited), then its stderr; killed if it ignores the signal."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        _, err = proc.communicate(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    return err


def cpu_s(pid: int) -> float:
    """CPU seconds of a process, all its threads: nanoseconds from /proc/PID/task/*/schedstat where the
    kernel has it (utime + stime in /proc/PID/stat count 10 ms ticks: 0.125 % of a core over an 8 s
    window, coarser than the differences measured here)."""
    try:
        total_ns = 0
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/schedstat") as f:
                total_ns += int(f.read().split()[0])
        return total_ns / 1e9
    except (OSError, ValueError, IndexError):
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / CLK_TCK


class BoatSilent(RuntimeError):
    """The boat sent no ATTITUDE in time (it died, or the machine is far too busy)."""


def wait_attitude(station: Station, timeout_s: float = 20.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for t, msg in station.read(0.5):
            if msg.get_type() == "ATTITUDE":
                return t, msg
    raise BoatSilent("the boat sent no ATTITUDE")


def _explain(proc: subprocess.Popen) -> str:
    err = stop_boat(proc)
    return f"the boat sent no ATTITUDE (exit code {proc.returncode}); its stderr:\n{err}"


def bench_real_time(window_s: float, extra: tuple[str, ...] = ()) -> dict:
    station = Station()
    proc = start_boat(station.port, 1.0, extra)
    try:
        wait_attitude(station)
        warm_end = time.monotonic() + 2.0
        while time.monotonic() < warm_end:
            station.read(0.1)
        t0_wall, first = wait_attitude(station)
        c0 = cpu_s(proc.pid)
        end = t0_wall + window_s
        last_t, last = t0_wall, first
        while time.monotonic() < end:
            for t, msg in station.read(0.1):
                if msg.get_type() == "ATTITUDE":
                    last_t, last = t, msg
        c1 = cpu_s(proc.pid)
        wall_s = last_t - t0_wall
        sim_s = (last.time_boot_ms - first.time_boot_ms) / 1000.0
        return {"cpu_pct": 100.0 * (c1 - c0) / (time.monotonic() - t0_wall),
                "drift_pct": 100.0 * (sim_s - wall_s) / wall_s, "window_s": wall_s,
                "msgs_per_s": station.messages / (time.monotonic() - t0_wall + 2.0)}
    except BoatSilent:
        raise SystemExit(_explain(proc)) from None
    finally:
        if proc.poll() is None:
            stop_boat(proc)
        station.close()


def bench_speedup(factor: float, window_s: float) -> dict:
    station = Station()
    proc = start_boat(station.port, factor)
    try:
        wait_attitude(station)
        settle_end = time.monotonic() + 1.0
        while time.monotonic() < settle_end:
            station.read(0.05)
        t0, first = wait_attitude(station)
        c0 = cpu_s(proc.pid)
        n0 = station.messages
        last_t, last = t0, first
        while time.monotonic() < t0 + window_s:
            for t, msg in station.read(0.05):
                if msg.get_type() == "ATTITUDE":
                    last_t, last = t, msg
        wall_s = last_t - t0
        achieved = (last.time_boot_ms - first.time_boot_ms) / 1000.0 / wall_s
        return {"requested": factor, "achieved": achieved, "cpu_pct": 100 * (cpu_s(proc.pid) - c0) / wall_s,
                "gcs_msgs_per_s": (station.messages - n0) / wall_s}
    except BoatSilent:
        raise SystemExit(_explain(proc)) from None
    finally:
        if proc.poll() is None:
            stop_boat(proc)
        station.close()


def bench_ack_latency(count: int) -> dict:
    station = Station()
    proc = start_boat(station.port, 1.0)
    latencies_ms = []
    try:
        wait_attitude(station)
        for _ in range(count):
            cmd = mavlink2.MAVLink_command_long_message(1, 1, mavlink2.MAV_CMD_DO_SET_MODE, 0,
                                                        mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4,
                                                        0, 0, 0, 0, 0)
            t_send = time.perf_counter()
            station.send(cmd)
            got = False
            deadline = time.monotonic() + 1.0
            while not got and time.monotonic() < deadline:
                station.sock.settimeout(max(0.0, deadline - time.monotonic()))
                try:
                    data = station.sock.recv(65535)
                except TimeoutError:
                    break
                t_recv = time.perf_counter()
                for msg in station.mav.parse_buffer(data) or []:
                    if msg.get_type() == "COMMAND_ACK" and msg.command == mavlink2.MAV_CMD_DO_SET_MODE:
                        latencies_ms.append(1000.0 * (t_recv - t_send))
                        got = True
            time.sleep(0.05)
    except BoatSilent:
        raise SystemExit(_explain(proc)) from None
    finally:
        if proc.poll() is None:
            stop_boat(proc)
        station.close()
    latencies_ms.sort()
    q = statistics.quantiles(latencies_ms, n=100) if len(latencies_ms) >= 2 else [float("nan")] * 99
    return {"acked": len(latencies_ms), "sent": count, "p50_ms": q[49], "p99_ms": q[98],
            "max_ms": max(latencies_ms, default=float("nan"))}


def speedups_arg(text: str) -> list[float]:
    """An argparse type: --speedup factors separated by commas, each > 0 and finite."""
    try:
        factors = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be speedups separated by commas, e.g. 50,100,200; "
                                         f"got {text!r}") from None
    if not all(0.0 < f < float("inf") for f in factors):
        raise argparse.ArgumentTypeError(f"every speedup must be > 0 and finite, got {text!r}")
    return factors


def main(argv: list[str] | None = None) -> int:
    parser = OneLineErrorParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter windows (about 30 s in all)")
    parser.add_argument("--ladder", type=speedups_arg, default="50,100,200,400,800,1600",
                        help="speedups to try, comma-separated")
    args = parser.parse_args(argv)
    window_s = 8.0 if args.quick else 20.0
    step_s = 3.0 if args.quick else 4.0

    rt = bench_real_time(window_s)
    print(f"real time, default streams ({rt['window_s']:.0f} s window, "
          f"{rt['msgs_per_s']:.0f} msg/s to the GCS):")
    print(f"  CPU of the boat process: {rt['cpu_pct']:.2f}% of one core   (target <= 3%)")
    print(f"  simulated vs wall clock drift: {rt['drift_pct']:+.3f}%   (target within 0.5%)")

    print("speedup ladder (streams to a listening pymavlink GCS):")
    best = 0.0
    for factor in args.ladder:
        r = bench_speedup(factor, step_s)
        ok = r["achieved"] >= 0.95 * factor
        best = factor if ok else best
        print(f"  --speedup {factor:6g}: achieved {r['achieved']:8.1f}x  boat CPU {r['cpu_pct']:5.1f}%  "
              f"GCS parsed {r['gcs_msgs_per_s']:7.0f} msg/s  {'sustained' if ok else 'NOT sustained'}")
        if not ok:
            break
    print(f"  highest sustained speedup: {best:g}x   (target >= 200x)")

    lat = bench_ack_latency(100 if args.quick else 200)
    print(f"command -> COMMAND_ACK on loopback ({lat['acked']}/{lat['sent']} acked): "
          f"p50 {lat['p50_ms']:.3f} ms, p99 {lat['p99_ms']:.3f} ms, max {lat['max_ms']:.3f} ms   "
          f"(target p99 <= one physics period, {PHYSICS_DT_S * 1000:.0f} ms)")

    sail = bench_real_time(window_s, ("--boat", "albin-vega"))
    print(f"sailing boat (--boat albin-vega) at real time ({sail['window_s']:.0f} s window):")
    print(f"  CPU of the boat process: {sail['cpu_pct']:.2f}% of one core   (target <= 1%), "
          f"{sail['cpu_pct'] / rt['cpu_pct']:.2f}x the paper boat's {rt['cpu_pct']:.2f}% in this run")
    extra_pct = sail["cpu_pct"] - rt["cpu_pct"]
    print(f"  the sailing boat's extra cost: {extra_pct:+.2f}% of a core")
    print(f"  simulated vs wall clock drift: {sail['drift_pct']:+.3f}%")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_sailing import ROOT, bench_step, load_boat_text  # the same measurement, not a copy

    preset_path = ROOT / "mavsail" / "boats" / "albin-vega.toml"
    step = bench_step(load_boat_text(preset_path.read_text(encoding="utf-8"), str(preset_path)), 20_000, 5)
    print(f"  model step: sailing {step['sailing_step_us']:.1f} us, paper {step['paper_step_us']:.1f} us "
          f"({step['ratio']:.1f}x; 200 Hz of sailing steps = {step['sailing_core_percent_at_200hz']:.2f}% "
          "of a core)")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("bench_live.py: interrupted", file=sys.stderr)
        sys.exit(130)
