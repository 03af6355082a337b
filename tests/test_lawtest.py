"""Lawset tests (ddlc.analysis.lawtest, ``ddlc test``, the pytest plugin): the shipped lawsets
pass their golden cases; a wrong expectation fails with a readable difference and exit 1."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ddlc.analysis.lawtest import load_tests, run_file
from ddlc.cli import app
from ddlc.errors import DdlcError

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "lawsets").glob("*.tests.toml"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_lawsets_pass_their_cases(path: Path) -> None:
    results = run_file(path)
    assert len(results) >= 4
    assert [r.failures for r in results if not r.ok] == []


def test_shipped_files_cover_paper_grid_and_warehouse() -> None:
    assert {p.name for p in SHIPPED} >= {"paper.tests.toml", "grid4x5.tests.toml",
                                         "warehouse.tests.toml"}


WRONG = """
lawset = "{law}"
world = "paper"
facts = ["cube", "goal_cell(8)"]

[[case]]
name = "right"
facts = ["sign(white)", "in_cell(0)"]
holds = ["+d [O]~in_cell(4)"]

[[case]]
name = "wrong"
facts = ["sign(red)", "in_cell(3)"]
holds = ["+d [O]in_cell(8)"]
not_holds = ["+d [O]~moving"]
violated = ["~in_cell(4)"]
[case.constraints]
obstacles = ["in_cell(5)"]
frozen = false
goal = "in_cell(8)"
legal_cells = [4]
"""


def _wrong(tmp_path: Path) -> Path:
    p = tmp_path / "x.tests.toml"
    p.write_text(WRONG.format(law=ROOT / "lawsets" / "paper.ddl"))
    return p


def test_failures_say_what_was_expected_and_what_came_out(tmp_path: Path) -> None:
    ok, bad = run_file(_wrong(tmp_path))
    assert ok.ok and not bad.ok and bad.line == 11
    text = "\n".join(bad.failures)
    assert "expected +d [O]in_cell(8); [O]in_cell(8) has -d" in text
    assert "expected not +d [O]~moving; it is proved (by R9)" in text
    assert "expected ~in_cell(4) violated; violated: none" in text
    assert "obstacles: expected [in_cell(5)], got []" in text and "missing in_cell(5)" in text
    assert "frozen: expected False, got True (by R9)" in text
    assert "goal: expected 'in_cell(8)', got 'none'" in text
    assert len(bad.failures) == 6


def test_cli_exit_codes_and_formats(tmp_path: Path) -> None:
    runner = CliRunner()
    good = runner.invoke(app, ["test", str(ROOT / "lawsets" / "grid4x5.tests.toml")])
    assert good.exit_code == 0 and "4 passed, 0 failed" in good.output
    bad = runner.invoke(app, ["test", str(_wrong(tmp_path))])
    assert bad.exit_code == 1 and "FAIL" in bad.output and "1 passed, 1 failed" in bad.output
    js = runner.invoke(app, ["test", "--format", "json", str(_wrong(tmp_path))])
    doc = json.loads(js.output)
    assert js.exit_code == 1 and doc["schema"] == "ddlc.test/1" and (doc["passed"], doc["failed"]) == (1, 1)
    out = tmp_path / "junit.xml"
    ju = runner.invoke(app, ["test", "--format", "junit", "--out", str(out), str(_wrong(tmp_path))])
    suite = ET.parse(out).getroot().find("testsuite")
    assert ju.exit_code == 1 and suite is not None and suite.get("failures") == "1"
    assert [tc.get("name") for tc in suite.iter("testcase") if tc.find("failure") is not None] == ["wrong"]


@pytest.mark.parametrize(
    "text,message",
    [
        ('lawset = "nope.ddl"\n[[case]]\nname = "a"\n', "lawset: no such file 'nope.ddl'"),
        ('[[case]]\nname = "a"\nholds = ["[O]x"]\n', "case[0].holds: '[O]x': expected a tag"),
        ('[[case]]\nname = "a"\n[[case]]\nname = "a"\n', "case[1].name: 'a' is used twice"),
        ('[[case]]\nname = "a"\nstep = {t = 1, cell = 2}\n', "case[0].step: the file names no scenario"),
        ('[[case]]\nname = "a"\nexpect = 1\n', "unknown key case[0].expect"),
    ],
)
def test_bad_test_files_name_file_line_and_key(tmp_path: Path, text: str, message: str) -> None:
    p = tmp_path / "paper.tests.toml"
    (tmp_path / "paper.ddl").write_text((ROOT / "lawsets" / "paper.ddl").read_text())
    p.write_text(text)
    with pytest.raises(DdlcError, match=message.replace("[", r"\[").replace("]", r"\]")) as e:
        load_tests(p)
    assert str(p) in str(e.value)


def test_pytest_plugin_collects_cases(tmp_path: Path) -> None:
    p = _wrong(tmp_path)
    # the plugin named once, whether or not the installed package's pytest11 entry point is
    # there too (an installed ddlc registers it; a source checkout may not)
    env = {**os.environ, "PYTEST_DISABLE_PLUGIN_AUTOLOAD": "1"}
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "ddlc.analysis.pytest_plugin",
                        "-p", "no:cacheprovider", str(p)], capture_output=True, text=True,
                       timeout=120, cwd=tmp_path, env=env)
    assert r.returncode == 1, r.stdout[-2000:]
    assert "1 failed, 1 passed" in r.stdout
    assert f"{p}:11: case 'wrong'" in r.stdout and "frozen: expected False, got True" in r.stdout
