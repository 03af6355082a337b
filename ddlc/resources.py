"""Where the shipped data lives: grammar, lawsets, interpretations, simulator assets.

In a wheel they sit in ``ddlc/_data/<kind>``; in a source checkout (or an editable install)
they are the top-level folders of the repository.  Every consumer asks here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

_PKG = Path(__file__).resolve().parent
KINDS = ("grammars", "lawsets", "interpretations", "sim")


def data_dir(kind: str) -> Path:
    """The folder holding shipped data of ``kind`` (one of :data:`KINDS`)."""
    if kind not in KINDS:
        raise ValueError(f"unknown data kind {kind!r}; expected one of {KINDS}")
    for candidate in (_PKG / "_data" / kind, _PKG.parent / kind):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"ddlc data folder {kind!r} not found (broken install?)")


def data_path(kind: str, name: str) -> Path:
    """A shipped file, e.g. ``data_path("lawsets", "paper.ddl")``."""
    return data_dir(kind) / name


def find_shipped(kind: str, name: str | Path) -> Path:
    """``name`` as given when it names a file; else the shipped file of that name, found from any
    directory: ``paper.ddl`` and ``lawsets/paper.ddl`` (the form the README and the logs use)
    both mean the shipped paper lawset.  A name found nowhere is returned unchanged (so that the
    caller's "no such file" names what the user typed)."""
    p = Path(name)
    try:
        if str(name) == "-" or p.exists() or p.is_absolute():
            return p
    except (OSError, ValueError):  # a name too long, a NUL byte: the caller says so
        return p
    parts = p.parts
    if parts and parts[0] == kind:
        parts = parts[1:]
    if not parts or ".." in parts:
        return p
    try:
        candidate = data_dir(kind).joinpath(*parts)
    except FileNotFoundError:
        return p
    return candidate if candidate.is_file() else p


def read_toml(path: str | Path, what: str = "file", max_bytes: int = 16 * 2**20) -> dict[str, Any]:
    """Parse a TOML file; an unreadable, oversized, non-UTF-8 or invalid file is a
    ``DdlcError`` naming it (the one TOML reader of world, scenario, interpretation files)."""
    import tomllib  # here: ~2 ms to import, and only world, scenario and interpretation files need it

    from ddlc.errors import DdlcError

    p = Path(path)
    if p.exists() and not p.is_file():  # a FIFO or device would block or never end
        raise DdlcError(f"{what} file is not a regular file", where=str(p))
    try:
        with open(p, "rb") as f:
            raw = f.read(max_bytes + 1)
    except OSError as e:
        raise DdlcError(f"cannot read {what} file: {e.strerror}", where=str(p)) from None
    if len(raw) > max_bytes:
        raise DdlcError(f"{what} file larger than {max_bytes // 2**20} MiB", where=str(p))
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise DdlcError(f"{what} file is not UTF-8 (byte {e.start})", where=str(p)) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise DdlcError(f"invalid TOML: {e}", where=str(p)) from None
    except (ValueError, RecursionError) as e:  # an integer of 5000 digits, arrays nested too deep
        raise DdlcError(f"invalid TOML: {str(e)[:120] or 'nested too deeply'}", where=str(p)) from None
