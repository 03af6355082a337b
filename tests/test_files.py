"""ddlc.files (issue 26, items 3-5): atomic outputs, regular-file inputs, names safe from data."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from ddlc.errors import DdlcError
from ddlc.files import atomic_path, atomic_write, input_file, safe_name, write_text


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_atomic_write_replaces_only_when_complete(tmp_path: Path) -> None:
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError):
        with atomic_write(target) as f:
            f.write("half")
            raise RuntimeError("killed mid-write")
    assert target.read_text() == "old\n" and _leftovers(tmp_path) == ["out.csv"]
    write_text(target, "new\n")
    assert target.read_text() == "new\n" and _leftovers(tmp_path) == ["out.csv"]


def test_new_file_gets_the_umask_mode_not_mkstemps_private_one(tmp_path: Path) -> None:
    mask = os.umask(0o022)
    try:
        write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(mask)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_dev_full_and_other_devices_are_refused_before_writing() -> None:
    for dev in ("/dev/full", "/dev/null"):
        with pytest.raises(DdlcError, match="not a regular file"):
            write_text(dev, "x")


def test_folder_missing_parent_and_long_name_are_clean_errors(tmp_path: Path) -> None:
    with pytest.raises(DdlcError, match="is a folder"):
        write_text(tmp_path, "x")
    with pytest.raises(DdlcError, match="does not exist"):
        write_text(tmp_path / "no" / "x.txt", "x")
    with pytest.raises(DdlcError, match="longer than 255"):
        write_text(tmp_path / ("n" * 300), "x")


def _fill_disk(target: str) -> None:  # pragma: no cover - runs in a child process
    resource.setrlimit(resource.RLIMIT_FSIZE, (1000, 1000))
    import signal

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes past the limit fail with EFBIG
    write_text(target, "x" * 100_000)


def test_a_write_error_leaves_nothing_under_the_final_name(tmp_path: Path) -> None:
    target = tmp_path / "big.txt"
    code = f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); " \
           f"from test_files import _fill_disk; _fill_disk({str(target)!r})"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode != 0
    assert "DdlcError" in p.stderr and "write failed" in p.stderr, p.stderr
    assert _leftovers(tmp_path) == []


def test_atomic_path_for_libraries_that_write_by_name(tmp_path: Path) -> None:
    target = tmp_path / "fig.bin"
    with atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp != target
        tmp.write_bytes(b"\x89PNG")
        assert not target.exists()
    assert target.read_bytes() == b"\x89PNG" and _leftovers(tmp_path) == ["fig.bin"]


def test_input_file_refuses_fifos_devices_and_folders(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for bad in (fifo, Path("/dev/zero"), tmp_path):
        with pytest.raises(DdlcError, match="regular file|folder"):
            input_file(bad, "episode log")
    with pytest.raises(DdlcError, match="no such episode log"):
        input_file(tmp_path / "missing.jsonl", "episode log")
    f = tmp_path / "ok.jsonl"
    f.write_text("")
    assert input_file(f) == f


@pytest.mark.parametrize("text", ["../../../../X", "a/b\\c", "..", ".hidden", "x" * 400, "\x00nul",
                                  "ok-name_1.toml"])
def test_safe_name_has_no_separators_or_parent_steps(text: str) -> None:
    name = safe_name(text)
    assert "/" not in name and "\\" not in name and ".." not in name and "\x00" not in name
    assert not name.startswith(".") and 0 < len(name) <= 120
    if text == "ok-name_1.toml":
        assert name == text  # a clean name is kept as it is
    assert safe_name("x" * 400) != safe_name("x" * 399)  # long names stay distinct
