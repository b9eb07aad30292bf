"""A TCP link refuses the faults only a datagram can have, whichever way they come, and nothing changes."""

from __future__ import annotations

import pytest

from mavsail.shell.faults import DirectionFaults, FaultError, FaultPipeline, LinkFaults
from mavsail.shell.links import open_link


def test_a_tcp_link_refuses_datagram_faults_and_keeps_its_own():
    link = open_link("tcpin:127.0.0.1:0?latency_ms=100", 0)
    try:
        before = (link.faults, link.fault_report())
        ok = DirectionFaults(latency_ms=5.0)
        bad_faults = (LinkFaults(ok, DirectionFaults(loss_pct=5.0)),
                      LinkFaults(DirectionFaults(reorder_pct=5.0), ok))
        for bad in (*bad_faults, "up.loss=5", "duplicate=1"):
            with pytest.raises(FaultError):
                link.set_faults(bad)
            assert (link.faults, link.fault_report()) == before  # neither direction changed
    finally:
        link.close()


def test_a_stream_pipeline_on_its_own_refuses_datagram_faults():
    pipeline = FaultPipeline(stream=True)
    with pytest.raises(FaultError, match="corrupt"):
        pipeline.configure(DirectionFaults(corrupt_pct=1.0))
    with pytest.raises(FaultError, match="loss"):
        FaultPipeline(DirectionFaults(loss_pct=1.0), stream=True)
