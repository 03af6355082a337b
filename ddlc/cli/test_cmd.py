"""``ddlc test``: run a lawset's golden cases (``NAME.tests.toml``, ``ddlc.analysis.lawtest``)."""

from __future__ import annotations

import json
import sys
from enum import Enum
from pathlib import Path

import typer

from ddlc.cli.app import app


class TestFormat(str, Enum):
    table = "table"
    json = "json"
    junit = "junit"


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
    from ddlc.analysis.lawtest import run_file, to_json, to_junit
    from ddlc.resources import data_dir

    paths = list(files or sorted(data_dir("lawsets").glob("*.tests.toml")))
    results = [r for p in paths for r in run_file(p, engine=engine)]
    failed = [r for r in results if not r.ok]
    stream = sys.stdout if out is None or str(out) == "-" else open(out, "w", encoding="utf-8")  # noqa: SIM115
    try:
        if fmt is TestFormat.junit:
            stream.write(to_junit(results) + "\n")
        elif fmt is TestFormat.json:  # the document names its schema (ddlc.test/1)
            stream.write(json.dumps(to_json(results), indent=2) + "\n")
        else:
            for r in results:
                where = f"{r.file}:{r.line}" if r.line else r.file
                stream.write(f"{'PASS' if r.ok else 'FAIL'}  {where}  {r.name}\n")
                for f in r.failures:
                    stream.write(f"      - {f}\n")
            stream.write(f"{len(results) - len(failed)} passed, {len(failed)} failed"
                         f" ({len(paths)} file{'s' if len(paths) != 1 else ''})\n")
    finally:
        if stream is not sys.stdout:
            stream.close()
    raise typer.Exit(1 if failed else 0)
