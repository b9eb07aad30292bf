"""The parameter file behind ``--params FILE``: ArduPilot/MAVProxy ``NAME VALUE`` lines, saved atomically.

The format is the one MAVProxy's ``param save`` writes and ``param load`` reads: one parameter a line,
name and value separated by spaces or a comma, ``#`` starting a comment. Loading is forgiving about
content and strict about access: a line that is not ``NAME VALUE`` with a finite number is reported
(file, line number, why) and skipped, so one typo does not cost a user the rest of the file; a file
that exists but cannot be read as text raises :class:`ParamsFileError`.

Saving writes a temporary file in the same directory, fsyncs it and renames it over the old one
(``os.replace``): a crash leaves either the old file or the new one, never half of one. The live boat saves
with :func:`update_params_file`, which rewrites only the lines of its own parameters: a real Rover's
parameters it does not have, comments and lines it could not read stay as the user wrote them.

The mission store for ``--params`` (issue 4) lives next to it as ``FILE.mission.json``, written the same way;
a store the boat could not restore is first copied aside (:func:`keep_unrestored_copy`). One running
``mavsail run`` at a time may use a params file: :class:`ParamsFileLock`.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import math
import os
import socket
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mavsail.shell import abstractname
from mavsail.shell.atomicfile import atomic_write_text

MAX_PARAM_NAME_CHARS = 16


class ParamsFileError(ValueError):
    """A parameter or state file that exists but cannot be read or written."""


class StateFileContentError(ParamsFileError):
    """A state file that can be read but does not hold a mavsail state (not text, not JSON, not an object)."""


class ParamsFileBusy(ParamsFileError):
    """Another running ``mavsail run`` holds the params file's lock."""


@dataclass(frozen=True)
class LoadedParams:
    """What :func:`load_params_file` found: the values, and one message per line it skipped."""

    values: dict[str, float] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    existed: bool = True


def _parse_value(text: str) -> float:
    if text.lower().startswith("0x"):
        return float(int(text[2:], 16))
    return float(text)


def _parse_line(raw: str) -> tuple[str, float] | str | None:
    """``(NAME, value)`` for a parameter line, None for a blank or comment line, else why it is not one."""
    line = raw.split("#")[0].replace(",", " ").strip()
    if not line:
        return None
    fields = line.split()
    if len(fields) != 2:
        return f"expected 'NAME VALUE', got {raw.strip()!r}"
    name, value_text = fields
    if len(name) > MAX_PARAM_NAME_CHARS:
        return f"name {name!r} is longer than {MAX_PARAM_NAME_CHARS} characters"
    try:
        value = _parse_value(value_text)
    except ValueError:
        return f"value {value_text!r} of {name} is not a number"
    if not math.isfinite(value):
        return f"value of {name} is not finite"
    return name.upper(), value


def load_params_file(path: str | os.PathLike[str]) -> LoadedParams:
    """Read a ``NAME VALUE`` parameter file.

    Returns
    -------
    LoadedParams
        ``existed`` is False (and ``values`` empty) when the file does not exist yet.

    Raises
    ------
    ParamsFileError
        If the path exists but is a directory, unreadable, or not text.
    """
    p = Path(path)
    if not p.exists():
        return LoadedParams(existed=False)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParamsFileError(f"cannot read parameter file {str(p)!r}: {exc}") from None
    values: dict[str, float] = {}
    problems: list[str] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        parsed = _parse_line(raw)
        if isinstance(parsed, str):
            problems.append(f"{p.name} line {number}: {parsed}; skipped")
        elif parsed is not None:
            values[parsed[0]] = parsed[1]
    return LoadedParams(values=values, problems=problems)


def format_params(values: Mapping[str, float]) -> str:
    """Return the text of a parameter file: sorted ``NAME VALUE`` lines, integers without a decimal point.

    Values that are exactly single precision (what MAVLink carries) are written in their shortest
    float32 spelling, which reads back to the same float32; others in full double precision.
    """
    return "".join(_param_line(name, values[name]) + "\n" for name in sorted(values))


def _param_line(name: str, value: float) -> str:
    value = float(value)
    if value.is_integer() and abs(value) < 2**53:
        text = str(int(value))
    elif float(np.float32(value)) == value:
        # a single-precision parameter: its shortest float32 spelling ("0.1", not 0.100000001)
        text = repr(float(str(np.float32(value))))
    else:
        text = repr(value)
    return f"{name:<16} {text}"


def merge_params_text(text: str, values: Mapping[str, float]) -> str:
    """Return ``text`` (a parameter file) with each parameter of ``values`` set to its value there.

    Each parameter of ``values`` ends up on exactly one line: the first line naming it is rewritten in
    place if it holds another value or none that reads (``CTL_NOISE nan``; a trailing ``# comment`` is
    kept), and later lines naming it again are dropped. Every other line is kept exactly: parameters
    ``values`` does not have, comments, blank lines, lines that do not parse, and a line that already
    holds the value. Parameters no line names are appended, sorted, at the end. The file's line ending
    (``\\n`` or ``\\r\\n``) is kept.
    """
    newline = "\r\n" if "\r\n" in text else "\n"
    out: list[str] = []
    written: set[str] = set()
    lines = text.split("\n")  # not splitlines(): a form feed or U+2028 inside a line is not a line end
    if lines[-1] == "":
        lines.pop()
    for raw in (line.removesuffix("\r") for line in lines):
        parsed = _parse_line(raw)
        name = parsed[0] if isinstance(parsed, tuple) else _named(raw) if isinstance(parsed, str) else None
        if name is None or name not in values:
            out.append(raw)
            continue
        if name in written:
            continue  # one line per parameter: the first one holds the boat's value
        written.add(name)
        if isinstance(parsed, tuple) and _same(parsed[1], values[name]):
            out.append(raw)  # already the boat's value: kept as the user spelled it
            continue
        comment = raw[raw.index("#"):] if "#" in raw else ""
        out.append(_param_line(name, values[name]) + (f"  {comment}" if comment else ""))
    out.extend(_param_line(name, values[name]) for name in sorted(values) if name not in written)
    return "".join(line + newline for line in out)


def _named(raw: str) -> str | None:
    """The parameter a ``NAME VALUE`` line names although its value does not read, else None."""
    fields = raw.split("#")[0].replace(",", " ").split()
    if len(fields) == 2 and len(fields[0]) <= MAX_PARAM_NAME_CHARS:
        return fields[0].upper()
    return None


_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _same(file_value: float, value: float) -> bool:
    """True when the file already holds ``value``: exactly, or as the same single-precision number (the
    boat keeps its values as float32, MAVLink's type, so a file's ``0.1`` is the boat's 0.100000001)."""
    value = float(value)
    if file_value == value:
        return True
    if not (abs(file_value) <= _FLOAT32_MAX and abs(value) <= _FLOAT32_MAX):
        return False  # outside single precision: only exactly equal is the same (and no numpy overflow)
    return float(np.float32(value)) == value and np.float32(file_value) == np.float32(value)


def _atomic_write_text(path: Path, text: str) -> None:
    # mavsail.shell.atomicfile: fsync + os.replace, and the file keeps the mode of the one it replaces (a new
    # one gets 0666 minus the umask, as an editor gives it; tempfile.mkstemp alone made it 0600)
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise ParamsFileError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None


def save_params_file(path: str | os.PathLike[str], values: Mapping[str, float]) -> None:
    """Write ``values`` to ``path`` atomically (temporary file, fsync, ``os.replace``).

    The file keeps the permissions of the one it replaces; a new file gets 0666 minus the umask (0644 with
    the usual umask 022), as an editor would create it.
    """
    _atomic_write_text(Path(path), format_params(values))


def update_params_file(path: str | os.PathLike[str], values: Mapping[str, float]) -> None:
    """Set ``values`` in the parameter file at ``path``, keeping every line that is not one of them.

    What the live boat saves with: the file as it is on disk now is merged with :func:`merge_params_text`
    and written atomically, so a real Rover's parameters the boat does not know, comments and malformed
    lines survive. A missing file is created with ``values`` only.

    Raises
    ------
    ParamsFileError
        If the existing file cannot be read as text (it is then left as it is) or the write fails.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        text = ""
    except (OSError, UnicodeDecodeError) as exc:
        raise ParamsFileError(f"cannot read parameter file {str(p)!r} to update it: {exc}") from None
    _atomic_write_text(p, merge_params_text(text, values))


def mission_state_path(params_path: str | os.PathLike[str]) -> Path:
    """Where the mission store of a ``--params`` file lives: ``FILE.mission.json``."""
    p = Path(params_path)
    return p.with_name(p.name + ".mission.json")


def load_state_file(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """Read a JSON state file; None if it does not exist.

    Raises :class:`StateFileContentError` if it is not a JSON object, :class:`ParamsFileError` if unreadable.
    """
    p = Path(path)
    if not p.exists():
        return None
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ParamsFileError(f"cannot read state file {str(p)!r}: {exc.strerror or exc}") from None
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise StateFileContentError(f"state file {str(p)!r} is not JSON: {exc}") from None
    if not isinstance(data, dict):
        raise StateFileContentError(f"state file {str(p)!r} does not hold a JSON object")
    return data


def save_state_file(path: str | os.PathLike[str], state: Mapping[str, Any]) -> None:
    """Write a JSON-able ``state`` to ``path`` atomically (permissions as :func:`save_params_file`)."""
    _atomic_write_text(Path(path), json.dumps(state, indent=1, sort_keys=True) + "\n")


def keep_unrestored_copy(path: str | os.PathLike[str]) -> Path | None:
    """Copy ``path`` to ``PATH.unrestored`` (or ``.unrestored.1``, ``.2``, ...) before it is saved over.

    For a state file the boat could not restore: the user's original survives the boat's next save. The
    copy is written atomically (temporary file, fsync, then a hard link to the first free name, which never
    replaces an earlier copy) and keeps the original's permissions. Returns the copy's path, or None if
    ``path`` does not exist. Raises OSError if it cannot be made (the caller must not save over ``path``).
    """
    source = Path(path)
    try:
        data = source.read_bytes()
        mode = os.stat(source).st_mode & 0o7777
    except FileNotFoundError:
        return None
    fd, tmp = tempfile.mkstemp(prefix=f".{source.name}.", suffix=".tmp", dir=source.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        for number in range(10_000):
            copy = source.with_name(source.name + ".unrestored" + (f".{number}" if number else ""))
            try:
                os.link(tmp, copy)  # atomic, and refuses an existing name: an earlier copy stays whole
            except FileExistsError:
                continue
            except OSError as exc:
                if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EXDEV, errno.EMLINK):
                    raise
                if not _create_exclusive(copy, data, mode):  # no hard links here: an exclusive create
                    continue
            return copy
        raise OSError(errno.EEXIST, f"no free name for a copy of {str(source)!r}")
    finally:
        os.unlink(tmp)


def _create_exclusive(path: Path, data: bytes, mode: int) -> bool:
    """Write ``data`` to a new file ``path`` (False if it exists), fsynced, with ``mode``."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
    except FileExistsError:
        return False
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    return True


def remove_leftover_temporaries(params_path: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary files an interrupted save of this params file left (a ``kill -9`` mid-write).

    Only the boat holding the file's lock may call it: the names are those its own saves use
    (:mod:`mavsail.shell.atomicfile`'s ``.FILE.*.tmp``, the mission state's ``.FILE.mission.json.*.tmp`` and
    the signing store's ``.FILE.signing.*.tmp`` among them) and ``FILE.signing.tmp``, the one fixed name of
    the signing store's saves in earlier versions. Returns what was removed.
    """
    p = Path(params_path)
    patterns = [f".{p.name}.*.tmp", f".{mission_state_path(p).name}.*.tmp", f"{p.name}.signing.tmp"]
    removed = []
    for pattern in patterns:
        for leftover in sorted(p.parent.glob(pattern)):
            try:
                leftover.unlink()
            except FileNotFoundError:
                continue
            except OSError:
                continue  # not ours to remove after all (another user's): the save still works
            removed.append(leftover)
    return removed


def _claim_name(real: Path) -> socket.socket | None:
    """Bind an abstract Unix socket named after ``real`` (Linux): held while the process lives, and unlike
    a lock file nobody can delete it. None where there is no abstract namespace. Raises ParamsFileBusy."""
    if not abstractname.AVAILABLE:
        return None
    digest = hashlib.sha256(os.fsencode(real)).hexdigest()[:40]
    try:
        return abstractname.hold_name(f"mavsail-params-{digest}", socket.SOCK_STREAM)
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            raise ParamsFileBusy(f"{str(real)!r} is in use by another mavsail run") from None
        return None


class ParamsFileLock:
    """Keeps a second ``mavsail run`` off a params file while one runs.

    Two holds, both taken non-blocking and freed by :meth:`release` or the process's exit: on Linux an
    abstract Unix socket named after the file's real path, which cannot be deleted, so removing the lock
    file while a boat runs does not let another take the file; and an advisory lock (``flock``) on
    ``FILE.lock`` beside it, on a sibling because saves replace the params file itself (a new inode each
    time). The lock file holds the holder's pid, for the message another boat gives, and is removed on
    release.
    """

    def __init__(self, params_path: str | os.PathLike[str]) -> None:
        real = Path(params_path).resolve()  # two spellings (or a symlink) of one file share one lock
        self.path = real.with_name(real.name + ".lock")
        self._fd: int | None = None
        #: why no lock is held although the boat goes on (a read-only directory), or None
        self.unlocked_reason: str | None = None
        try:
            self._name: socket.socket | None = _claim_name(real)
        except ParamsFileBusy:
            raise ParamsFileBusy(f"{str(params_path)!r} is in use by another mavsail run ({self._holder()}; "
                                 f"lock {str(self.path)!r})") from None
        try:
            self._lock_file(params_path)
        except BaseException:
            self._release_name()
            raise
        if self.unlocked_reason is not None and self._name is not None:
            self.unlocked_reason = None  # no lock file here, but the abstract name keeps others off

    def _holder(self) -> str:
        try:
            holder = self.path.read_text(encoding="ascii", errors="replace").strip()
        except OSError:
            holder = ""
        return f"pid {holder}" if holder.isdigit() else "another process"

    def _release_name(self) -> None:
        if self._name is not None:
            self._name.close()
            self._name = None

    def _lock_file(self, params_path: str | os.PathLike[str]) -> None:
        while self._fd is None:
            writable = True
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as exc:
                if exc.errno not in (errno.EROFS, errno.EACCES, errno.EPERM):
                    raise ParamsFileError(f"cannot create lock file {str(self.path)!r}: "
                                          f"{exc.strerror or exc}") from None
                try:  # another user's lock file (0644), or a read-only place: flock works read-only too
                    fd = os.open(self.path, os.O_RDONLY)
                    writable = False
                except OSError:
                    # no lock file can exist here (a read-only directory): the boat still runs on the file
                    # (saves fail and say so), but cannot keep a second boat off it
                    self.unlocked_reason = f"cannot create {str(self.path)!r}: {exc.strerror or exc}"
                    return
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.read(fd, 32).decode("ascii", "replace").strip()
                os.close(fd)
                by = f"pid {holder}" if holder.isdigit() else "another process"
                raise ParamsFileBusy(f"{str(params_path)!r} is in use by another mavsail run ({by}; "
                                     f"lock {str(self.path)!r})") from None
            except OSError as exc:
                os.close(fd)
                raise ParamsFileError(f"cannot lock {str(self.path)!r}: {exc.strerror or exc}") from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # the holder removed it between our open and our lock: lock the new file instead
                os.close(fd)
                continue
            if writable:
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
            self._fd = fd

    @property
    def held(self) -> bool:
        """True until :meth:`release`."""
        return self._fd is not None or self._name is not None

    def release(self) -> None:
        """Remove the lock file and free the lock (idempotent)."""
        self._release_name()
        if self._fd is None:
            return
        try:
            os.unlink(self.path)  # while still locked, so no one is left holding a lock on a removed file
        except OSError:
            pass
        os.close(self._fd)
        self._fd = None
