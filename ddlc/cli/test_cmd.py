"""``ddlc test``: run a lawset's golden cases (``NAME.tests.toml``, ``ddlc.analysis.lawtest``)."""

from __future__ import annotations

import json
import sys
from enum import Enum
from pathlib import Path

import typer

from ddlc.cli.apps import app


class TestFormat(str, Enum):
    table = "table"
    json = "json"
    junit = "junit"


def _report(fmt: TestFormat, results: list, failed: list, n_files: int) -> str:
    """The report text: JUnit XML, JSON (``ddlc.test/1``) or one line per case."""
    from ddlc.analysis.lawtest import to_json, to_junit

    if fmt is TestFormat.junit:
        return to_junit(results) + "\n"
    if fmt is TestFormat.json:  # the document names its schema (ddlc.test/1)
        return json.dumps(to_json(results), indent=2) + "\n"
    lines = []
    for r in results:
        where = f"{r.file}:{r.line}" if r.line else r.file
        lines.append(f"{'PASS' if r.ok else 'FAIL'}  {where}  {r.name}")
        lines.extend(f"      - {f}" for f in r.failures)
    lines.append(f"{len(results) - len(failed)} passed, {len(failed)} failed"
                 f" ({n_files} file{'s' if n_files != 1 else ''})")
    return "\n".join(lines) + "\n"


@app.command("test")
def test_cmd(
    files: list[Path] = typer.Argument(
        None, help="Test files (default: every shipped lawsets/*.tests.toml)."),
    fmt: TestFormat = typer.Option(TestFormat.table, "--format", help="Output: table, json or junit (XML)."),
    out: Path = typer.Option(None, "--out", "-o", help="Write the report to this file ('-': stdout)."),
    engine: str = typer.Option(None, "--engine", help="Reasoning engine (default: the file's, else native)."),
) -> None:
    """Run golden cases of lawsets: facts (or a scenario step) -> expected conclusions,
    constraints and verdicts; each failure prints what was expected and what came out.

    Exit code 0 when every case passes, 1 when one fails (or a file is bad), 2 on misuse.
    """
    from ddlc.analysis.lawtest import run_file
    from ddlc.resources import data_dir

    if out is not None and str(out) != "-":
        from ddlc.files import check_output

        check_output(out, "--out")  # before the cases run: a device, a folder, a missing folder
    paths = list(files or sorted(data_dir("lawsets").glob("*.tests.toml")))
    results = [r for p in paths for r in run_file(p, engine=engine)]
    failed = [r for r in results if not r.ok]
    text = _report(fmt, results, failed, len(paths))
    if out is None or str(out) == "-":
        sys.stdout.write(text)
    else:
        from ddlc.files import write_text  # atomic: nothing under --out unless complete

        write_text(out, text, "--out")
    raise typer.Exit(1 if failed else 0)
