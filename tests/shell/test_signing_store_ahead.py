"""The signing store (``FILE.signing``) written ahead of what was accepted, on a real file.

:class:`~mavsail.shell.signing.SigningState` is fed packets signed by a pymavlink codec with timestamps
the test chooses, and a second state read from the same file plays the boat after a ``kill -9`` (the
first is dropped without :meth:`save`) or after a clean stop (:meth:`save` first). The file's writes are
counted from its inode, which each rename over it changes.
"""

from __future__ import annotations

import hashlib
import os
import resource
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from mavsail.shell.signing import (
    SIGNING_EPOCH_UNIX_S,
    STORE_AHEAD_TICKS,
    TICKS_PER_S,
    SigningState,
    signing_store_path,
)

KEY = hashlib.sha256(b"harbour master").digest()
START_TICKS = 377_000_000 * TICKS_PER_S  # 2026-12-13: a wall clock the states are given, not the machine's
STREAM = (1, 255, 190)


def wall_at(ticks: int):
    return lambda: ticks / TICKS_PER_S + SIGNING_EPOCH_UNIX_S


def signed(stamp: int, link_id: int = 1) -> bytearray:
    """A HEARTBEAT from system 255 component 190 signed with ``KEY`` at ``stamp`` on ``link_id``."""
    codec = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    codec.signing.secret_key = KEY
    codec.signing.sign_outgoing = True
    codec.signing.link_id = link_id
    codec.signing.timestamp = stamp
    return bytearray(mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(codec))


def boat(store: Path, now_ticks: int = START_TICKS) -> SigningState:
    state = SigningState(store, wall_unix_s=wall_at(now_ticks))
    state.set_key(KEY)
    return state


@pytest.fixture
def store(tmp_path: Path) -> Path:
    return signing_store_path(tmp_path / "boat.params")


def test_the_store_is_written_about_once_a_second_of_a_streams_timestamps_not_once_a_packet(store):
    """500 packets 20 ms apart (10 s of a station's timestamps at 50 packets/s): all accepted, the file
    replaced at most once per second of timestamps (11 times), and the state's counter says the same."""
    state = boat(store)
    inodes, accepted = [], 0
    for i in range(500):
        accepted += state.verify(signed(START_TICKS + i * 2_000), 255, 190)
        inode = os.stat(store).st_ino
        if not inodes or inodes[-1] != inode:
            inodes.append(inode)
    print(f"500 packets over 10 s of timestamps: {len(inodes)} writes of {store.name}")
    assert accepted == 500
    assert len(inodes) == state.store_writes
    assert len(inodes) <= 1 + (499 * 2_000) // STORE_AHEAD_TICKS


def test_a_packet_accepted_between_writes_is_refused_after_a_kill(store):
    """A packet that needed no write (its timestamp under the stored bound) is refused by the next start
    from the file alone, as is anything up to the bound; the next timestamp past the bound is accepted."""
    state = boat(store)
    assert state.verify(signed(START_TICKS), 255, 190)
    writes = state.store_writes
    between = signed(START_TICKS + STORE_AHEAD_TICKS // 2)
    assert state.verify(between, 255, 190)
    assert state.store_writes == writes  # accepted under the bound the first packet wrote
    bound = state.stored_bound(STREAM)
    assert bound == START_TICKS + STORE_AHEAD_TICKS
    restarted = boat(store, START_TICKS + STORE_AHEAD_TICKS // 2)  # killed: no save()
    assert not restarted.verify(between, 255, 190)
    assert not restarted.verify(signed(bound), 255, 190)
    assert restarted.refused_replay == 2
    assert restarted.verify(signed(bound + 1), 255, 190)
    assert restarted.timestamp > bound  # what the restarted boat signs with moves a station past the bound


def test_after_a_kill_a_station_one_margin_past_the_last_accepted_packet_is_accepted(store):
    """The file's bound is never more than STORE_AHEAD_TICKS past the newest packet accepted, so after a
    kill a station whose timestamp is that far past its last accepted packet is accepted again."""
    state = boat(store)
    for i in range(12):  # 0.3 s apart: some packets write a new bound, most do not
        stamp = START_TICKS + i * 30_000
        assert state.verify(signed(stamp), 255, 190)
        bound = int(store.read_text().split()[-1])
        assert stamp <= bound <= stamp + STORE_AHEAD_TICKS
    assert 1 < state.store_writes < 12
    restarted = boat(store, stamp)
    assert not restarted.verify(signed(stamp), 255, 190)
    assert restarted.verify(signed(stamp + STORE_AHEAD_TICKS + 1), 255, 190)


def test_a_clean_stop_stores_the_exact_timestamps_so_a_counting_station_goes_on_at_once(store):
    state = boat(store)
    for i in range(5):
        assert state.verify(signed(START_TICKS + i), 255, 190)
    assert state.save()
    assert f"stream 1 255 190 {START_TICKS + 4}\n" in store.read_text()
    restarted = boat(store)
    assert not restarted.verify(signed(START_TICKS + 4), 255, 190)
    assert restarted.verify(signed(START_TICKS + 5), 255, 190)


def test_each_stream_has_its_own_bound_in_the_one_table(store):
    """Two links of one station: one file, a bound for each; a packet replayed on the other link id is
    a new stream there (the signature covers the link id, so it cannot be moved) and stays refused."""
    state = boat(store)
    assert state.verify(signed(START_TICKS, link_id=1), 255, 190)
    assert state.verify(signed(START_TICKS + 10, link_id=2), 255, 190)
    assert state.store_writes == 2
    lines = store.read_text().splitlines()
    assert f"stream 1 255 190 {START_TICKS + STORE_AHEAD_TICKS}" in lines
    assert f"stream 2 255 190 {START_TICKS + 10 + STORE_AHEAD_TICKS}" in lines


def test_an_unwritable_store_refuses_what_needs_a_new_bound_and_keeps_what_it_covers(store, caplog):
    """The store's directory gone: a packet under the stored bound is still accepted (the file on disk
    still refuses it after a restart), one past it is refused and the stream does not move."""
    state = boat(store)
    assert state.verify(signed(START_TICKS), 255, 190)
    bound = state.stored_bound(STREAM)
    store.unlink()
    store.parent.rmdir()
    assert state.verify(signed(START_TICKS + 1), 255, 190)
    assert not state.verify(signed(bound + 1), 255, 190)
    assert state.last_timestamp(STREAM) == START_TICKS + 1
    assert "cannot record the replay table" in caplog.text


def test_a_store_write_cut_short_refuses_the_packet_and_leaves_no_temporary_file(store):
    """A write that fails half-way (the file size limit here: EFBIG after 8 bytes) refuses the packet that
    needed it, keeps the old store whole, and leaves nothing beside it."""
    state = boat(store)
    assert state.verify(signed(START_TICKS), 255, 190)
    before = store.read_bytes()
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (8, hard))
    try:
        accepted = state.verify(signed(START_TICKS + 2 * STORE_AHEAD_TICKS), 255, 190)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
    assert not accepted
    assert store.read_bytes() == before
    assert [p.name for p in store.parent.iterdir()] == [store.name]
