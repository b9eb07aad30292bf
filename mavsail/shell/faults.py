"""Link faults: a seeded, sans-I/O pipeline that mistreats the datagrams of one direction of one link.

A :class:`FaultPipeline` is fed datagrams with the time (``submit(datagram, now_s)``) and hands back the
ones that are due (``due(now_s)``); it never reads a clock or touches a socket, so a test drives it with
a simulated clock and 10,000 datagrams take milliseconds. The stages, in the order a datagram meets them:

1. **outage**: inside a scheduled window ``[t1, t2)`` the link is down and every datagram is lost;
2. **loss**: each datagram is lost independently with probability ``loss_pct``;
3. **burst**: a two-state Gilbert-Elliott chain, stepped once per datagram: the bad state loses every
   datagram, the good state none (``loss`` above adds losses in either state). It is set by the share
   of datagrams it loses (``burst_pct``) and the mean length of a burst (``burst_len``, in datagrams):
   ``r = 1 / burst_len`` (bad to good) and ``p = r * b / (1 - b)`` (good to bad) for ``b = burst_pct/100``;
4. **bandwidth**: a serial port (``serial_baud``, 10 bits a byte: 8N1) and an air link (``bandwidth_bps``)
   one after the other, each sending one datagram at a time; the bytes waiting for them live in a queue
   of ``queue_bytes`` and a datagram that does not fit is dropped, as a radio's buffer overflows;
5. **corrupt**: one byte of the payload or checksum of a MAVLink packet (not of its header, so the
   framing and message id hold and the checksum is what fails) is XORed with a non-zero value;
6. **duplicate**: the datagram is delivered twice;
7. **latency** plus a **jitter** drawn uniformly in ``[0, jitter_ms]``; on a datagram link a jitter
   larger than the gap between two datagrams reorders them, as a network path does;
8. **reorder**: the datagram is held back and delivered right after the next one (or, on a quiet link,
   after :data:`REORDER_MAX_HOLD_S`).

On a byte stream (TCP, ``stream=True``) only latency, jitter, bandwidth and outages apply, order is kept and
the queue never drops (a stream waits rather than loses). Each fault draws from its own random stream,
seeded from the pipeline's seed and the fault's name, so changing one setting never changes the draws of
another, and the same seed gives the same faults.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
import random
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

#: how long a datagram picked for reordering waits for a later one to overtake it
REORDER_MAX_HOLD_S = 1.0
#: bits on a serial line per byte: start bit, 8 data bits, stop bit
SERIAL_BITS_PER_BYTE = 10
#: ``profile=sik``: a SiK telemetry radio, 57,600 baud to the autopilot and 64 kbit/s in the air
SIK_PROFILE = {"serial_baud": 57_600.0, "bandwidth_bps": 64_000.0, "queue_bytes": 2048.0}
PROFILES = {"sik": SIK_PROFILE, "none": {}}
DIRECTIONS = ("down", "up")
#: where the payload starts after each MAVLink magic byte (2.0: 0xFD, 1.0: 0xFE): corruption hits the
#: payload or checksum, never the framing or the message id (a client cannot check the CRC of an unknown id)
_PAYLOAD_OFFSET = {0xFD: 10, 0xFE: 6}

_PERCENT = (0.0, 100.0)
_MS = (0.0, 10_000.0)
#: key -> (field, low, high); the ``*_pct`` and ``*_ms`` fields keep the spellings a user types
_KEYS: dict[str, tuple[str, float, float]] = {
    "loss": ("loss_pct", *_PERCENT),
    "burst": ("burst_pct", 0.0, 99.0),
    "burst_len": ("burst_len", 1.0, 1e6),
    "latency_ms": ("latency_ms", *_MS),
    "jitter_ms": ("jitter_ms", *_MS),
    "reorder": ("reorder_pct", 0.0, 50.0),
    "duplicate": ("duplicate_pct", *_PERCENT),
    "corrupt": ("corrupt_pct", *_PERCENT),
    "bandwidth_bps": ("bandwidth_bps", 1.0, 1e10),
    "serial_baud": ("serial_baud", 1.0, 1e10),
    "queue_bytes": ("queue_bytes", 1.0, 1e9),
}
#: the fields where 0 means "no limit" (the default) rather than a value below the range
_ZERO_IS_OFF = frozenset({"bandwidth_bps", "serial_baud", "queue_bytes"})
#: what a byte stream can suffer: it cannot lose, duplicate or reorder a datagram it does not have
STREAM_KEYS = frozenset({"latency_ms", "jitter_ms", "bandwidth_bps", "serial_baud", "queue_bytes", "outage",
                         "profile", "seed"})


class FaultError(ValueError):
    """A fault setting that cannot be used: an unknown key, a bad value, a fault a stream cannot have."""


def _in_range(field_name: str, value: float, low: float, high: float) -> bool:
    """Whether ``value`` is within ``low..high``, or is the 0 that turns a rate or queue limit off."""
    return low <= value <= high or (field_name in _ZERO_IS_OFF and value == 0.0)


@dataclass(frozen=True)
class DirectionFaults:
    """The faults of one direction of one link (see the module's docstring for each stage)."""

    loss_pct: float = 0.0
    burst_pct: float = 0.0
    burst_len: float = 5.0
    latency_ms: float = 0.0
    jitter_ms: float = 0.0
    reorder_pct: float = 0.0
    duplicate_pct: float = 0.0
    corrupt_pct: float = 0.0
    bandwidth_bps: float = 0.0  # 0: no limit
    serial_baud: float = 0.0  # 0: no serial port
    queue_bytes: float = 0.0  # 0: one second of the slower stage
    outages_s: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        for key, (name, low, high) in _KEYS.items():
            value = getattr(self, name)
            number = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not (number and _in_range(name, value, low, high)):
                raise FaultError(f"{key} must be a number within {low:g}..{high:g}, got {value!r}")
        for t1, t2 in self.outages_s:
            if not (0.0 <= t1 < t2 < math.inf):
                raise FaultError(f"outage must be T1-T2 with 0 <= T1 < T2, got {t1!r}-{t2!r}")

    @property
    def active(self) -> bool:
        """True when anything is changed: a datagram through an inactive direction passes at once."""
        return self != DirectionFaults(burst_len=self.burst_len)

    @property
    def rate_bytes_s(self) -> float:
        """The bytes per second the slower of serial port and air link carries (``inf``: no limit)."""
        serial = self.serial_baud / SERIAL_BITS_PER_BYTE if self.serial_baud else math.inf
        air = self.bandwidth_bps / 8.0 if self.bandwidth_bps else math.inf
        return min(serial, air)

    @property
    def queue_limit_bytes(self) -> float:
        """The size of the queue in front of the bandwidth limit."""
        return self.queue_bytes or max(self.rate_bytes_s, 1.0)

    def stream_problems(self) -> list[str]:
        """The keys set here that a byte stream cannot have."""
        return [key for key, (name, _, _) in _KEYS.items()
                if key not in STREAM_KEYS and getattr(self, name) != getattr(DirectionFaults(), name)]


@dataclass(frozen=True)
class LinkFaults:
    """The faults of one link: ``down`` (boat to ground station) and ``up`` (ground station to boat)."""

    down: DirectionFaults = DirectionFaults()
    up: DirectionFaults = DirectionFaults()
    seed: int | None = None  # None: the boat's seed

    @classmethod
    def both(cls, faults: DirectionFaults, seed: int | None = None) -> LinkFaults:
        """The same faults each way."""
        return cls(faults, faults, seed)

    @property
    def active(self) -> bool:
        return self.down.active or self.up.active

    def stream_problems(self) -> list[str]:
        """The keys set either way that a byte stream cannot have, sorted."""
        return sorted({*self.down.stream_problems(), *self.up.stream_problems()})


def _number(key: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FaultError(f"{key}={text!r}: not a number") from None
    if not math.isfinite(value):
        raise FaultError(f"{key}={text!r}: not a finite number")
    return value


def _outages(key: str, text: str) -> tuple[tuple[float, float], ...]:
    windows = []
    for part in text.split(","):
        t1_text, sep, t2_text = part.partition("-")
        if not sep:
            raise FaultError(f"{key}={text!r}: an outage is T1-T2 in seconds, e.g. outage=30-45")
        t1, t2 = _number(key, t1_text), _number(key, t2_text)
        if not 0.0 <= t1 < t2:
            raise FaultError(f"{key}={text!r}: an outage needs 0 <= T1 < T2")
        windows.append((t1, t2))
    return tuple(sorted(windows))


def _split_query(query: str) -> list[tuple[str, str]]:
    pairs = []
    seen: set[str] = set()
    for item in query.split("&"):
        if not item:
            continue
        key, sep, value = item.partition("=")
        key = key.strip().lower()
        if not sep or not value.strip():
            raise FaultError(f"link fault {item!r} needs a value: KEY=VALUE")
        if key in seen:
            raise FaultError(f"link fault {key!r} is given twice")
        seen.add(key)
        pairs.append((key, value.strip()))
    return pairs


def _field_value(key: str, name: str, value: str) -> tuple[str, Any]:
    if name == "outage":
        return "outages_s", _outages(key, value)
    if name == "profile":
        if value.lower() not in PROFILES:
            raise FaultError(f"{key}={value!r}: the profiles are {', '.join(sorted(PROFILES))}")
        return "profile", value.lower()
    if name not in _KEYS:
        known = ", ".join([*_KEYS, "outage", "profile", "seed"])
        raise FaultError(f"unknown link fault {key!r} (known: {known}; prefix down. or up. for one way)")
    field_name, low, high = _KEYS[name]
    number = _number(key, value)
    if not _in_range(field_name, number, low, high):
        raise FaultError(f"{key}={value!r}: must be within {low:g}..{high:g}")
    return field_name, number


def _apply(base: DirectionFaults, changes: Iterable[tuple[int, str, Any]]) -> DirectionFaults:
    """``base`` with ``changes`` (rank, field, value): a profile first, then both-way keys, then one-way."""
    values: dict[str, Any] = {}
    for _, name, value in sorted(changes, key=lambda change: change[0]):
        if name == "profile":
            values.update({"bandwidth_bps": 0.0, "serial_baud": 0.0, "queue_bytes": 0.0, **PROFILES[value]})
        else:
            values[name] = value
    return dataclasses.replace(base, **values)


@dataclass(frozen=True)
class FaultQuery:
    """A link URL's fault query, parsed and checked once; :meth:`over` lays it over any settings.

    ``down`` and ``up``: the (rank, field, value) changes of each direction; ``seed``: the query's
    ``seed=``, or None.
    """

    down: tuple[tuple[int, str, Any], ...] = ()
    up: tuple[tuple[int, str, Any], ...] = ()
    seed: int | None = None

    @classmethod
    def parse(cls, query: str, *, stream: bool = False) -> FaultQuery:
        """Parse and check ``query`` (see :func:`parse_faults`), or raise FaultError naming the key."""
        seed = None
        changes: dict[str, list[tuple[int, str, Any]]] = {"down": [], "up": []}
        for key, value in _split_query(query):
            direction, dot, name = key.partition(".")
            if not dot:
                direction, name = "", key
            elif direction not in DIRECTIONS:
                raise FaultError(f"link fault {key!r}: the prefix must be down. or up.")
            if stream and name not in STREAM_KEYS:
                raise FaultError(f"link fault {key!r} does not apply to a TCP stream (it can have "
                                 f"{', '.join(sorted(STREAM_KEYS - {'seed'}))}; seed)")
            if name == "seed":
                if direction:
                    raise FaultError(f"link fault {key!r}: the seed is one per link, without a prefix")
                if not value.isdigit():
                    raise FaultError(f"{key}={value!r}: the seed must be a whole number >= 0")
                seed = int(value)
                continue
            field_name, parsed = _field_value(key, name, value)
            rank = 0 if field_name == "profile" else (2 if direction else 1)
            for each in ([direction] if direction else DIRECTIONS):
                changes[each].append((rank, field_name, parsed))
        return cls(tuple(changes["down"]), tuple(changes["up"]), seed)

    def over(self, base: LinkFaults | None = None) -> LinkFaults:
        """``base`` (default: no faults) with this query's settings; what the query does not name stays."""
        base = base or LinkFaults()
        return LinkFaults(_apply(base.down, self.down), _apply(base.up, self.up),
                          base.seed if self.seed is None else self.seed)


def parse_faults(query: str, *, stream: bool = False, base: LinkFaults | None = None) -> LinkFaults:
    """Parse a link URL's query (``loss=20&down.latency_ms=300``) into :class:`LinkFaults` over ``base``.

    A key without a prefix sets both directions; ``down.KEY`` (boat to ground station) or ``up.KEY`` one,
    and wins over the same key without a prefix. ``profile=sik`` sets ``serial_baud``, ``bandwidth_bps``
    and ``queue_bytes``, which keys given beside it override. Keys the query does not name keep ``base``'s
    values. ``stream``: the link is a byte stream, which refuses the faults only a datagram can have.

    Raises
    ------
    FaultError
        Naming the first unknown key, bad value or fault a stream cannot have.
    """
    return FaultQuery.parse(query, stream=stream).over(base)


def describe(faults: DirectionFaults) -> str:
    """The settings of one direction in the query's own spelling (``loss=20&latency_ms=300``)."""
    default = DirectionFaults()
    parts = [f"{key}={getattr(faults, name):g}" for key, (name, _, _) in _KEYS.items()
             if getattr(faults, name) != getattr(default, name)
             and not (key == "burst_len" and faults.burst_pct == 0.0)]
    if faults.outages_s:
        parts.append("outage=" + ",".join(f"{t1:g}-{t2:g}" for t1, t2 in faults.outages_s))
    return "&".join(parts) or "none"


@dataclass
class FaultCounters:
    """What one direction did to its datagrams; ``delivered`` counts what came out (duplicates too)."""

    submitted: int = 0
    delivered: int = 0
    delivered_bytes: int = 0
    dropped_outage: int = 0
    dropped_loss: int = 0
    dropped_burst: int = 0
    dropped_queue: int = 0
    queued: int = 0  # datagrams that waited for the bandwidth limit
    corrupted: int = 0
    duplicated: int = 0
    reordered: int = 0
    max_queue_bytes: int = 0

    def as_dict(self) -> dict[str, int]:
        return dataclasses.asdict(self)


@dataclass
class _Bandwidth:
    """Serial port then air link, one datagram at a time each; the bytes not yet through are queued."""

    serial_free_s: float = -math.inf
    air_free_s: float = -math.inf
    in_flight: deque = field(default_factory=deque)  # (done_s, size) in order
    queued_bytes: int = 0

    def occupancy(self, now_s: float) -> int:
        while self.in_flight and self.in_flight[0][0] <= now_s:
            self.queued_bytes -= self.in_flight.popleft()[1]
        return self.queued_bytes

    def send(self, size: int, now_s: float, faults: DirectionFaults) -> float:
        done_s = now_s
        if faults.serial_baud:
            self.serial_free_s = done_s = (max(done_s, self.serial_free_s)
                                           + size * SERIAL_BITS_PER_BYTE / faults.serial_baud)
        if faults.bandwidth_bps:
            self.air_free_s = done_s = max(done_s, self.air_free_s) + size * 8.0 / faults.bandwidth_bps
        self.in_flight.append((done_s, size))
        self.queued_bytes += size
        return done_s


class FaultPipeline:
    """One direction of one link: ``submit`` datagrams, take the ones ``due``; every draw is seeded.

    ``tag``: anything the caller wants back with the datagram (the link's parser for a TCP client).
    ``outage_s``: the time outages are scheduled on when it is not ``now_s`` (the live boat schedules them
    on its simulated clock and delays on the wall clock).
    """

    def __init__(self, faults: DirectionFaults | None = None, seed: int | str = 0, *,
                 stream: bool = False) -> None:
        self.counters = FaultCounters()
        self.stream = stream
        self._heap: list[tuple[float, int, bytes, Any]] = []
        self._tie = 0
        self._held: tuple[float, bytes, Any] | None = None  # (due, datagram, tag) held for reordering
        self._last_due_s = -math.inf
        self._bad_state = False
        self._bandwidth = _Bandwidth()
        self._seed = seed
        self._rng: dict[str, random.Random] = {}
        self._ready: list[tuple[bytes, Any]] = []  # passed straight through: no fault is set
        self._ready_s = 0.0  # when the first of them was submitted
        self._active = False
        self.faults = DirectionFaults()
        self.configure(faults or DirectionFaults())

    def configure(self, faults: DirectionFaults, seed: int | str | None = None, *,
                  stream_checked: bool = False) -> None:
        """Use ``faults`` from now on (what waits keeps its time); a new ``seed`` restarts the draws.

        ``stream_checked``: the caller has made sure a stream's ``faults`` are ones a stream can have (a
        link checks both directions before it changes either), so they are not checked again here.
        """
        if self.stream and not stream_checked and (problems := faults.stream_problems()):
            raise FaultError(f"a TCP stream cannot have {', '.join(problems)}")
        if seed is not None and seed != self._seed:
            self._seed, self._rng = seed, {}
        self.faults = faults
        self._active = faults.active

    def _draw(self, name: str) -> random.Random:
        rng = self._rng.get(name)
        if rng is None:
            rng = self._rng[name] = random.Random(f"{self._seed}:{name}")
        return rng

    def _chance(self, name: str, pct: float) -> bool:
        return pct > 0.0 and self._draw(name).random() * 100.0 < pct

    def _burst_loses(self) -> bool:
        faults = self.faults
        if faults.burst_pct <= 0.0:
            self._bad_state = False
            return False
        r = 1.0 / faults.burst_len
        b = faults.burst_pct / 100.0
        p = min(1.0, r * b / (1.0 - b))
        if self._draw("burst").random() < (r if self._bad_state else p):
            self._bad_state = not self._bad_state
        return self._bad_state

    def _dropped(self, outage_s: float) -> bool:
        """Whether an outage, loss or a burst takes the next datagram (counted)."""
        faults, counters = self.faults, self.counters
        if any(t1 <= outage_s < t2 for t1, t2 in faults.outages_s):
            counters.dropped_outage += 1
            return True
        if self._chance("loss", faults.loss_pct):
            counters.dropped_loss += 1
            return True
        if self._burst_loses():
            counters.dropped_burst += 1
            return True
        return False

    def _corrupt(self, datagram: bytes) -> bytes:
        rng = self._draw("corrupt")
        data = bytearray(datagram)
        first = _PAYLOAD_OFFSET.get(data[0], 0)
        index = rng.randrange(first if len(data) > first else 0, len(data))
        data[index] ^= rng.randrange(1, 256)
        self.counters.corrupted += 1
        return bytes(data)

    def submit(self, datagram: bytes, now_s: float, *, tag: Any = None,
               outage_s: float | None = None) -> None:
        """Take ``datagram`` at ``now_s``: drop it, or schedule it (and a copy) for :meth:`due`."""
        counters, faults = self.counters, self.faults
        counters.submitted += 1
        if not self._active and not self._heap and self._held is None:
            if not self._ready:
                self._ready_s = now_s
            self._ready.append((datagram, tag))  # the common case, kept cheap: the live loop sends a lot
            return
        if not datagram or self._dropped(now_s if outage_s is None else outage_s):
            return
        start_s = now_s
        if faults.rate_bytes_s < math.inf:
            occupancy = self._bandwidth.occupancy(now_s)
            if not self.stream and occupancy + len(datagram) > faults.queue_limit_bytes:
                counters.dropped_queue += 1  # the radio's buffer is full (a stream waits instead)
                return
            if occupancy > 0:
                counters.queued += 1
            start_s = self._bandwidth.send(len(datagram), now_s, faults)
            counters.max_queue_bytes = max(counters.max_queue_bytes, self._bandwidth.queued_bytes)
        copies = [datagram]
        if self._chance("corrupt", faults.corrupt_pct):
            copies = [self._corrupt(datagram)]
        if self._chance("duplicate", faults.duplicate_pct):
            counters.duplicated += 1
            copies.append(copies[0])
        self._schedule(copies, start_s, tag)

    def pass_through(self, datagram: bytes) -> bool:
        """True when nothing could hold ``datagram`` back (no fault set, nothing waiting): it is counted as
        submitted and delivered, and the caller sends it at once, as :meth:`submit` then :meth:`due` would
        have it. False: nothing is done, the caller submits it."""
        if self._active or self._heap or self._held is not None or self._ready:
            return False
        counters = self.counters
        counters.submitted += 1
        counters.delivered += 1
        counters.delivered_bytes += len(datagram)
        return True

    def _schedule(self, copies: list[bytes], start_s: float, tag: Any) -> None:
        """Delay the ``copies`` of a datagram that is through at ``start_s``; hold one back to reorder."""
        faults = self.faults
        delay_s = faults.latency_ms / 1000.0
        if faults.jitter_ms > 0.0:
            delay_s += self._draw("jitter").uniform(0.0, faults.jitter_ms) / 1000.0
        due_s = start_s + delay_s
        if self.stream:  # a stream cannot overtake itself
            due_s = self._last_due_s = max(due_s, self._last_due_s)
        held, self._held = self._held, None
        # the datagram after a held one is never held itself, so hold the eligible ones with the chance
        # that makes reorder_pct of all datagrams late: q / (1 + q) = pct / 100
        pct = faults.reorder_pct
        if held is None and pct > 0.0 and self._chance("reorder", 100.0 * pct / (100.0 - pct)):
            self.counters.reordered += 1
            self._held = (due_s, copies[0], tag)
            copies = copies[1:]
        for data in copies:
            self._push(due_s, data, tag)
        if held is not None:  # it was held for this one: it follows it out
            self._push(max(due_s, held[0]), held[1], held[2])

    def _push(self, due_s: float, datagram: bytes, tag: Any) -> None:
        self._tie += 1
        heapq.heappush(self._heap, (due_s, self._tie, datagram, tag))

    def report(self) -> dict[str, Any]:
        """The settings (in the URL's spelling) and the counters, for a report."""
        return {"settings": describe(self.faults), **self.counters.as_dict()}

    def next_deadline(self) -> float:
        """When the next datagram is due (``inf``: nothing waits)."""
        if self._ready:
            return self._ready_s
        first = self._heap[0][0] if self._heap else math.inf
        return min(first, self._held[0] + REORDER_MAX_HOLD_S) if self._held is not None else first

    @property
    def pending(self) -> int:
        """Datagrams waiting to come out."""
        return len(self._ready) + len(self._heap) + (self._held is not None)

    def due_tagged(self, now_s: float) -> list[tuple[bytes, Any]]:
        """The datagrams due by ``now_s`` with their tags, in the order they come out."""
        if self._held is not None and self._held[0] + REORDER_MAX_HOLD_S <= now_s:
            self._push(self._held[0] + REORDER_MAX_HOLD_S, self._held[1], self._held[2])
            self._held = None
        out = []
        while self._heap and self._heap[0][0] <= now_s:
            _, _, data, tag = heapq.heappop(self._heap)
            out.append((data, tag))
        if self._ready:
            out.extend(self._ready)
            self._ready = []
        if not out:
            return out
        self.counters.delivered += len(out)
        self.counters.delivered_bytes += sum(len(data) for data, _ in out)
        return out

    def due(self, now_s: float) -> list[bytes]:
        """The datagrams due by ``now_s``, in the order they come out."""
        return [data for data, _ in self.due_tagged(now_s)]


@dataclass(frozen=True)
class Impairment:
    """A poor radio on a link, both directions: datagram loss and a one-way delay with jitter (wall time).

    ``loss``: probability (0..1) that a datagram is dropped, drawn independently per datagram and direction
    (UDP only: a TCP stream loses nothing, it arrives late). ``latency_s``: one-way delay added to every
    datagram. ``jitter_s``: a further delay drawn uniformly in [0, jitter_s] per datagram; over UDP that can
    reorder datagrams, as a real radio does; over TCP order is kept. ``seed``: the draws repeat with it.
    """

    loss: float = 0.0
    latency_s: float = 0.0
    jitter_s: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name, value, top in (("loss", self.loss, 1.0), ("latency_s", self.latency_s, 10.0),
                                 ("jitter_s", self.jitter_s, 10.0)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= top:
                raise ValueError(f"{name} must be a number within 0..{top:g}, got {value!r}")

    @property
    def active(self) -> bool:
        """True when the impairment changes anything."""
        return self.loss > 0.0 or self.latency_s > 0.0 or self.jitter_s > 0.0

    def faults(self, stream: bool = False) -> LinkFaults:
        """These settings as link faults, each way (a ``stream`` loses nothing)."""
        return LinkFaults.both(DirectionFaults(loss_pct=0.0 if stream else self.loss * 100.0,
                                               latency_ms=self.latency_s * 1000.0,
                                               jitter_ms=self.jitter_s * 1000.0))


def run_through(pipeline: FaultPipeline, sends: Iterable[tuple[float, bytes]]) -> list[tuple[float, bytes]]:
    """Feed ``(time, datagram)`` pairs, in time order, and return each datagram out with the time it left.

    A simulated clock steps from one deadline to the next, so the times are exact; at the end it runs on
    until nothing waits. For measuring faults (the tests, ``tools/bench_link_faults.py``).
    """
    out: list[tuple[float, bytes]] = []
    for now_s, datagram in sends:
        while (due_s := pipeline.next_deadline()) < now_s:
            out.extend((due_s, data) for data in pipeline.due(due_s))
        pipeline.submit(datagram, now_s)
        out.extend((now_s, data) for data in pipeline.due(now_s))
    while (due_s := pipeline.next_deadline()) < math.inf:
        out.extend((due_s, data) for data in pipeline.due(due_s))
    return out
