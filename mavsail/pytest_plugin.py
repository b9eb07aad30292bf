"""The pytest plugin (entry point ``pytest11: mavsail``): fixtures for a boat on UDP and a lockstep pair.

Installed with mavsail, so a user's test suite has them without a conftest:

- ``mavsail_boat``: a :class:`mavsail.testing.UdpBoat` started for the test on a free loopback port and
  stopped after it (a boat that crashed fails the test); connect to ``mavsail_boat.pymavlink_url``.
- ``mavsail_boat_factory``: ``mavsail_boat_factory(params=..., mission=..., ...)`` starts one with your own
  settings (every keyword of ``UdpBoat``); all are stopped after the test.
- ``mavsail_lockstep``: a :class:`mavsail.testing.Lockstep` (vehicle and ground station, simulated time
  moved only by the test); ``mavsail_lockstep_factory`` builds one with your own settings.

Command-line options set the defaults: ``--mavsail-speedup``, ``--mavsail-seed``, ``--mavsail-tlog-dir``
(a tlog per boat, named after the test), ``--mavsail-link-faults QUERY`` (the query of every boat's
``--out`` URL), ``--mavsail-boat NAME`` (a sailing preset) and ``--mavsail-fault NAME`` (a protocol fault for
every boat and lockstep pair). Nothing heavy is imported until a fixture is used.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("mavsail", "mavsail boats for ground-station tests")
    group.addoption("--mavsail-speedup", type=float, default=1.0, metavar="X",
                    help="simulated time runs X times faster than the wall clock in mavsail_boat (default 1)")
    group.addoption("--mavsail-seed", type=int, default=0, metavar="N",
                    help="seed of the boats and lockstep pairs the fixtures start (default 0)")
    group.addoption("--mavsail-tlog-dir", type=Path, default=None, metavar="DIR",
                    help="write a telemetry log of each fixture boat to DIR, named after its test")
    group.addoption("--mavsail-link-faults", default=None, metavar="QUERY",
                    help="link faults for every fixture boat, as the query of its --out URL (e.g. loss=20)")
    group.addoption("--mavsail-boat", default=None, metavar="NAME",
                    help="sail the preset NAME (as mavsail run --boat NAME) in every fixture boat and "
                         "lockstep pair (default: the paper's boat)")
    group.addoption("--mavsail-fault", action="append", default=[], metavar="NAME",
                    help="a protocol fault for every fixture boat and lockstep pair (docs/faults.md); "
                         "repeatable")


def _tlog_path(request: pytest.FixtureRequest, index: int, kind: str) -> Path | None:
    directory = request.config.getoption("--mavsail-tlog-dir")
    if directory is None:
        return None
    directory.mkdir(parents=True, exist_ok=True)
    name = re.sub(r"[^A-Za-z0-9_.-]+", "_", request.node.nodeid).strip("_")
    path = directory / f"{name}-{kind}{index}.tlog"
    if path.exists():
        path.unlink()  # a rerun's log replaces the last run's rather than being appended to it
    return path


def _defaults(request: pytest.FixtureRequest) -> dict[str, Any]:
    config = request.config
    return {"seed": config.getoption("--mavsail-seed"), "faults": list(config.getoption("--mavsail-fault")),
            "boat": config.getoption("--mavsail-boat")}


@pytest.fixture
def mavsail_boat_factory(request: pytest.FixtureRequest) -> Iterator[Callable[..., Any]]:
    """Start ``mavsail run`` boats on free loopback UDP ports: ``mavsail_boat_factory(**UdpBoat keywords)``;
    each is stopped after the test, and one that exited with an error fails it."""
    from mavsail.testing import UdpBoat

    boats: list[UdpBoat] = []

    def start(**kwargs: Any) -> UdpBoat:
        settings = {**_defaults(request), "speedup": request.config.getoption("--mavsail-speedup"),
                    "link_faults": request.config.getoption("--mavsail-link-faults"),
                    "tlog": _tlog_path(request, len(boats), "boat"), **kwargs}
        boat = UdpBoat(**settings)
        boat.start()
        boats.append(boat)
        return boat

    yield start
    failures = []
    for boat in boats:
        try:
            code = boat.close()
        except Exception as exc:  # stop the others before failing
            failures.append(str(exc))
            continue
        if code != 0:
            failures.append(f"boat on port {boat.port} exited with code {code}:\n{boat.stderr}")
    if failures:
        pytest.fail("\n".join(failures), pytrace=False)


@pytest.fixture
def mavsail_boat(mavsail_boat_factory: Callable[..., Any]) -> Any:
    """A ``mavsail run`` boat sending to a free loopback UDP port (``.pymavlink_url``, ``.mavsdk_url``),
    with the ``--mavsail-*`` options; stopped after the test."""
    return mavsail_boat_factory()


@pytest.fixture
def mavsail_lockstep_factory(request: pytest.FixtureRequest) -> Iterator[Callable[..., Any]]:
    """Build lockstep pairs: ``mavsail_lockstep_factory(**Lockstep keywords)``; each closed after the test."""
    from mavsail.testing import Lockstep

    built: list[Lockstep] = []

    def make(**kwargs: Any) -> Lockstep:
        settings = {**_defaults(request), "tlog": _tlog_path(request, len(built), "lockstep"), **kwargs}
        pair = Lockstep(**settings)
        built.append(pair)
        return pair

    yield make
    for pair in built:
        pair.close()


@pytest.fixture
def mavsail_lockstep(mavsail_lockstep_factory: Callable[..., Any]) -> Any:
    """A :class:`mavsail.testing.Lockstep`: the vehicle and a ground station, time moved only by the test."""
    return mavsail_lockstep_factory()
