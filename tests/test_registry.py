"""The registry helper and the CLI's output-path checks."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ddlc.cli.paths import out_dir, out_file
from ddlc.errors import DdlcError
from ddlc.registry import Registry


def test_register_get_create_and_names_sorted() -> None:
    reg: Registry = Registry("widget")
    reg.register("b", lambda x: ("b", x), help="the b")

    @reg.register("a")
    def make_a(x: int) -> tuple[str, int]:
        return ("a", x)

    assert reg.names() == ["a", "b"]
    assert reg.create("a", 3) == ("a", 3)
    assert reg.entry("b").help == "the b" and reg.entry("b").origin == "built-in"
    assert "a" in reg and "c" not in reg


def test_unknown_name_is_a_user_error_with_did_you_mean() -> None:
    reg: Registry = Registry("engine")
    reg.register("native", object())
    reg.register("clingo", object())
    msg = r"unknown engine 'clingoo' \(did you mean 'clingo'\?\); known: clingo, native"
    with pytest.raises(DdlcError, match=msg):
        reg.get("clingoo")


def test_registering_a_different_object_twice_is_refused() -> None:
    reg: Registry = Registry("model")
    reg.register("m", 1)
    with pytest.raises(ValueError, match="twice"):
        reg.register("m", 2)


def test_out_dir_creates_missing_parents_and_refuses_files(tmp_path: Path) -> None:
    assert out_dir(tmp_path / "a" / "b").is_dir()
    f = tmp_path / "file"
    f.write_text("keep me")
    with pytest.raises(DdlcError, match="is a file"):
        out_dir(f)
    assert f.read_text() == "keep me"
    with pytest.raises(DdlcError, match="cannot create"):
        out_dir(f / "sub")


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_out_dir_refuses_unwritable(tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    with pytest.raises(DdlcError, match="not writable|cannot create"):
        out_dir(ro / "x")


def test_out_file_needs_an_existing_parent(tmp_path: Path) -> None:
    assert out_file(tmp_path / "x.csv") == tmp_path / "x.csv"
    with pytest.raises(DdlcError, match="does not exist"):
        out_file(tmp_path / "missing" / "x.csv")
    with pytest.raises(DdlcError, match="is a folder"):
        out_file(tmp_path)
