"""The grammar's LALR parser, kept between processes in the user's cache folder.

Building Lark's LALR tables for ``grammars/ddl.lark`` takes 40-80 ms, in every process that
parses a line the fast path does not take (any real lawset: annotations, domains, arguments).
Lark saves a built parser and loads it back (``Lark.save`` / ``Lark.load``, the same tables) in
about 4 ms.  The file is named by a hash of the grammar, the options, Lark's and Python's
versions, so a changed grammar or an upgrade builds a new one.

The folder is ``$DDLC_CACHE_DIR``, else ``$XDG_CACHE_HOME/ddlc``, else ``~/.cache/ddlc``;
``DDLC_CACHE_DIR=""`` turns the cache off.  A saved parser is a pickle, so one is loaded only
from a regular file this user owns that no one else may write; anything else (no folder, no
permission, a damaged or foreign file) means the parser is built as before, never an error.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from lark import Lark


def cache_dir() -> Path | None:
    """The folder parsers are kept in, or None when caching is off."""
    given = os.environ.get("DDLC_CACHE_DIR")
    if given is not None:
        return Path(given) if given else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ddlc"


def cache_file(grammar: str, options: dict[str, Any]) -> Path | None:
    """Where the parser of ``grammar`` built with ``options`` is kept (None: caching off)."""
    import hashlib

    import lark

    folder = cache_dir()
    if folder is None:
        return None
    key = repr((grammar, sorted(options.items()), lark.__version__, sys.version_info[:2]))
    return folder / f"parser-{hashlib.sha256(key.encode('utf-8')).hexdigest()[:24]}.lark"


def load_or_build(grammar: str, options: dict[str, Any]) -> Lark:
    """``Lark(grammar, **options)``, loaded from the cache when a trusted copy is there, else
    built and saved for the next process."""
    from lark import Lark

    path = cache_file(grammar, options)
    if path is not None and _trusted(path):
        try:
            with open(path, "rb") as f:
                return Lark.load(f)
        except Exception:  # noqa: BLE001 - damaged, truncated, another Lark's: build it again
            pass
    built = Lark(grammar, **options)
    if path is not None:
        _save(built, path)
    return built


def _trusted(path: Path) -> bool:
    """A regular file owned by this user and writable by no one else (a pickle is code)."""
    import stat

    try:
        st = os.lstat(path)
    except OSError:
        return False
    owner = getattr(os, "getuid", lambda: st.st_uid)()
    return (stat.S_ISREG(st.st_mode) and st.st_uid == owner
            and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


def _save(parser: Lark, path: Path) -> None:
    """Write ``parser`` to ``path`` whole or not at all (a concurrent reader never sees half a
    file); a folder that cannot be made or written is left alone."""
    import tempfile

    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".parser-", suffix=".tmp", dir=path.parent)
    except OSError:
        return
    try:
        with os.fdopen(fd, "wb") as f:
            parser.save(f)
        os.replace(tmp, path)
    except OSError:  # a full disk, a folder made read-only meanwhile: no cache this time
        pass
    finally:
        if os.path.lexists(tmp):
            os.unlink(tmp)
