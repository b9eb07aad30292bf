"""Steer the boat from a pymavlink script: GUIDED, arm, hold a compass heading, print what the boat does.

Start the boat in one terminal (``mavsail run``), then::

    .venv/bin/python tools/example_steer.py --heading 90 --seconds 30

It listens where ``mavsail run`` sends by default (``udpin:127.0.0.1:14550``, QGroundControl's port; close
QGroundControl or give the boat a second ``--out``). Ctrl-C stops the script; the boat keeps sailing.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("MAVLINK20", "1")  # speak MAVLink 2, as the boat does (read when mavutil is imported)

from pymavlink import mavutil  # noqa: E402

ROVER_GUIDED = 15


def command(conn, cmd: int, *params: float, timeout_s: float = 3.0):
    """Send a COMMAND_LONG and return the result of its COMMAND_ACK (None if none came)."""
    p = [float(x) for x in params] + [0.0] * (7 - len(params))
    conn.mav.command_long_send(conn.target_system, 1, cmd, 0, *p)
    ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=timeout_s,
                          condition=f"COMMAND_ACK.command=={cmd}")
    return None if ack is None else ack.result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--master", default="udpin:127.0.0.1:14550", help="where to listen for the boat")
    parser.add_argument("--heading", type=float, default=90.0, help="compass heading to hold, degrees")
    parser.add_argument("--seconds", type=float, default=30.0, help="how long to watch (wall seconds)")
    args = parser.parse_args(argv)

    conn = mavutil.mavlink_connection(args.master, source_system=255, source_component=190)
    print(f"waiting for the boat on {args.master} ...")
    hb = conn.wait_heartbeat(timeout=15)
    if hb is None:
        print("no heartbeat: is `mavsail run` running?", file=sys.stderr)
        return 1
    print(f"boat sysid {conn.target_system}: type {hb.type}, autopilot {hb.autopilot}, mode {hb.custom_mode}")

    ok = mavutil.mavlink.MAV_RESULT_ACCEPTED
    if command(conn, mavutil.mavlink.MAV_CMD_DO_SET_MODE,
               mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, ROVER_GUIDED) != ok:
        print("GUIDED refused", file=sys.stderr)
        return 1
    if command(conn, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) != ok:
        print("arming refused", file=sys.stderr)
        return 1
    # CONDITION_YAW: angle, turn rate (0 = as fast as the boat can), direction (0 shortest), 0 = absolute
    result = command(conn, mavutil.mavlink.MAV_CMD_CONDITION_YAW, args.heading, 0, 0, 0)
    print(f"GUIDED, armed, heading {args.heading:g} commanded (ack {result})")

    end = time.monotonic() + args.seconds
    next_print = 0.0
    try:
        while time.monotonic() < end:
            msg = conn.recv_match(type=["VFR_HUD", "GLOBAL_POSITION_INT", "STATUSTEXT"], blocking=True,
                                  timeout=1.0)
            if msg is None:
                continue
            if msg.get_type() == "STATUSTEXT":
                print(f"boat says: {msg.text}")
            elif msg.get_type() == "GLOBAL_POSITION_INT" and time.monotonic() >= next_print:
                next_print = time.monotonic() + 1.0
                hud = conn.messages.get("VFR_HUD")
                speed = f"{hud.groundspeed:4.1f} m/s" if hud is not None else "?"
                print(f"heading {msg.hdg / 100:6.1f}  at {msg.lat / 1e7:.6f},{msg.lon / 1e7:.6f}  {speed}")
    except KeyboardInterrupt:
        pass
    conn.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
