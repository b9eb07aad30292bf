"""``mavsail run --loss/--latency/--jitter``: the faults every link gets are the numbers typed, exactly."""

from __future__ import annotations

import argparse


def _boat(argv: list[str]):
    from mavsail.shell import run

    parser = argparse.ArgumentParser()
    run.add_arguments(parser)
    return run.build_boat(parser.parse_args(argv))


def test_radio_flags_reach_every_link_as_typed_under_the_urls_own_faults():
    # 7 % and 1001 ms do not survive a trip through a fraction and seconds (7 / 100 * 100 != 7)
    boat, lines = _boat(["--loss", "7", "--latency", "1001", "--jitter", "29",
                         "--out", "udpout:127.0.0.1:9?down.loss=20", "--out", "tcpin:127.0.0.1:0"])
    try:
        udp, tcp = boat.links
        assert udp.faults.down.loss_pct == 20.0 and udp.faults.up.loss_pct == 7.0
        for faults in (udp.faults.down, udp.faults.up, tcp.faults.down, tcp.faults.up):
            assert faults.latency_ms == 1001.0 and faults.jitter_ms == 29.0
        assert tcp.faults.down.loss_pct == 0.0 and tcp.faults.up.loss_pct == 0.0  # a stream loses nothing
        assert udp.fault_report()["up"]["settings"] == "loss=7&latency_ms=1001&jitter_ms=29"
        assert any("poor radio on every link: loss 7% each way (UDP only)" in line for line in lines)
    finally:
        boat.close()
