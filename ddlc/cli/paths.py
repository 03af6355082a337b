"""Checks of the paths a command writes to: the command-line boundary is user input too."""

from __future__ import annotations

import os
from pathlib import Path

from ddlc.errors import DdlcError


def out_dir(path: Path, what: str = "--out", create: bool = True) -> Path:
    """A folder a command writes into: created (with parents) if missing, resumed if it exists.

    Raises :class:`DdlcError` if ``path`` is an existing file, or if it cannot be created or
    written (for example an unwritable parent)."""
    if path.exists() and not path.is_dir():
        raise DdlcError(f"{what} {path} is a file, not a folder")
    if not path.exists():
        if not create:
            raise DdlcError(f"{what} {path} does not exist")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise DdlcError(f"{what} {path}: cannot create the folder ({e.strerror or e})") from e
    if not os.access(path, os.W_OK | os.X_OK):
        raise DdlcError(f"{what} {path}: the folder is not writable")
    return path


def out_file(path: Path, what: str = "--out") -> Path:
    """A file a command writes: its parent must exist and be writable, and it must not be a folder."""
    if path.is_dir():
        raise DdlcError(f"{what} {path} is a folder, not a file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise DdlcError(f"{what} {path}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise DdlcError(f"{what} {path}: the folder {parent} is not writable")
    return path
