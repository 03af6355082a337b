"""Episode logs: a crash-safe append-only JSONL writer and a streaming, error-reporting reader.

Crash safety: each finished episode becomes one line written with a single ``os.write`` on a
file opened ``O_APPEND``, then ``fsync``-ed.  A crash can therefore leave at most one torn last
line (no trailing newline); the reader flags it (``file:line: truncated last line``) and the
writer, when it reopens such a file, first terminates the torn line so new records stay whole.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

from ddlc.episodes.schema import Episode, SchemaError, validate_json
from ddlc.errors import DdlcError


class EpisodeWriter:
    """Append finished episodes to a ``.jsonl`` file, one complete line each.

    Use as a context manager or call :meth:`close`.  ``fsync=False`` trades durability for
    speed (tests, benchmarks).  Records are checked by :meth:`Episode.from_json` before they
    are written, so a writer never produces a line the reader rejects.
    """

    def __init__(self, path: str | os.PathLike[str], fsync: bool = True) -> None:
        self.path = Path(path)
        self.fsync = fsync
        self.count = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        # A torn last line from an earlier crash: end it so our first record starts clean.
        size = os.fstat(self._fd).st_size
        if size:
            with open(self.path, "rb") as f:
                f.seek(size - 1)
                if f.read(1) != b"\n":
                    self._write_all(b"\n")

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
        self._write_all(line.encode("utf-8"))
        if self.fsync:
            os.fsync(self._fd)
        self.count += 1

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
            f = open(path, "rb")
        except FileNotFoundError:
            raise DdlcError(f"episode log not found: {path}") from None
        except OSError as e:
            raise DdlcError(f"cannot read episode log {path}: {e.strerror}") from None
        with f:
            lineno = 0
            for raw in f:
                lineno += 1
                where = f"{path}:{lineno}"
                if not raw.strip():
                    continue
                try:
                    ep = _decode(raw, validate)
                except _BadLine as e:
                    if not skip_bad:
                        raise DdlcError(f"{e} (use --skip-bad to skip bad lines)", where) from None
                    stats.skipped.append((where, str(e)))
                    continue
                stats.read += 1
                yield Located(ep, where) if located else ep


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


def _decode(raw: bytes, validate: bool) -> Episode:
    torn = not raw.endswith(b"\n")
    try:
        obj = json.loads(raw, parse_constant=_no_constant)
    except _NonFinite as e:
        raise _BadLine(f"not a JSON record: {e} is not a finite number (JSON has no NaN)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        if torn:
            raise _BadLine("truncated last line (the writer stopped mid-record)") from None
        msg = e.msg if isinstance(e, json.JSONDecodeError) else "not UTF-8"
        col = f", column {e.colno}" if isinstance(e, json.JSONDecodeError) else ""
        raise _BadLine(f"not a JSON record: {msg}{col}") from None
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
    "read_episodes",
    "write_episodes",
]
