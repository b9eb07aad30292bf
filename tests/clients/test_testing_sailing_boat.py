"""The test bench with the sailing boat: ``boat="albin-vega"`` in ``Lockstep`` and ``UdpBoat``, and the
plugin's ``--mavsail-boat``, give the boat ``mavsail run --boat albin-vega`` gives, seen from a client.

The sailing boat streams WIND (the paper's boat does not) and boots with its preset's own parameter defaults
(the Albin Vega's SAIL_XTRACK_MAX is 60 m, ArduPilot's default 10 m).
"""

from __future__ import annotations

import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest
from pymavlink import mavutil

from mavsail.testing import Lockstep, UdpBoat

pytestmark = pytest.mark.udp


def _param(send, name: str) -> float | None:
    import pymavlink.dialects.v20.ardupilotmega as mavlink

    replies = send(mavlink.MAVLink_param_request_read_message(1, 1, name.encode(), -1))
    values = [m for m in replies if m.get_type() == "PARAM_VALUE" and m.param_id == name]
    return values[-1].param_value if values else None


def test_a_lockstep_sailing_boat_streams_wind_and_boots_with_its_presets_params():
    with Lockstep(boat="albin-vega", seed=3) as lock:
        wind = lock.wait_for("WIND", timeout_s=5.0)
        assert wind is not None and wind.speed > 0.0
        assert _param(lock.send, "SAIL_XTRACK_MAX") == 60.0
    with Lockstep(seed=3) as paper:
        assert paper.wait_for("WIND", timeout_s=5.0) is None  # the paper's boat has no wind to report
        assert _param(paper.send, "SAIL_XTRACK_MAX") is None  # nor sailing parameters (a Rover without SAIL_)


def test_an_unknown_boat_is_an_error_naming_the_presets_before_anything_starts(tmp_path: Path):
    with pytest.raises(ValueError, match="albin-vega"):
        Lockstep(boat="no-such-boat", tlog=tmp_path / "x.tlog")
    assert not (tmp_path / "x.tlog").exists()
    with pytest.raises(ValueError, match="no such sailing preset"):
        UdpBoat(boat="no-such-boat")
    with pytest.raises(ValueError, match="not both"):
        Lockstep(Lockstep().config, boat="albin-vega")


def test_a_udp_sailing_boat_is_the_boat_mavsail_run_boat_gives():
    with UdpBoat(boat="albin-vega", speedup=2) as boat:
        assert boat.boat == "albin-vega"
        conn = mavutil.mavlink_connection(boat.pymavlink_url, source_system=255, source_component=190)
        try:
            assert conn.wait_heartbeat(timeout=10) is not None, boat.stderr
            wind = conn.recv_match(type="WIND", blocking=True, timeout=10)
            assert wind is not None, boat.stderr
            conn.mav.param_request_read_send(1, 1, b"SAIL_XTRACK_MAX", -1)
            value = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=10)
            assert value is not None and value.param_id == "SAIL_XTRACK_MAX" and value.param_value == 60.0
        finally:
            conn.close()
        assert "sailing boat" in boat.stderr  # the start-up line says which boat sails


SUITE = '''
def test_lockstep(mavsail_lockstep):
    assert mavsail_lockstep.config.sail is not None
    assert mavsail_lockstep.wait_for("WIND", timeout_s=5.0) is not None


def test_boat(mavsail_boat):
    assert mavsail_boat.boat == "albin-vega"
'''


def test_the_plugins_boat_option_sails_every_fixture(tmp_path: Path):
    (tmp_path / "test_sail.py").write_text(SUITE)
    installed = any(ep.value == "mavsail.pytest_plugin" for ep in metadata.entry_points(group="pytest11"))
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}
    plugin = [] if installed else ["-p", "mavsail.pytest_plugin"]
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *plugin,
                          "--mavsail-boat", "albin-vega"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=180, env=env,
                         stdin=subprocess.DEVNULL)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "2 passed" in run.stdout
