"""Golden tests: ``ddlc check`` output for lawsets with known problems.

Each ``tests/golden/NAME.ddl`` has ``NAME.out`` holding the command, its exit code and its
output.  Re-record after an intended change with ``pytest tests/test_golden_diagnostics.py
--update-golden`` and review with ``git diff``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ddlc.cli import app

GOLDEN = Path(__file__).parent / "golden"
CASES = sorted(p.stem for p in GOLDEN.glob("*.ddl") if not p.stem.endswith("_child"))


def run_check(name: str, *extra: str) -> str:
    old = os.getcwd()
    os.chdir(GOLDEN)
    try:
        args = ["check", f"{name}.ddl", *extra]
        result = CliRunner().invoke(app, args)
    finally:
        os.chdir(old)
    return f"$ ddlc {' '.join(args)}\nexit {result.exit_code}\n{result.output}"


@pytest.mark.parametrize("name", CASES)
def test_golden(name, update_golden):
    got = run_check(name)
    expected_file = GOLDEN / f"{name}.out"
    if update_golden or not expected_file.exists():
        expected_file.write_text(got)
        if not update_golden:
            pytest.fail(f"recorded new golden file {expected_file.name}; review it and rerun")
    assert got == expected_file.read_text()


def test_golden_json(update_golden):
    got = run_check("syntax_unknown_cycle", "--format", "json")
    expected_file = GOLDEN / "syntax_unknown_cycle.json.out"
    if update_golden or not expected_file.exists():
        expected_file.write_text(got)
    assert got == expected_file.read_text()


def test_done_when_three_diagnostics_in_one_run():
    out = run_check("syntax_unknown_cycle")
    assert "exit 1" in out
    assert "syntax_unknown_cycle.ddl:4:4: error[E001]" in out
    assert "syntax_unknown_cycle.ddl:5:6: error[E102]: superiority names unknown rule 'R9'" in out
    assert "error[E103]: superiority is cyclic: R1 > R2 > R1" in out
