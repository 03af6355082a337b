"""Files a command reads and writes, safely: atomic outputs, regular-file inputs, safe names.

- :func:`atomic_write` / :func:`atomic_path`: every output goes to a temporary file in the
  target's folder, is fsynced, then renamed over the final name.  A write error (disk full, an
  unwritable folder, a name too long) is one :class:`DdlcError` and leaves nothing under the
  final name and no temporary file behind; a target that exists and is not a regular file
  (``/dev/full``, a FIFO, a folder) is refused before anything is written.
- :func:`input_file`: an input must be a regular file (a FIFO would block, ``/dev/zero`` never end).
- :func:`confined`: a file named by data (a log's lawset or world path) is opened only if it is
  a regular file inside the folders the command allows.
- :func:`safe_name`: a file name derived from data (an experiment's text, an interpretation's
  path) with no separators, no ``..`` and a bounded length.
"""

from __future__ import annotations

import os
import re
import stat
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from ddlc.errors import DdlcError

#: The longest file name most file systems take (bytes); :func:`safe_name` stays well below it.
NAME_MAX = 255
#: what :func:`safe_name` replaces (a pattern, compiled by ``re`` on first use)
_UNSAFE = r"[^A-Za-z0-9._+=,@-]+"


def _shown(path: str | os.PathLike[str]) -> str:
    text = os.fspath(path)
    return text if text.isprintable() else repr(text)[1:-1]


def _why(e: OSError) -> str:
    return e.strerror or str(e)


def describe_os_error(e: OSError) -> str:
    """An OS error as one line: the file (shortened if long) and the system's reason."""
    name = e.filename if e.filename is not None else ""
    shown = _shown(name) if name != "" else ""
    if len(shown) > 240:
        shown = shown[:120] + "…" + shown[-120:]
    return f"{shown}: {_why(e).lower()}" if shown else _why(e)


def check_output(path: str | os.PathLike[str], what: str = "--out") -> Path:
    """``path`` as a file a command may write: not an existing non-regular file (a device, a
    FIFO, a folder), in a folder that exists, with a name the file system takes."""
    p = Path(path)
    shown = _shown(p)
    if len(os.fsencode(p.name)) > NAME_MAX:
        raise DdlcError(f"{what} {shown}: the file name is longer than {NAME_MAX} bytes")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except (OSError, ValueError) as e:
        raise DdlcError(f"{what} {shown}: {_why(e) if isinstance(e, OSError) else e}") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise DdlcError(f"{what} {shown} is a folder, not a file")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise DdlcError(f"{what} {shown} is not a regular file (a device, FIFO or socket); "
                        "outputs are written to regular files")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise DdlcError(f"{what} {shown}: the folder {_shown(parent)} does not exist")
    return p


@contextmanager
def atomic_path(path: str | os.PathLike[str], what: str = "--out") -> Iterator[Path]:
    """A temporary path beside ``path`` for a library that writes by name (``savefig``,
    ``pyarrow``, ``torch.save``); on success it is fsynced and renamed to ``path``.

    Any ``OSError`` inside the block, or in the fsync or rename, is a :class:`DdlcError`
    naming ``path``; the temporary file is removed and ``path`` is left as it was."""
    p = check_output(path, what)
    parent = p.parent if str(p.parent) else Path(".")
    prefix = "." + p.name[:100] + "."
    import tempfile  # here: it imports random, shutil (≈ 2 ms), and reading never needs it

    try:
        # the target's suffix last: a library that picks the format by name (savefig) still can
        fd, tmp_name = tempfile.mkstemp(prefix=prefix, suffix=".tmp" + p.suffix[:16], dir=parent)
    except OSError as e:
        raise DdlcError(f"{what} {_shown(p)}: cannot write in {_shown(parent)} ({_why(e)})") from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        os.chmod(tmp, _mode(p))
        yield tmp
        _fsync(tmp)
        os.replace(tmp, p)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise DdlcError(f"{what} {_shown(p)}: write failed ({_why(e)}); nothing was written") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(parent)


@contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", what: str = "--out",
                 encoding: str = "utf-8", newline: str | None = None) -> Iterator[IO[Any]]:
    """An open file (``"w"`` text or ``"wb"`` bytes) whose content appears under ``path`` only
    once it is complete: see :func:`atomic_path`."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write mode {mode!r}: expected 'w' or 'wb'")
    with atomic_path(path, what) as tmp:
        kw: dict[str, Any] = {} if mode == "wb" else {"encoding": encoding, "newline": newline}
        with open(tmp, mode, **kw) as f:
            yield f


def write_text(path: str | os.PathLike[str], text: str, what: str = "--out") -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_write(path, "w", what) as f:
        f.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike[str], data: bytes, what: str = "--out") -> Path:
    """Write ``data`` to ``path`` atomically."""
    with atomic_write(path, "wb", what) as f:
        f.write(data)
    return Path(path)


def append_line(fd: int, line: str, what: str) -> None:
    """Append ``line`` to a file opened ``O_APPEND`` in one write, or nothing: a write that
    fails part-way (disk full) is cut back to the file's old size and raised as a
    :class:`DdlcError` naming ``what``, so an append-only file only ever holds whole lines."""
    data = line.encode("utf-8")
    start = os.fstat(fd).st_size
    try:
        if os.write(fd, data) != len(data):
            raise OSError(28, "No space left on device")  # a short write: the disk filled up
    except OSError as e:
        try:
            os.ftruncate(fd, start)
        except OSError:
            pass
        raise DdlcError(f"cannot append to {_shown(what)}: {_why(e)}") from None


def _mode(target: Path) -> int:
    """The permissions the output gets: the replaced file's, else the umask's default
    (``mkstemp`` makes its files private)."""
    try:
        return stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        mask = os.umask(0o022)
        os.umask(mask)
        return 0o666 & ~mask


def _fsync(path: Path) -> None:
    with open(path, "rb+") as f:
        os.fsync(f.fileno())


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems cannot sync a folder; the rename is done either way
    finally:
        os.close(fd)


def input_file(path: str | os.PathLike[str], what: str = "file") -> Path:
    """``path`` if it is an existing regular file; a :class:`DdlcError` otherwise (a FIFO would
    block, a device such as ``/dev/zero`` never end, a folder is not a file)."""
    p = Path(path)
    shown = _shown(p)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise DdlcError(f"no such {what}: {shown}") from None
    except ValueError as e:  # an embedded NUL byte
        raise DdlcError(f"cannot read {what} {shown}: {e}") from None
    except OSError as e:
        raise DdlcError(f"cannot read {what} {shown}: {_why(e)}") from None
    if stat.S_ISDIR(st.st_mode):
        raise DdlcError(f"{shown} is a folder, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        raise DdlcError(f"{shown} is not a regular file (a FIFO, device or socket); only regular "
                        f"files are read as {what}s")
    return p


def is_regular(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is an existing regular file (checked without opening it)."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def confined(path: str | os.PathLike[str], roots: Iterable[str | os.PathLike[str] | None]) -> bool:
    """Whether ``path`` is a regular file inside one of the folders ``roots`` (links resolved):
    what a file named by data (a log's lawset or world) must be before it is opened."""
    if not is_regular(path):
        return False
    try:
        real = Path(path).resolve()
        return any(real.is_relative_to(Path(r).resolve()) for r in roots if r is not None)
    except (OSError, ValueError, RuntimeError):
        return False


def file_sha256(path: str | os.PathLike[str], max_bytes: int = 64 * 2**20) -> str | None:
    """The sha256 of a regular file's bytes (``None`` if it cannot be read or is larger than
    ``max_bytes``): compared with a logged hash before the file is parsed."""
    import hashlib

    if not is_regular(path):
        return None
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            n = 0
            while chunk := f.read(1 << 20):
                n += len(chunk)
                if n > max_bytes:
                    return None
                h.update(chunk)
    except OSError:
        return None
    return h.hexdigest()


def safe_name(text: str, max_len: int = 120) -> str:
    """A file-name component from ``text`` (data, not a path the user typed): characters other
    than letters, digits and ``._+=,@-`` become ``_``, no ``..``, no leading dot, at most
    ``max_len`` characters (a long name keeps its start and gets a hash of the whole)."""
    name = re.sub(_UNSAFE, "_", text)
    while ".." in name:
        name = name.replace("..", "_")
    name = name.lstrip(".") or "_"
    if len(name) > max_len:
        import hashlib

        digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:12]
        name = name[: max_len - 13] + "-" + digest
    return name


__all__ = [
    "NAME_MAX",
    "atomic_path",
    "atomic_write",
    "check_output",
    "confined",
    "describe_os_error",
    "file_sha256",
    "is_regular",
    "input_file",
    "safe_name",
    "write_bytes",
    "write_text",
]
