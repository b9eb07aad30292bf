"""The params and mission files of ``--params`` under ``kill -9``, leftovers and a deleted lock file."""

from __future__ import annotations

import subprocess
import sys

from helpers import REPO
from helpers.station import run_cli


def test_sigkill_at_random_moments_loses_nothing_acknowledged():
    """tools/kill_loop.py (200 kills by default; 6 here): a PARAM_SET echoed or a mission upload ACKed
    before the kill is in the files after it, and no boot finds a temporary file left behind."""
    tool = [sys.executable, str(REPO / "tools" / "kill_loop.py"), "--kills", "6", "--seed", "5"]
    done = subprocess.run(tool,
                          capture_output=True, text=True, timeout=300, cwd=REPO)
    print(done.stdout)
    assert done.returncode == 0, done.stdout + done.stderr
    assert ", 0 lost, 0 temporary files" in done.stdout


def test_the_next_boot_removes_the_temporary_files_an_interrupted_save_left(tmp_path, gcs, mavsail_run):
    params = tmp_path / "boat.parm"
    params.write_text("HDG_GP 0.2\n")
    ours = [tmp_path / ".boat.parm.k2j4x9.tmp", tmp_path / ".boat.parm.mission.json.q8a1zz.tmp",
            tmp_path / ".boat.parm.signing.a7b3c1.tmp", tmp_path / "boat.parm.signing.tmp"]
    others = [tmp_path / ".other.parm.k2j4x9.tmp", tmp_path / "notes.tmp"]
    for path in ours + others:
        path.write_text("half a save")
    boat = mavsail_run("--out", gcs.out_url, "--params", str(params))
    gcs.wait_heartbeat()
    assert "removed 4 temporary file(s)" in boat.wait_for_line("temporary file")
    assert [p for p in ours if p.exists()] == []
    assert all(p.exists() for p in others)  # another params file's, and the user's own: not the boat's


def test_deleting_the_lock_file_while_a_boat_runs_does_not_let_a_second_boat_take_the_file(tmp_path, gcs,
                                                                                           mavsail_run):
    params = tmp_path / "boat.parm"
    mavsail_run("--out", gcs.out_url, "--params", str(params))
    gcs.wait_heartbeat()
    (tmp_path / "boat.parm.lock").unlink()
    second = run_cli("--out", "udpin:127.0.0.1:0", "--params", str(params), cwd=tmp_path)
    assert second.returncode == 2, second.stderr
    assert "in use by another mavsail run" in second.stderr
