"""The grammar's parser kept between processes (ddlc.lang.parser_cache): a loaded parser parses
as a built one, and a damaged, foreign or unwritable cache never changes a result."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from lark import Lark

from ddlc.lang import parser_cache
from ddlc.resources import data_path

GRAMMAR = data_path("grammars", "ddl.lark").read_text(encoding="utf-8") + "\nquery: body_elem\n"
OPTIONS = {"parser": "lalr", "start": ["line", "query"], "propagate_positions": True,
           "maybe_placeholders": False}
LINES = ["R5b: occupies(Y), yellow_cell(Y) => in_yellow_cell", "@name x", "domain cell = 0..8",
         "R2: cube => [O] ~in_cell(4)  # a comment", "r1 < r2"]


def _trees(p: Lark) -> list[str]:
    def walk(t: object) -> str:
        if hasattr(t, "children"):
            m = t.meta  # type: ignore[attr-defined]
            inner = " ".join(walk(c) for c in t.children)  # type: ignore[attr-defined]
            return f"({t.data} {m.line}:{m.column}-{m.end_column} {inner})"  # type: ignore[attr-defined]
        return f"{t.type}:{t!s}@{t.line}:{t.column}"  # type: ignore[attr-defined]

    return [walk(p.parse(line, start="line")) for line in LINES]


def test_a_loaded_parser_parses_as_a_built_one(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DDLC_CACHE_DIR", str(tmp_path))
    built = parser_cache.load_or_build(GRAMMAR, OPTIONS)  # nothing there: built, then saved
    path = parser_cache.cache_file(GRAMMAR, OPTIONS)
    assert path is not None and path.parent == tmp_path and path.is_file()
    inode = path.stat().st_ino
    loaded = parser_cache.load_or_build(GRAMMAR, OPTIONS)
    assert path.stat().st_ino == inode  # read, not written again
    assert _trees(loaded) == _trees(built) == _trees(Lark(GRAMMAR, **OPTIONS))
    assert sorted(loaded.options.start) == ["line", "query"]
    # another grammar or other options: another file
    assert parser_cache.cache_file(GRAMMAR + "\n", OPTIONS) != path
    assert parser_cache.cache_file(GRAMMAR, {**OPTIONS, "propagate_positions": False}) != path


def test_a_damaged_or_foreign_file_is_rebuilt(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DDLC_CACHE_DIR", str(tmp_path))
    parser_cache.load_or_build(GRAMMAR, OPTIONS)
    path = parser_cache.cache_file(GRAMMAR, OPTIONS)
    assert path is not None
    good = path.read_bytes()
    path.write_bytes(good[: len(good) // 3])  # truncated
    assert _trees(parser_cache.load_or_build(GRAMMAR, OPTIONS)) == _trees(Lark(GRAMMAR, **OPTIONS))
    with open(path, "rb") as f:  # saved whole again
        assert _trees(Lark.load(f)) == _trees(Lark(GRAMMAR, **OPTIONS))
    os.chmod(path, 0o666)  # writable by anyone: a pickle from it is not loaded
    assert not parser_cache._trusted(path)
    inode = path.stat().st_ino
    parser_cache.load_or_build(GRAMMAR, OPTIONS)
    assert path.stat().st_ino != inode and parser_cache._trusted(path)  # replaced by its own
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary file left


def test_no_cache_folder_means_no_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "a-file").write_text("x", encoding="utf-8")
    monkeypatch.setenv("DDLC_CACHE_DIR", str(tmp_path / "a-file" / "sub"))  # cannot be made
    assert _trees(parser_cache.load_or_build(GRAMMAR, OPTIONS)) == _trees(Lark(GRAMMAR, **OPTIONS))
    monkeypatch.setenv("DDLC_CACHE_DIR", "")  # off
    assert parser_cache.cache_dir() is None and parser_cache.cache_file(GRAMMAR, OPTIONS) is None
    monkeypatch.delenv("DDLC_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert parser_cache.cache_dir() == tmp_path / "xdg" / "ddlc"


def test_ddlc_check_says_the_same_with_and_without_the_cache(tmp_path: Path) -> None:
    """End to end: diagnostics (expected tokens included) are the same whether the parser was
    built (cache off), built and saved (first run), or loaded (second run)."""
    law = tmp_path / "l.ddl"
    law.write_text("domain d = 1..3\ninput q(d)\n@name x\nr1: q(X) => [O] p(X)\nr2: q( => z\n"
                   "r3: => \n", encoding="utf-8")
    outs = []
    for cache in ("", str(tmp_path / "cache"), str(tmp_path / "cache")):
        env = dict(os.environ, DDLC_CACHE_DIR=cache)
        p = subprocess.run([sys.executable, "-m", "ddlc", "check", str(law)], capture_output=True,
                           text=True, env=env, cwd=tmp_path)
        outs.append((p.returncode, p.stdout, p.stderr))
    assert outs[0] == outs[1] == outs[2]
    assert outs[0][0] == 1 and "E001" in outs[0][1] + outs[0][2]
    assert len(list((tmp_path / "cache").iterdir())) == 1
