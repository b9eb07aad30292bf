"""`mavsail run --loss/--latency/--jitter`: a poor radio on every link, for testing ground stations' retries.

Real clients over real loopback UDP: a pymavlink station measures the delay; MAVProxy, whose parameter and
mission protocols retry, still downloads every parameter and uploads and lists a route through 20% loss.
"""

from __future__ import annotations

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
        mavproxy.type(f"wp load {MISSIONS / 'square.waypoints'}")
        mavproxy.wait_for(r"Got MISSION_ACK: TYPE_MISSION: ACCEPTED", 40)
        # MAVProxy re-requests lost items but not a lost MISSION_REQUEST_LIST or MISSION_COUNT (one in three
        # at 20% each way): type `wp list` again, as a person at the prompt would, when nothing starts
        for _ in range(8):
            mavproxy.type("wp list")
            try:
                mavproxy.wait_for(r"Requesting 5 waypoints", 3)
                break
            except AssertionError:
                continue
        mavproxy.wait_for(r"Saved 5 waypoints", 40)
        assert boat.stop() == 0
    finally:
        mavproxy.close()
