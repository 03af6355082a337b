"""The language commands end to end: exit codes, fmt, inputs, dump."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from ddlc.cli import app

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()


def test_check_bundled_default_is_clean():
    r = runner.invoke(app, ["check"])
    assert r.exit_code == 0, r.output
    assert "paper.ddl: ok" in r.output and "paper-r11.ddl: ok" in r.output


def test_check_exit_codes(tmp_path):
    bad = tmp_path / "bad.ddl"
    bad.write_text("R1: a =>\n")
    assert runner.invoke(app, ["check", str(bad)]).exit_code == 1
    assert runner.invoke(app, ["check", "--format", "yaml", str(bad)]).exit_code == 2
    assert runner.invoke(app, ["check", "--allow", "W999", str(bad)]).exit_code == 2
    warn = tmp_path / "warn.ddl"
    warn.write_text("R1: ghost => b\n")
    assert runner.invoke(app, ["check", str(warn)]).exit_code == 0
    assert runner.invoke(app, ["check", "--werror", str(warn)]).exit_code == 1
    r = runner.invoke(app, ["check", "--allow", "W202", "--werror", str(warn)])
    assert r.exit_code == 0 and "W202" not in r.output


def test_check_missing_file_and_binary(tmp_path):
    r = runner.invoke(app, ["check", str(tmp_path / "nope.ddl")])
    assert r.exit_code == 1 and "E002" in r.output and "no such lawset file" in r.output
    b = tmp_path / "bin.ddl"
    b.write_bytes(b"R1: a => b\n\xff\xfe\x00junk")
    r = runner.invoke(app, ["check", str(b)])
    assert r.exit_code == 1 and "not UTF-8" in r.output and "bin.ddl:2:1" in r.output


def test_fmt_rewrites_canonically_and_keeps_comments(tmp_path):
    p = tmp_path / "x.ddl"
    p.write_text("# head\nR1 :a,¬b ⇒[O] c ⊗ d.   # keep me\nR2 < R1\n\n\n>>  e\n")
    assert runner.invoke(app, ["fmt", "--check", str(p)]).exit_code == 1
    assert runner.invoke(app, ["fmt", str(p)]).exit_code == 0
    assert p.read_text() == "# head\nR1: a, ~b => [O] c (x) d  # keep me\nR1 > R2\n\n>> e\n"
    assert runner.invoke(app, ["fmt", "--check", str(p)]).exit_code == 0


def test_fmt_refuses_file_with_syntax_errors_and_leaves_it(tmp_path):
    p = tmp_path / "x.ddl"
    original = "R1: a => b\nR2 a\n"
    p.write_text(original)
    r = runner.invoke(app, ["fmt", str(p)])
    assert r.exit_code == 1 and p.read_text() == original


def test_fmt_check_on_shipped_lawsets():
    files = [str(p) for p in sorted((ROOT / "lawsets").glob("*.ddl"))]
    assert runner.invoke(app, ["fmt", "--check", *files]).exit_code == 0


def test_inputs_lists_perception_atoms():
    r = runner.invoke(app, ["inputs", str(ROOT / "lawsets" / "paper.ddl"), "--json"])
    assert r.exit_code == 0
    data = json.loads(r.output)
    by = {row["signature"]: row for row in data["inputs"]}
    assert set(by) == {"cube/0", "sign/1", "in_cell/1", "occupies/1", "visited/1", "goal_cell/1",
                       "start_cell/1"}
    assert by["occupies/1"]["read_by"] == ["R5b"] and by["in_cell/1"]["read_by"] == ["R10"]
    assert by["sign/1"]["ground_atoms"] == 4


def test_dump_ground_stage():
    r = runner.invoke(app, ["dump", str(ROOT / "lawsets" / "paper.ddl")])
    assert r.exit_code == 0
    assert "R5b[Y=3]: occupies(3), yellow_cell(3) => in_yellow_cell" in r.output
    assert "R4 > R2" in r.output


def test_console_script_never_prints_a_traceback(tmp_path):
    exe = shutil.which("ddlc")
    cmd = [exe] if exe else [sys.executable, "-m", "ddlc"]
    p = tmp_path / "x.ddl"
    p.write_bytes(b"\x00\x01\x02 R1 > > \n@@@\n" * 50)
    r = subprocess.run([*cmd, "check", str(p)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 1
    assert "Traceback" not in r.stdout + r.stderr
