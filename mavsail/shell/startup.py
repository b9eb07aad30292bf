"""Building the live boat from ``mavsail run``'s flags: its configuration, links, files and start-up lines.

Everything here either succeeds whole or leaves nothing open: a flag or file that cannot be used raises
:class:`UsageError` (one line on stderr, exit code 2), with the links closed, the params file unlocked and a
new tlog removed.
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mavsail import angles
from mavsail.shell import sailboats
from mavsail.shell.faults import DirectionFaults, LinkFaults
from mavsail.shell.links import (
    Link,
    LinkAddress,
    LinkError,
    open_link,
    parse_link_url,
    signing_key_from_passphrase,
)
from mavsail.shell.loop import LiveBoat
from mavsail.shell.paramfile import (
    LoadedParams,
    ParamsFileError,
    ParamsFileLock,
    StateFileContentError,
    load_params_file,
    load_state_file,
    mission_state_path,
    remove_leftover_temporaries,
    save_params_file,
)
from mavsail.shell.tlog import TlogWriter
from mavsail.vehicle.config import DEFAULT_HOME_LAT_DEG, DEFAULT_HOME_LON_DEG

logger = logging.getLogger("mavsail.run")

DEFAULT_OUT = "udpout:127.0.0.1:14550"
# the library's default home (mavsail.vehicle.config); heading east, ~10 km of open water towards Spithead
DEFAULT_HOME = (DEFAULT_HOME_LAT_DEG, DEFAULT_HOME_LON_DEG, 0.0, 90.0)


class UsageError(ValueError):
    """A flag or file the user must fix; reported as one line on stderr with exit code 2."""


@dataclass(frozen=True)
class Home:
    """Where the boat starts: latitude, longitude (degrees), altitude (m) and compass heading (degrees).

    The heading defaults to the default home's, 90 (east), as ``--help`` says.
    """

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0
    heading_cw_deg: float = 90.0

    def __post_init__(self) -> None:
        if not -90.0 <= self.lat_deg <= 90.0:
            raise ValueError(f"home latitude must be within [-90, 90], got {self.lat_deg!r}")
        if not -180.0 <= self.lon_deg <= 180.0:
            raise ValueError(f"home longitude must be within [-180, 180], got {self.lon_deg!r}")
        if self.lat_deg == 0.0 and self.lon_deg == 0.0:
            raise ValueError("home 0,0 is what ground stations read as 'no position'; pick a real place")
        if not math.isfinite(self.alt_m):
            raise ValueError(f"home altitude must be finite, got {self.alt_m!r}")
        if not 0.0 <= self.heading_cw_deg <= 360.0:
            raise ValueError(f"home heading must be within [0, 360] degrees, got {self.heading_cw_deg!r}")


@dataclass(frozen=True)
class LoadedScenario:
    """What ``--scenario FILE[:CURVE]`` gives the live boat: a yaw model, its start heading, its seed."""

    model: Any
    heading_cw_deg: float
    seed: int
    description: str
    #: a sailing scenario's boat (a VehicleConfig ``sail``), None for the paper's
    sail: Any = None
    faults: tuple[str, ...] = ()


def load_live_scenario(spec: Path | str) -> LoadedScenario:
    """Load ``FILE`` or ``FILE:CURVE`` (a curve label) from a scenario file for the live boat.

    A file with one curve gives that curve's model; with several, ``:CURVE`` picks one by label and
    no label gives the scenario's base model. Sweeps (many boats) are refused.

    Raises
    ------
    UsageError
        With one line naming the file and the problem.
    """
    text = str(spec)
    path, label = Path(text), None
    if not path.is_file() and ":" in text:
        head, _, tail = text.rpartition(":")
        path, label = Path(head), tail
    if not path.is_file():
        raise UsageError(f"--scenario {text!r}: no such file")
    from mavsail.model import PRESETS
    from mavsail.shell.scenario_file import load_scenario

    if sailboats.is_sailing_scenario(path, PRESETS):
        return _live_sailing_scenario(path)
    try:
        scenario = load_scenario(path)
    except (OSError, ValueError) as exc:
        raise UsageError(f"--scenario: {exc}") from None
    if scenario.sweep is not None:
        raise UsageError(f"--scenario {str(path)!r} is a sweep of many boats; the live boat needs one "
                         "(pick a figure's scenario, e.g. sim/fig6.toml:PD)")
    labels = [curve.label for curve in scenario.curves]
    if label is not None:
        matches = [curve for curve in scenario.curves if curve.label == label]
        if not matches:
            raise UsageError(f"--scenario {str(path)!r} has no curve {label!r} (it has: {', '.join(labels)})")
        model, what = matches[0].model, f"{scenario.name}:{label}"
    elif len(scenario.curves) == 1:
        model, what = scenario.curves[0].model, f"{scenario.name}"
    else:
        model, what = scenario.model, f"{scenario.name} (base model; curves: {', '.join(labels)})"
    heading_cw_deg = angles.y1_wfn_to_heading_cw_deg(scenario.y1_0_wfn_deg) % 360.0 + 0.0  # never "-0"
    return LoadedScenario(model=model, heading_cw_deg=heading_cw_deg, seed=scenario.seed,
                          description=f"scenario {what}: {scenario.title}", faults=scenario.faults)


def chosen_faults(flags: Sequence[str], scenario: LoadedScenario | None) -> tuple[Any, ...]:
    """The protocol faults of ``--fault`` flags and the scenario file's ``faults``, checked.

    Raises
    ------
    UsageError
        One line naming the bad fault and what is valid (the scenario's with its file and field).
    """
    from mavsail.vehicle.faults import FaultError, parse_faults

    from_file: tuple[str, ...] = () if scenario is None else scenario.faults
    try:
        parse_faults(from_file, source="--scenario: scenario.faults:")
    except FaultError as exc:
        raise UsageError(str(exc)) from None
    try:
        return parse_faults([*flags, *from_file])
    except FaultError as exc:
        raise UsageError(str(exc)) from None


def _live_sailing_scenario(path: Path) -> LoadedScenario:
    from mavsail.model import final_model
    from mavsail.vehicle.config import SailConfig

    try:
        scenario, preset = sailboats.load_sailing_scenario(path)
        sail = SailConfig(preset, wind=scenario.wind, boot_params=scenario.boot_params())
    except (sailboats.SailboatFileError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    return LoadedScenario(model=final_model("rudder"), heading_cw_deg=scenario.heading_cw_deg % 360.0,
                          seed=scenario.seed, description=f"sailing scenario {scenario.name}: "
                          f"{scenario.title} ({preset.description})", sail=sail)


def _sail_config(args: argparse.Namespace, scenario: LoadedScenario | None, notes: list[str]) -> Any:
    """``--boat NAME``'s sailing preset (over a scenario's), or the scenario's, or None (the paper's)."""
    from mavsail.vehicle.config import SailConfig

    boat = getattr(args, "boat", None)
    sail = None if scenario is None else scenario.sail
    if boat is not None:
        try:
            preset = sailboats.load_preset(boat)
        except sailboats.SailboatFileError as exc:
            raise UsageError(str(exc)) from None
        try:
            sail = SailConfig(preset) if sail is None else SailConfig(preset, sail.wind, sail.boot_params)
        except ValueError as exc:  # the preset's own [params] name a value the parameter table refuses
            raise UsageError(f"--boat {boat!r}: {exc}") from None
    if sail is not None:
        notes.append(f"sailing boat: {sail.preset.description}")
    return sail


def _connect_hint(address: LinkAddress, link: Link) -> str:
    if address.kind == "udpout":
        hint = f"sending to {address.url}: connect with mavproxy.py --master=udpin:{address.host}:"
        hint += str(address.port)
        return hint + (" (or QGroundControl, which listens there)" if address.port == 14550 else "")
    if address.kind == "udpin":
        return (f"listening on udpin:{address.host}:{link.local_port}: connect with "
                f"mavproxy.py --master=udpout:{address.host}:{link.local_port}")
    return (f"listening on tcpin:{address.host}:{link.local_port}: connect with "
            f"mavproxy.py --master=tcp:{address.host}:{link.local_port}")


def build_boat(args: argparse.Namespace) -> tuple[LiveBoat, list[str]]:
    """Create the vehicle, its links and files from parsed flags; return the boat and the start lines to log.

    ``--params FILE`` is locked first (:class:`ParamsFileLock`): a second running boat on the same file is
    a usage error. The boat releases the lock when it closes.

    Raises
    ------
    UsageError
        For any file or flag that cannot be used; nothing is left open.
    """
    report_path = getattr(args, "report", None)
    if report_path is not None and (report_path.is_dir() or not report_path.parent.is_dir()):
        raise UsageError(f"--report {str(report_path)!r}: not a file in an existing directory")
    lock = None
    if args.params is not None:
        if args.params.is_dir() or not args.params.parent.is_dir():
            raise UsageError(f"--params {str(args.params)!r}: not a file in an existing directory")
        try:
            lock = ParamsFileLock(args.params)
        except ParamsFileError as exc:
            raise UsageError(f"--params: {exc}") from None
        if lock.unlocked_reason is not None:
            logger.warning("--params %s: not locked (%s); another boat on the same file would not be kept "
                           "off it", args.params, lock.unlocked_reason)
        else:
            removed = remove_leftover_temporaries(args.params)
            if removed:
                logger.info("--params %s: removed %d temporary file(s) an interrupted save left: %s",
                            args.params, len(removed), ", ".join(p.name for p in removed))
    try:
        return _build_boat(args, lock)
    except BaseException:
        if lock is not None:
            lock.release()
        raise


def _params_notes(path: Path, loaded: LoadedParams, rejected: list[tuple[str, str]],
                  values: dict[str, float]) -> list[str]:
    """Say how many of the file's parameters the boat took, and what becomes of the lines it did not take.

    Each refused value has been logged once already, by the vehicle (its STATUSTEXT, at WARNING).
    """
    from_file = {name: reason for name, reason in rejected if name in loaded.values}
    unknown = [name for name, reason in from_file.items() if reason == "unknown parameter"]
    if unknown:
        logger.warning("parameters: not parameters of this boat, left in %s as they are: %s", path,
                       ", ".join(unknown))
    kept = [name for name in from_file if name not in unknown and name in values]
    line = (f"parameters: {len(loaded.values) - len(from_file)} of {len(loaded.values)} in {path} applied, "
            f"{len(from_file)} refused ({len(unknown)} unknown, kept in the file")
    if kept:
        line += f"; {', '.join(kept)}: refused values, whose lines get the boat's value at the next save"
    line += ")"
    if loaded.problems:
        line += (f"; {len(loaded.problems)} unreadable line(s) skipped (one naming a parameter of the boat "
                 "gets the boat's value at the next save, the others stay as they are)")
    return [line]


@dataclass
class _Saved:
    """What ``--params FILE`` and its mission file hold at start."""

    params: dict[str, float] = field(default_factory=dict)
    mission: Any = None
    mission_path: Path | None = None
    mission_unrestored: list[str] = field(default_factory=list)
    loaded: LoadedParams | None = None


def _check_outputs(args: argparse.Namespace) -> list[LinkAddress]:
    addresses: list[LinkAddress] = args.out or [parse_link_url(DEFAULT_OUT)]
    seen: set[str] = set()
    for address in addresses:
        if address.url in seen and address.port != 0:  # two udpin/tcpin on port 0 are two listeners
            raise UsageError(f"--out {address.url} is given twice (a ground station there would get every "
                             "packet twice)")
        seen.add(address.url)
    return addresses


def _signing_key(args: argparse.Namespace) -> bytes | None:
    if getattr(args, "signing_passphrase", None) is None:
        return None
    try:
        return signing_key_from_passphrase(args.signing_passphrase)
    except ValueError as exc:
        raise UsageError(f"--signing-passphrase: {exc}") from None


def _load_saved(args: argparse.Namespace, notes: list[str]) -> _Saved:
    saved = _Saved()
    if args.params is None:
        return saved
    saved.mission_path = mission_state_path(args.params)
    try:
        saved.loaded = load_params_file(args.params)
        try:
            saved.mission = load_state_file(saved.mission_path)
        except StateFileContentError as exc:
            # not a state at all: start with no lists, and keep the file aside before the first save
            saved.mission_unrestored = [f"{exc}; mission, fence and rally start empty"]
            logger.warning("%s", saved.mission_unrestored[0])
    except ParamsFileError as exc:
        raise UsageError(str(exc)) from None
    saved.params = dict(saved.loaded.values)
    for problem in saved.loaded.problems:
        logger.warning("%s", problem)
    if not saved.loaded.existed:
        notes.append(f"parameters: {args.params} does not exist yet; it will be created")
    return saved


def _vehicle_config(args: argparse.Namespace, scenario: LoadedScenario | None, home: Home, seed: int,
                    saved: _Saved, notes: list[str]) -> Any:
    from mavsail.vehicle import VehicleConfig
    from mavsail.vehicle.params import saved_value_or

    initial_params = saved.params
    if args.sysid is not None:
        initial_params = {**initial_params, "SYSID_THISMAV": float(args.sysid)}
    config_kwargs: dict[str, Any] = dict(
        sysid=int(saved_value_or(initial_params, "SYSID_THISMAV", 1)),  # a refused value keeps the default
        home_lat_deg=home.lat_deg, home_lon_deg=home.lon_deg, home_alt_m=home.alt_m,
        home_heading_cw_deg=home.heading_cw_deg % 360.0, seed=seed, initial_params=initial_params,
        unix_time_at_boot_s=time.time(),  # a GPS's clock: SYSTEM_TIME runs on from it in simulated time
        link_time_scale=args.speedup,  # the ground stations' timeouts and retries run on the wall clock
    )
    if scenario is not None:
        config_kwargs["model"] = scenario.model
        notes.append(scenario.description)
    config_kwargs["sail"] = _sail_config(args, scenario, notes)
    if saved.mission is not None:
        config_kwargs["initial_mission"] = saved.mission
    config_kwargs["faults"] = chosen_faults(getattr(args, "fault", []), scenario)
    try:
        return VehicleConfig(**config_kwargs)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"cannot configure the boat: {exc}") from None


def _radio_faults(args: argparse.Namespace, stream: bool) -> LinkFaults:
    """``--loss/--latency/--jitter`` (in the units typed): the faults of every link, each way, under its
    URL's own; a ``stream`` loses nothing."""
    return LinkFaults.both(DirectionFaults(loss_pct=0.0 if stream else args.loss, latency_ms=args.latency,
                                           jitter_ms=args.jitter))


def _open_everything(args: argparse.Namespace, addresses: list[LinkAddress], config: Any
                     ) -> tuple[Any, list[Link], TlogWriter | None]:
    """The links, the tlog and the vehicle; on any failure nothing is left open and no new log remains."""
    from mavsail.vehicle import Vehicle

    tlog = None
    links: list[Link] = []
    try:
        for number, address in enumerate(addresses):
            links.append(open_link(address, number, src_system=config.sysid, tcp_clients=args.tcp_clients))
            links[-1].set_faults(address.faults(_radio_faults(args, links[-1].stream)), seed=config.seed)
        if args.tlog is not None:
            try:
                tlog = TlogWriter(args.tlog, epoch_unix_s=time.time())
            except (OSError, ValueError) as exc:
                raise UsageError(f"--tlog {str(args.tlog)!r}: {exc}") from None
        vehicle = Vehicle(config, 0.0)
        if args.params is not None and not args.params.exists():
            # created at once with the boat's values; an existing file is only rewritten on a change
            try:
                save_params_file(args.params, vehicle.param_values())
            except (OSError, ParamsFileError) as exc:
                raise UsageError(f"--params {str(args.params)!r}: cannot write: {exc}") from None
    except LinkError as exc:
        for link in links:
            link.close()
        raise UsageError(str(exc)) from None
    except BaseException:
        for link in links:
            link.close()
        if tlog is not None:
            tlog.discard()  # a start that failed leaves no new log, and an older one as it was
        raise
    return vehicle, links, tlog


def _start_lines(args: argparse.Namespace, boat: LiveBoat, addresses: list[LinkAddress], home: Home,
                 notes: list[str]) -> list[str]:
    vehicle, links, tlog = boat.vehicle, boat.links, boat.tlog
    hints = [_connect_hint(address, link) for address, link in zip(addresses, links, strict=True)]
    speed = f", speedup {args.speedup:g}x" if args.speedup != 1.0 else ""
    lines = [f"boat sysid {vehicle.sysid} at {home.lat_deg:.5f},{home.lon_deg:.5f} heading "
             f"{home.heading_cw_deg:g}{speed}; {hints[0]}", *hints[1:], *notes]
    if _radio_faults(args, stream=False).active:
        tcp = any(address.kind == "tcpin" for address in addresses)
        lines.append(f"poor radio on every link: loss {args.loss:g}% each way{' (UDP only)' if tcp else ''}, "
                     f"latency {args.latency:g} ms + jitter 0..{args.jitter:g} ms each way")
    lines.extend(_fault_lines(links))
    lines.extend(f"protocol fault: {fault}" for fault in vehicle.config.faults)
    if tlog is not None:
        earlier = f" (appended after {tlog.start_bytes} bytes of an earlier log)" if tlog.start_bytes else ""
        if tlog.shifted_s > 0.0:
            earlier += f"; its time goes on from the earlier log's last record, {tlog.shifted_s:.1f} s ahead"
        lines.append(f"tlog: {args.tlog}{earlier}")
    return lines


def _build_boat(args: argparse.Namespace, lock: ParamsFileLock | None) -> tuple[LiveBoat, list[str]]:
    addresses = _check_outputs(args)
    scenario = load_live_scenario(args.scenario) if args.scenario is not None else None
    home = args.home or Home(*DEFAULT_HOME)
    if scenario is not None and args.home is None:
        home = Home(DEFAULT_HOME[0], DEFAULT_HOME[1], DEFAULT_HOME[2], scenario.heading_cw_deg)
    seed = args.seed if args.seed is not None else (scenario.seed if scenario is not None else 0)
    signing_key = _signing_key(args)
    notes: list[str] = []
    saved = _load_saved(args, notes)
    config = _vehicle_config(args, scenario, home, seed, saved, notes)
    vehicle, links, tlog = _open_everything(args, addresses, config)
    if saved.loaded is not None and saved.loaded.existed:
        notes.extend(_params_notes(args.params, saved.loaded, list(vehicle.rejected_params),
                                   vehicle.param_values()))
    boat = LiveBoat(vehicle=vehicle, links=links, tlog=tlog, params_path=args.params,
                    mission_path=saved.mission_path, mission_unrestored=saved.mission_unrestored,
                    params_lock=lock, signing_key=signing_key)
    return boat, _start_lines(args, boat, addresses, home, notes)


def _fault_lines(links: Sequence[Link]) -> list[str]:
    """A line for each link whose URL sets its own faults."""
    lines = []
    for link in links:
        if link.address.query:
            report = link.fault_report()
            lines.append(f"link {link.number} faults: down (boat to GCS) {report['down']['settings']}; "
                         f"up (GCS to boat) {report['up']['settings']}")
    return lines
