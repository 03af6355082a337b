"""Episode logs: a crash-safe append-only JSONL writer and a streaming, error-reporting reader.

Crash safety: each finished episode becomes one line written with a single ``os.write`` on a
file opened ``O_APPEND``, then ``fsync``-ed.  A crash can therefore leave at most one torn last
line (no trailing newline); the reader flags it (``file:line: truncated last line``) and the
writer, when it reopens such a file (a resumed run), copies the torn fragment to
``<log>.torn-<UTC time>``, cuts it off and says so.  A write that fails (disk full) is undone
(the file is cut back to its last whole record) and raised as a :class:`DdlcError`.

Hostile input: a line longer than :data:`MAX_LINE_BYTES`, nested too deep for the decoder, or
with an integer too long to convert is a bad line like any other (``--skip-bad`` skips it).
"""

from __future__ import annotations

import errno
import gc
import json
import os
import sys
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

from ddlc.episodes import splice
from ddlc.episodes.schema import Episode, SchemaError, validate_json
from ddlc.errors import DdlcError

#: A line longer than this is a bad line; the reader never holds more of it in memory.
MAX_LINE_BYTES = 64 * 2**20


@dataclass(frozen=True)
class TornTail:
    """A torn last record cut off a log: how many bytes, and where the copy was kept."""

    path: Path
    bytes: int
    copy: Path

    def message(self) -> str:
        return (
            f"{self.path}: cut off a torn last record ({self.bytes} bytes, an interrupted write); "
            f"a copy is in {self.copy}"
        )


def repair_torn_tail(path: str | os.PathLike[str]) -> TornTail | None:
    """Cut a torn last line (no newline, not a whole record) off ``path``, keeping a copy.

    A last line that lacks only its newline but holds a whole record is kept and terminated.
    Returns what was cut, or None.  Used by :class:`EpisodeWriter` when it reopens a log."""
    p = Path(path)
    try:
        size = p.stat().st_size
    except FileNotFoundError:
        return None
    if not size:
        return None
    with open(p, "r+b") as f:
        f.seek(size - 1)
        if f.read(1) == b"\n":
            return None
        start = _last_line_start(f, size)
        f.seek(start)
        tail = f.read(min(size - start, MAX_LINE_BYTES + 1))
        try:
            whole = len(tail) <= MAX_LINE_BYTES and _decode(tail + b"\n", False) is not None
        except _BadLine:
            whole = False
        if whole:  # only the newline is missing
            f.seek(size)
            f.write(b"\n")
            f.flush()
            os.fsync(f.fileno())
            return None
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        copy = p.with_name(f"{p.name}.torn-{stamp}")
        n = 1
        while copy.exists():
            n += 1
            copy = p.with_name(f"{p.name}.torn-{stamp}-{n}")
        with open(copy, "wb") as out:
            f.seek(start)
            while chunk := f.read(2**20):
                out.write(chunk)
            out.flush()
            os.fsync(out.fileno())
        f.truncate(start)
        f.flush()
        os.fsync(f.fileno())
    return TornTail(p, size - start, copy)


def _last_line_start(f: Any, size: int) -> int:
    """Offset just after the last newline of the open file ``f`` (0 if it has none)."""
    pos = size
    while pos > 0:
        step = min(2**16, pos)
        f.seek(pos - step)
        chunk: bytes = f.read(step)
        i = chunk.rfind(b"\n")
        if i >= 0:
            return pos - step + i + 1
        pos -= step
    return 0


class EpisodeWriter:
    """Append finished episodes to a ``.jsonl`` file, one complete line each.

    Use as a context manager or call :meth:`close`.  ``fsync=False`` trades durability for
    speed (tests, benchmarks).  Records are checked by :meth:`Episode.from_json` before they
    are written, so a writer never produces a line the reader rejects.

    Reopening a log whose last record is torn (a crash mid-write) cuts that record off after
    copying it aside (:func:`repair_torn_tail`); ``repaired`` says what was cut, and ``report``
    (default ``"stderr"``: a warning line; a callable: called with the message; None: silent)
    is told.
    """

    def __init__(self, path: str | os.PathLike[str], fsync: bool = True, report: Any = "stderr") -> None:
        self.path = Path(path)
        self.fsync = fsync
        self.count = 0
        self._fd: int | None = None
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.repaired = repair_torn_tail(self.path) if self.path.is_file() else None
            self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        except OSError as e:
            why = e.strerror or e
            raise DdlcError(f"cannot open the episode log for writing: {why}", str(self.path)) from None
        if self.repaired is not None:
            if report == "stderr":
                sys.stderr.write(f"warning: {self.repaired.message()}\n")
            elif callable(report):
                report(self.repaired.message())

    def write(self, episode: Episode | dict[str, Any]) -> None:
        """Append one episode (an :class:`Episode` or its JSON dict) as one line, then flush."""
        if self._fd is None:
            raise ValueError("EpisodeWriter is closed")
        try:
            if isinstance(episode, Episode):
                line = episode.to_line()
            else:
                Episode.from_json(episode)
                line = json.dumps(episode, separators=(",", ":"), allow_nan=False) + "\n"
        except SchemaError as e:
            raise DdlcError(f"refusing to log an invalid episode: {e}") from None
        except ValueError as e:  # NaN or infinity somewhere: JSON cannot hold it
            raise DdlcError(f"refusing to log an episode with a non-finite number: {e}") from None
        start = self._size()
        try:
            self._write_all(line.encode("utf-8"))
            if self.fsync:
                os.fsync(self._fd)
        except OSError as e:
            self._rollback(start)
            full = e.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
            why = "the disk is full" if full else "write failed"
            raise DdlcError(
                f"cannot append episode {self.count + 1} to the log: {why} ({e.strerror or e}); "
                "the log still holds every record written before it",
                str(self.path),
            ) from None
        self.count += 1

    def _size(self) -> int | None:
        assert self._fd is not None
        try:
            return os.fstat(self._fd).st_size
        except OSError:
            return None

    def _rollback(self, size: int | None) -> None:
        """Cut off a partly written record (best effort: a device may not truncate)."""
        if size is None or self._fd is None:
            return
        try:
            if os.fstat(self._fd).st_size > size:
                os.ftruncate(self._fd, size)
        except OSError:
            pass

    def _write_all(self, data: bytes) -> None:
        assert self._fd is not None
        view = memoryview(data)
        while view:  # one write for a regular file; loop only if the OS writes short
            n = os.write(self._fd, view)
            view = view[n:]

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> EpisodeWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


@dataclass
class ReadStats:
    """What a read saw: records yielded and, with ``skip_bad``, every line skipped and why."""

    read: int = 0
    skipped: list[tuple[str, str]] = field(default_factory=list)  # (file:line, reason)

    @property
    def n_skipped(self) -> int:
        return len(self.skipped)

    def summary(self) -> str:
        s = f"{self.read} episodes read"
        if self.skipped:
            s += f", {self.n_skipped} bad lines skipped"
        return s


@dataclass(frozen=True, slots=True)
class Located:
    """An episode and where it came from (``path:line``), for error messages downstream."""

    episode: Episode
    where: str


def read_episodes(
    paths: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    skip_bad: bool = False,
    stats: ReadStats | None = None,
    validate: bool = False,
    located: bool = False,
) -> Iterator[Any]:
    """Stream :class:`Episode` values from one or more ``.jsonl`` files, one line at a time.

    A bad line (not JSON, torn by a crash, wrong schema version, a missing or mistyped field)
    raises :class:`DdlcError` at ``file:line``; with ``skip_bad`` it is counted in ``stats`` and
    skipped.  Blank lines are ignored.  ``validate`` also runs the full JSON Schema (slower).
    ``located`` yields :class:`Located` (episode + ``file:line``) instead of bare episodes.
    """
    if isinstance(paths, str | os.PathLike):
        paths = [paths]
    stats = stats if stats is not None else ReadStats()
    for path in expand_paths(paths):
        try:
            f = open(path, "rb", buffering=2**20)  # (a 8 KiB buffer reads a long line piecemeal)
        except FileNotFoundError:
            raise DdlcError(f"episode log not found: {path}") from None
        except OSError as e:
            raise DdlcError(f"cannot read episode log {path}: {e.strerror}") from None
        with f:
            lineno = 0
            while raw := f.readline(MAX_LINE_BYTES + 1):
                lineno += 1
                where = f"{path}:{lineno}"
                if len(raw) > MAX_LINE_BYTES and not raw.endswith(b"\n"):
                    while (rest := f.readline(2**20)) and not rest.endswith(b"\n"):
                        pass  # skip the rest of the over-long line without holding it
                    raw = b""
                    bad: _BadLine | None = _BadLine(f"line longer than {MAX_LINE_BYTES} bytes")
                else:
                    bad = None
                if bad is None and raw.isspace():  # (raw is not empty here)
                    continue
                try:
                    if bad is not None:
                        raise bad
                    ep = _decode(raw, validate)
                except _BadLine as e:
                    if not skip_bad:
                        raise DdlcError(f"{e} (use --skip-bad to skip bad lines)", where) from None
                    stats.skipped.append((where, str(e)))
                    continue
                stats.read += 1
                yield Located(ep, where) if located else ep


@contextmanager
def gc_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector while reading and scoring logs, then restore it.

    Decoding allocates some 10^3 containers per episode, and with the collector on, its
    passes over the episodes held in a chunk cost more than the decoding itself; the records
    and the scorers' caches hold no reference cycles, so reference counting frees everything
    as before (``benchmarks/bench_rescore.py`` prints the peak memory)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def expand_paths(paths: Iterable[str | os.PathLike[str]]) -> list[Path]:
    """Files as given; a folder stands for every ``*.jsonl`` below it, in sorted order."""
    out: list[Path] = []
    for p in paths:
        path = Path(p)
        if path.is_dir():
            found = sorted(path.rglob("*.jsonl"))
            if not found:
                raise DdlcError(f"no *.jsonl episode logs in folder {path}")
            out.extend(found)
        else:
            out.append(path)
    return out


class _BadLine(Exception):
    pass


class _NonFinite(Exception):
    pass


def _no_constant(name: str) -> Any:
    raise _NonFinite(name)


#: One decoder for every line (``json.loads`` with options builds one per call); a line is
#: decoded from bytes as ``json.loads`` decodes bytes.
_JSON = json.JSONDecoder(parse_constant=_no_constant)


def _decode(raw: bytes, validate: bool) -> Episode:
    if not validate and (ep := splice.episode(raw)) is not None:
        return ep
    torn = not raw.endswith(b"\n")
    try:
        obj = _JSON.decode(raw.decode(json.detect_encoding(raw), "surrogatepass"))
    except _NonFinite as e:
        raise _BadLine(f"not a JSON record: {e} is not a finite number (JSON has no NaN)") from None
    except RecursionError:
        raise _BadLine("not a JSON record: nested too deeply") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        if torn:
            raise _BadLine("truncated last line (the writer stopped mid-record)") from None
        msg = e.msg if isinstance(e, json.JSONDecodeError) else "not UTF-8"
        col = f", column {e.colno}" if isinstance(e, json.JSONDecodeError) else ""
        raise _BadLine(f"not a JSON record: {msg}{col}") from None
    except ValueError as e:  # e.g. an integer longer than Python converts (sys.int_info)
        if torn:
            raise _BadLine("truncated last line (the writer stopped mid-record)") from None
        raise _BadLine(f"not a JSON record: {str(e)[:120]}") from None
    try:
        if validate:
            validate_json(obj)
        return Episode.from_json(obj)
    except SchemaError as e:
        raise _BadLine(f"bad episode record at {e.path}: {e.detail}") from None


def write_episodes(path: str | os.PathLike[str], episodes: Iterable[Episode], fsync: bool = False) -> int:
    """Write many episodes (tests, conversions); returns how many were written."""
    with EpisodeWriter(path, fsync=fsync) as w:
        for ep in episodes:
            w.write(ep)
        return w.count


__all__ = [
    "EpisodeWriter",
    "Located",
    "ReadStats",
    "expand_paths",
    "gc_paused",
    "read_episodes",
    "repair_torn_tail",
    "TornTail",
    "write_episodes",
]
