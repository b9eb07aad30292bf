"""Regression: the tlog existed only as ``FILE.part`` until ``mavsail run`` exited.

``mavlogdump.py FILE`` on a running boat failed (no such file) and a crash (SIGKILL) left no ``FILE`` at
all. The log now has its real name from the start, is flushed about once a second in whole records, and
is appended to (never truncated) when it exists; a failed start cuts it back to what it was.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from mavsail.shell.tlog import TlogWriter

pytestmark = pytest.mark.udp

MAVLOGDUMP = Path(sys.executable).with_name("mavlogdump.py")


def _types(path: Path) -> dict[str, int]:
    log = mavutil.mavlink_connection(str(path))
    seen: dict[str, int] = {}
    while (m := log.recv_match()) is not None:
        if m.get_type() != "BAD_DATA":
            seen[m.get_type()] = seen.get(m.get_type(), 0) + 1
    log.close()
    return seen


def _wait_for_heartbeats(path: Path, count: int, timeout_s: float = 5.0) -> dict[str, int]:
    deadline = time.monotonic() + timeout_s
    seen: dict[str, int] = {}
    while time.monotonic() < deadline:
        if path.exists():
            seen = _types(path)
            if seen.get("HEARTBEAT", 0) >= count:
                return seen
        time.sleep(0.1)
    raise AssertionError(f"{path} did not grow to {count} heartbeats: {seen}")


def test_mavlogdump_reads_the_log_of_a_running_boat_and_sigkill_keeps_it(tmp_path, gcs, mavsail_run):
    tlog = tmp_path / "run.tlog"
    boat = mavsail_run("--out", gcs.out_url, "--tlog", str(tlog), "--speedup", "5")
    gcs.wait_heartbeat()
    _wait_for_heartbeats(tlog, 3)
    dump = subprocess.run([sys.executable, str(MAVLOGDUMP), "--types", "HEARTBEAT", str(tlog)],
                          capture_output=True, text=True, timeout=30)
    assert dump.returncode == 0, dump.stderr
    assert dump.stdout.count("HEARTBEAT") >= 3  # the user's tool on the growing log
    boat.proc.send_signal(signal.SIGKILL)
    boat.proc.wait(5)
    kept = _types(tlog)
    assert kept.get("HEARTBEAT", 0) >= 3 and kept.get("ATTITUDE", 0) >= 5, kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.tlog"]


def test_a_second_run_appends_after_the_first(tmp_path, gcs, mavsail_run):
    tlog = tmp_path / "run.tlog"
    first = mavsail_run("--out", gcs.out_url, "--tlog", str(tlog))
    gcs.wait_heartbeat()
    _wait_for_heartbeats(tlog, 1)
    assert first.stop() == 0
    first_bytes = tlog.read_bytes()
    second = mavsail_run("--out", gcs.out_url, "--tlog", str(tlog))
    second.wait_for_line("appended after")
    gcs.wait_heartbeat()
    assert second.stop() == 0
    both = tlog.read_bytes()
    assert both.startswith(first_bytes) and len(both) > len(first_bytes)
    assert _types(tlog)["HEARTBEAT"] > _types_of_bytes(tmp_path, first_bytes)["HEARTBEAT"]


def _types_of_bytes(tmp_path: Path, data: bytes) -> dict[str, int]:
    path = tmp_path / "first-only.tlog"
    path.write_bytes(data)
    try:
        return _types(path)
    finally:
        path.unlink()


def test_discard_cuts_an_appended_log_back_and_removes_a_new_one(tmp_path):
    codec = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    packet = mavlink2.MAVLink_heartbeat_message(10, 3, 0, 0, 0, 3).pack(codec)
    old = tmp_path / "old.tlog"
    with TlogWriter(old, epoch_unix_s=1.0) as writer:
        writer.write(packet, 0.0)
    before = old.read_bytes()
    again = TlogWriter(old, epoch_unix_s=2.0)
    again.write(packet, 0.0)
    again.flush()
    assert old.stat().st_size == 2 * len(before)  # appended, not truncated
    again.discard()
    assert old.read_bytes() == before
    new = TlogWriter(tmp_path / "new.tlog", epoch_unix_s=1.0)
    new.write(packet, 0.0)
    new.flush()
    new.discard()
    new.discard()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.tlog"]
