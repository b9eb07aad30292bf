"""``mavsail run``: start the boat, a real-time MAVLink vehicle that ground stations on this machine drive.

With no flags it sends to ``udpout:127.0.0.1:14550``, where QGroundControl and
``mavproxy.py --master=udpin:127.0.0.1:14550`` listen and answer the sender. A bad flag or an unreadable
file prints one line on stderr and exits with code 2; Ctrl-C or SIGTERM stops cleanly (parameters saved,
tlog flushed) and exits with 0.
"""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from mavsail.shell.clock import SpeedupClock
from mavsail.shell.links import (
    DEFAULT_TCP_CLIENTS,
    TCP_SILENT_S,
    Link,
    LinkAddress,
    LinkError,
    parse_link_url,
)
from mavsail.shell.loop import LiveBoat, LiveLoop
from mavsail.shell.report import RETRY_WINDOW_WALL_S, Recorder, write_report
from mavsail.shell.startup import DEFAULT_HOME, DEFAULT_OUT, Home, UsageError, build_boat

logger = logging.getLogger("mavsail.run")

_DEFAULT_HOME_TEXT = ",".join(f"{v:g}" for v in DEFAULT_HOME)
EXIT_USAGE = 2


def parse_home(text: str) -> Home:
    """Parse ``LAT,LON[,ALT,HEADING]`` (degrees, metres, compass degrees)."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (2, 3, 4):
        raise ValueError(f"--home must be LAT,LON[,ALT,HEADING], got {text!r}")
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"--home must be numbers LAT,LON[,ALT,HEADING], got {text!r}") from None
    return Home(*numbers)


def _home_arg(text: str) -> Home:
    try:
        return parse_home(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _out_arg(text: str) -> LinkAddress:
    try:
        return parse_link_url(text)
    except LinkError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _speedup_arg(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--speedup must be a number, got {text!r}") from None
    if not 0 < value < math.inf:
        raise argparse.ArgumentTypeError(f"--speedup must be > 0 and finite, got {text!r}")
    return value


def _int_arg(flag: str, low: int, high: int | None = None) -> Callable[[str], int]:
    """An argparse type: a whole number within ``low..high`` (``high`` None: no upper bound)."""
    bounds = f">= {low}" if high is None else f"{low}..{high}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be an integer {bounds}, got {text!r}") from None
        if not (low <= value and (high is None or value <= high)):
            within = bounds if high is None else f"within {bounds}"
            raise argparse.ArgumentTypeError(f"{flag} must be {within}, got {value}")
        return value

    return parse


def _ranged_arg(flag: str, low: float, high: float, unit: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be a number, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{flag} must be within {low:g}..{high:g}{unit}, got {text!r}")
        return value

    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the flags of ``mavsail run``."""
    parser.add_argument("--out", action="append", type=_out_arg, metavar="URL",
                        help=f"a ground-station link, repeatable: udpout:HOST:PORT, udpin:HOST:PORT or "
                             f"tcpin:HOST:PORT, loopback only (default {DEFAULT_OUT}); link faults after ?, "
                             "e.g. udpout:127.0.0.1:14550?down.loss=20&latency_ms=300 (docs/link-faults.md)")
    parser.add_argument("--tcp-clients", type=_int_arg("--tcp-clients", 1, 1000), default=DEFAULT_TCP_CLIENTS,
                        metavar="N",
                        help=f"ground stations a tcpin link serves at once (default {DEFAULT_TCP_CLIENTS}); "
                             f"when full, one silent for {TCP_SILENT_S:g} s makes room for a newcomer")
    parser.add_argument("--sysid", type=_int_arg("--sysid", 1, 255), default=None, metavar="N",
                        help="MAVLink system id (SYSID_THISMAV; default 1 or the params file's value)")
    parser.add_argument("--home", type=_home_arg, default=None, metavar="LAT,LON[,ALT,HEADING]",
                        help=f"start position and compass heading (default {_DEFAULT_HOME_TEXT}: "
                             "the Solent east of Cowes)")
    parser.add_argument("--speedup", type=_speedup_arg, default=1.0, metavar="X",
                        help="simulated time runs X times faster than the wall clock (default 1); the "
                             "timers that wait on a ground station stay on its wall clock")
    parser.add_argument("--scenario", default=None, metavar="FILE[:CURVE]",
                        help="the boat and controller of a scenario file (sim/*.toml); :CURVE picks one "
                             "curve of a figure by its label, e.g. sim/fig6.toml:PD")
    parser.add_argument("--boat", default=None, metavar="NAME",
                        help="a sailing boat: the preset mavsail/boats/NAME.toml (default: the paper's boat)")
    parser.add_argument("--params", type=Path, default=None, metavar="FILE",
                        help="load parameters from FILE (NAME VALUE lines), save them there on every change")
    parser.add_argument("--tlog", type=Path, default=None, metavar="FILE",
                        help="write a MAVLink telemetry log of both directions (mavlogdump.py, MAVExplorer)")
    parser.add_argument("--report", type=Path, default=None, metavar="FILE",
                        help="on exit (also Ctrl-C, SIGTERM) write a JSON report of what each ground station "
                             "sent: message counts, retries, commands and their results, malformed packets")
    parser.add_argument("--signing-passphrase", default=None, metavar="TEXT",
                        help="sign MAVLink 2 with the key of TEXT (in MAVProxy: `signing key TEXT`) "
                             "and drop unsigned packets")
    parser.add_argument("--loss", type=_ranged_arg("--loss", 0.0, 100.0, " %"), default=0.0, metavar="PCT",
                        help="a poor radio: drop PCT %% of UDP datagrams each way, on every link (default 0)")
    parser.add_argument("--latency", type=_ranged_arg("--latency", 0.0, 10_000.0, " ms"), default=0.0,
                        metavar="MS", help="a poor radio: delay every datagram MS ms each way (wall clock)")
    parser.add_argument("--jitter", type=_ranged_arg("--jitter", 0.0, 10_000.0, " ms"), default=0.0,
                        metavar="MS", help="a further random delay of 0..MS ms per datagram (UDP reorders)")
    parser.add_argument("--fault", action="append", default=[], metavar="NAME[:ARGS][@T]",
                        help="act out a protocol fault of the catalogue (repeatable; docs/faults.md), e.g. "
                             "command.failed:400, mission.final_ack_missing, connection.heartbeat_stop:10@30")
    parser.add_argument("--seed", type=_int_arg("--seed", 0), default=None,
                        help="random seed for the controller noise and the radio (default: the scenario's, "
                             "else 0)")
    parser.add_argument("--log-level", default="INFO", type=str.upper,
                        choices=["DEBUG", "INFO", "WARNING", "ERROR"], help="logging level (default INFO)")


def _log_link_counters(links: Sequence[Link]) -> None:
    for link in links:
        c = link.counters
        logger.info("link %d %s: in %d messages, %d bytes (%d malformed datagrams, %d unknown ids, "
                    "%d bad signatures); out %d messages", link.number, link.address.url, c.rx_messages,
                    c.rx_bytes, c.rx_malformed, c.rx_unknown, c.rx_bad_signature, c.tx_messages)
        if link.faults.active:
            for direction, counts in link.fault_report().items():
                logger.info("link %d faults %s: %s", link.number, direction,
                            ", ".join(f"{key} {value}" for key, value in counts.items() if value))


def _log_signing_counters(boat: LiveBoat) -> None:
    state = boat.signing
    if state is None or (state.key is None and not state.accepted):
        return
    logger.info("signing: %d packets accepted, refused %d bad signatures, %d replays, %d new beyond the "
                "one-minute window; replay table written %d times", state.accepted, state.refused_signature,
                state.refused_replay, state.refused_old_stream, state.store_writes)


def _configure_logging(level: str) -> None:
    logging.basicConfig(level=getattr(logging, level), stream=sys.stderr,
                        format="mavsail %(levelname)s: %(message)s")


def main(args: argparse.Namespace) -> int:
    """Run the boat until Ctrl-C or SIGTERM; return the exit code (0 clean stop, 2 usage error, 1 failure)."""
    _configure_logging(args.log_level)
    loop: LiveLoop | None = None
    stop_requested: list[int] = []

    def _stop(signum: int, frame: object) -> None:
        logger.info("stopping (%s)", signal.Signals(signum).name)
        stop_requested.append(signum)
        if loop is not None:
            loop.stop()

    # installed before the boat is built, so a signal during start-up is a clean stop too
    previous = {sig: signal.signal(sig, _stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        boat, lines = build_boat(args)
    except UsageError as exc:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        print(f"mavsail run: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if getattr(args, "report", None) is not None:
        boat.recorder = Recorder({link.number: link.address.url for link in boat.links},
                               retry_window_s=RETRY_WINDOW_WALL_S * args.speedup)
    loop = LiveLoop([boat], SpeedupClock(args.speedup), start_s=0.0)  # Vehicle(config, 0.0)
    if stop_requested:
        loop.stop()
    for line in lines:
        logger.info("%s", line)
    try:
        loop.run()
    except Exception:
        logger.exception("the live loop failed; files were saved")
        return 1
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        _write_report(args, boat)
    logger.info("stopped at simulated %.1f s", loop.now_s)
    _log_link_counters(boat.links)
    _log_signing_counters(boat)
    return 0


def _write_report(args: argparse.Namespace, boat: LiveBoat) -> None:
    """Write ``--report FILE`` (atomically) with the links' own counts of malformed packets."""
    if boat.recorder is None:
        return
    malformed = {link.number: {"datagrams": link.counters.rx_malformed,
                               "unknown_ids": link.counters.rx_unknown,
                               "bad_signatures": link.counters.rx_bad_signature} for link in boat.links}
    faults = {link.number: {"faults": link.fault_report()} for link in boat.links}
    try:
        write_report(args.report, boat.recorder.report(malformed, faults))
    except OSError as exc:
        logger.error("--report %s: cannot write: %s", args.report, exc)
    else:
        logger.info("report: %s", args.report)


def run_argv(argv: Sequence[str]) -> int:
    """Parse ``argv`` as ``mavsail run`` flags and run (for ``python -m mavsail.shell.run``)."""
    from mavsail.cli import join_negative_values

    parser = argparse.ArgumentParser(prog="mavsail run", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return main(parser.parse_args(join_negative_values(argv)))


if __name__ == "__main__":
    sys.exit(run_argv(sys.argv[1:]))
