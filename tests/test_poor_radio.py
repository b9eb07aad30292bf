"""`mavsail run --loss/--latency/--jitter`: a poor radio on every link, for testing ground stations' retries.

Real clients over real loopback UDP: a pymavlink station measures the delay; MAVProxy, whose parameter and
mission protocols retry, still downloads every parameter and uploads and lists a route through 20% loss.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest
from conftest import run_cli
from pymavlink import mavutil
from test_mavproxy import MavProxy, _free_udp_port

pytestmark = pytest.mark.udp

MISSIONS = Path(__file__).resolve().parents[1] / "sim" / "missions"


def test_latency_delays_every_datagram_each_way(gcs, mavsail_run):
    boat = mavsail_run("--out", gcs.out_url, "--latency", "150")
    boat.wait_for_line("latency 150 ms")
    gcs.wait_heartbeat()
    round_trips = []
    for _ in range(5):
        t0 = time.monotonic()
        mav = mavutil.mavlink
        ack = gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION)
        assert ack is not None
        round_trips.append(time.monotonic() - t0)
    assert 0.29 <= min(round_trips) and max(round_trips) < 0.8, round_trips  # 150 ms each way
    assert boat.stop() == 0


@pytest.mark.parametrize("flags", [
    ["--loss", "101"], ["--loss", "x"], ["--latency", "-5"], ["--jitter", "nan"],
])
def test_bad_radio_flags_exit_2_with_one_line(flags):
    result = run_cli(*flags)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and flags[0] in result.stderr, result.stderr


def retype_until(mavproxy: MavProxy, line: str, pattern: str, wait_s: float, tries: int = 6) -> None:
    """Type ``line`` until MAVProxy prints ``pattern`` (searched in what it prints after each try)."""
    for _ in range(tries):
        start = len(mavproxy.lines)
        mavproxy.type(line)
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            if any(re.search(pattern, text) for _, text in mavproxy.lines[start:]):
                return
            time.sleep(0.05)
    raise AssertionError(f"{line!r}: MAVProxy never printed {pattern!r}; output:\n{mavproxy.output}")


@pytest.mark.client
def test_mavproxy_gets_params_and_a_route_through_twenty_percent_loss(tmp_path, mavsail_run):
    port = _free_udp_port()
    mavproxy = MavProxy(port, tmp_path)
    try:
        boat = mavsail_run("--out", f"udpout:127.0.0.1:{port}", "--loss", "20", "--latency", "40",
                           "--jitter", "30", "--seed", "7")
        mavproxy.wait_for(r"online system 1", 20)
        _, m = mavproxy.wait_for(r"Received (\d+) parameters", 30)
        assert int(m.group(1)) == 34, mavproxy.output  # every one, despite the losses
        # MAVProxy answers re-requested items, but does not repeat a lost MISSION_COUNT, nor resend its last
        # item when the boat's final MISSION_ACK is lost; nor does it repeat a lost MISSION_REQUEST_LIST.
        # So type the command again, as a person at the prompt would, when nothing comes of it
        retype_until(mavproxy, f"wp load {MISSIONS / 'square.waypoints'}",
                     r"Got MISSION_ACK: TYPE_MISSION: ACCEPTED", 10)
        retype_until(mavproxy, "wp list", r"Saved 5 waypoints", 10)
        assert boat.stop() == 0
    finally:
        mavproxy.close()
