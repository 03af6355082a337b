"""Checks of the paths a command writes to: the command-line boundary is user input too.

Both checks probe the folder with a real (removed) temporary file, so that ``/proc``, ``/sys``,
a read-only mount or a full name table fails before any work, not after an hour of training."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import typer

from ddlc.errors import DdlcError
from ddlc.files import check_output, input_file


def _probe(folder: Path, what: str, shown: Path) -> None:
    """Create and remove a file in ``folder``: the one test of writability that root and
    pseudo file systems (``/proc``, ``/sys``) cannot fool."""
    try:
        fd, name = tempfile.mkstemp(prefix=".ddlc-probe.", dir=folder)
    except OSError as e:
        raise DdlcError(f"{what} {shown}: the folder {folder} is not writable ({e.strerror or e})") from None
    os.close(fd)
    os.unlink(name)


def out_dir(path: Path, what: str = "--out", create: bool = True) -> Path:
    """A folder a command writes into: created (with parents) if missing, resumed if it exists.

    Raises :class:`DdlcError` if ``path`` is an existing file, or if it cannot be created or
    written (for example an unwritable parent)."""
    try:
        exists, is_dir = path.exists(), path.is_dir()
    except (OSError, ValueError) as e:
        raise DdlcError(f"{what} {path}: {e}") from None
    if exists and not is_dir:
        raise DdlcError(f"{what} {path} is a file, not a folder")
    if not exists:
        if not create:
            raise DdlcError(f"{what} {path} does not exist")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise DdlcError(f"{what} {path}: cannot create the folder ({e.strerror or e})") from e
    if not os.access(path, os.W_OK | os.X_OK):
        raise DdlcError(f"{what} {path}: the folder is not writable")
    _probe(path, what, path)
    return path


def out_file(path: Path, what: str = "--out") -> Path:
    """A file a command writes: its parent must exist and be writable, and it must be a regular
    file if it exists (not a folder, a device such as ``/dev/full``, or a FIFO)."""
    check_output(path, what)
    parent = path.parent if str(path.parent) else Path(".")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise DdlcError(f"{what} {path}: the folder {parent} is not writable")
    _probe(parent, what, path)
    return path


def episode_inputs(paths: list[Path] | None) -> list[Path] | None:
    """Episode logs named on the command line: each a folder or a regular file (a FIFO would
    block the reader, ``/dev/zero`` never end); a missing one is left to the reader's message."""
    for p in paths or ():
        try:
            if p.is_dir() or not os.path.lexists(p):
                continue
        except (OSError, ValueError):
            continue
        try:
            input_file(p, "episode log")
        except DdlcError as e:
            raise typer.BadParameter(e.message) from None
    return paths


EPISODES = typer.Argument(
    ..., callback=episode_inputs,
    help="Episode logs (ddlc.episode/2 or /1 JSON-Lines files); a folder means every *.jsonl below it.",
)
