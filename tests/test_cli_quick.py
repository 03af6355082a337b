"""``ddlc reason`` without typer (issue 25, start-up): ddlc/cli/params.py reads a plain command
line from the table typer's command is built from.  Whatever it takes, typer must read the same
way; whatever it leaves, typer runs; both runs print the same bytes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ddlc.cli.params import Param, parse, signature
from ddlc.cli.reasoning import REASON, quick

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def typer_reads(argv: list[str], params: tuple[Param, ...] = REASON) -> tuple[int, dict[str, Any] | None]:
    """The exit code of a typer command built from ``params`` on ``argv``, and the values its
    body received (the command line's reading by typer and click)."""
    import typer
    from typer.testing import CliRunner

    import ddlc.cli.apps  # noqa: F401  (its option coercion, as the real app has it)

    got: dict[str, Any] = {}

    def body(**kwargs: Any) -> None:
        got.update(kwargs)

    body.__signature__ = signature(params)  # type: ignore[attr-defined]
    body.__annotations__ = {p.name: p.annotation for p in params}
    app = typer.Typer()
    app.command()(body)
    result = CliRunner().invoke(app, argv)
    return result.exit_code, (got if result.exit_code == 0 else None)


def plain(values: dict[str, Any]) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


WORDS = ["lawsets/paper.ddl", "p.ddl", "-", "--", "", "cube", "sign(red)", "~in_cell(4)", "a=b",
         "blocking", "propagation", "maybe", "reachable", "all", "json", "csv", "table",
         "native", "clingo", "-x", "-fcube", "-f=cube", "--fact=cube", "--fact=", "--all=1",
         "--format=json", "--ambiguity=maybe", "--help", "--bogus", "--facts", "--amend"]
FLAGS = [f for p in REASON for f in p.flags]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(WORDS + FLAGS + FLAGS), max_size=9))
def test_what_the_quick_parser_takes_typer_reads_the_same(argv: list[str]) -> None:
    mine = parse(argv, REASON)
    if mine is None:
        return  # typer reads it (and may refuse it)
    code, theirs = typer_reads(argv)
    assert code == 0, argv
    assert plain(theirs) == mine, argv


@pytest.mark.parametrize("argv", [
    ["lawsets/paper.ddl"],
    ["lawsets/paper.ddl", "--fact", "cube", "-f", "sign(red)", "--all"],
    ["--fact=cube", "lawsets/paper.ddl", "--format", "json", "--modal", "all"],
    ["-", "--facts", "facts.txt", "--ambiguity", "propagation", "--well-founded", "--undecided"],
    ["lawsets/paper.ddl", "--amend", "lawsets/paper-r11.ddl", "--amend", "x.ddl", "--json"],
    ["lawsets/paper.ddl", "--engine", "clingo", "--no-team-defeat", "--format=csv"],
    ["--", "-odd-name.ddl"],
])
def test_the_command_lines_users_type_run_without_typer(argv: list[str]) -> None:
    """The quick path is not so careful that it never runs: these are read, and as typer reads them."""
    mine = parse(argv, REASON)
    assert mine is not None, argv
    code, theirs = typer_reads(argv)
    assert code == 0 and plain(theirs) == mine


@pytest.mark.parametrize("argv", [[], ["--help"], ["a.ddl", "b.ddl"], ["a.ddl", "--fact"],
                                  ["a.ddl", "--ambiguity", "maybe"], ["a.ddl", "--all=yes"],
                                  ["a.ddl", "--engine", "nosuch"], ["a.ddl", "-fcube"]])
def test_what_typer_must_judge_is_left_to_typer(argv: list[str]) -> None:
    assert quick(argv) is None


_RUN = (
    "import atexit, json, sys\n"
    "atexit.register(lambda: print(json.dumps(sorted(sys.modules)), file=sys.stderr))\n"
    "argv, via_typer = json.loads(sys.argv[1])\n"
    "sys.argv = ['ddlc', 'reason', *argv]\n"
    "import ddlc.cli\n"
    "if via_typer:\n"
    "    ddlc.cli.QUICK_COMMANDS.clear()\n"
    "from ddlc.__main__ import main\n"
    "main()\n"
)


def run(argv: list[str], via_typer: bool, stdin: str = "") -> tuple[int, str, str, set[str]]:
    """``ddlc reason ARGV`` in a fresh process (``via_typer``: with the quick path off): exit
    code, stdout, stderr and the modules it imported."""
    p = subprocess.run([sys.executable, "-c", _RUN, json.dumps([argv, via_typer])], input=stdin,
                       capture_output=True, text=True, cwd=ROOT, env=ENV, timeout=120)
    *err, mods = p.stderr.splitlines()
    return p.returncode, p.stdout, "\n".join(err), set(json.loads(mods))


@pytest.mark.parametrize(("argv", "stdin"), [
    (["lawsets/paper.ddl", "--fact", "cube"], ""),
    (["lawsets/paper.ddl", "-f", "cube", "--fact=sign(red)", "--all", "--format", "json"], ""),
    (["lawsets/paper.ddl", "--amend", "lawsets/paper-r11.ddl", "--format", "csv", "--modal", "all"], ""),
    (["-", "--all", "--ambiguity", "propagation"], ">> a\nr1: a => b\nr2: a => ~b\n"),
    (["lawsets/paper.ddl", "--fact", "no_such_atom"], ""),         # a warning on stderr
    (["lawsets/no_such_file.ddl"], ""),                              # an error, exit 1
    (["lawsets/paper.ddl", "--fact", "in_cell("], ""),              # a fact that does not parse
    (["lawsets/paper.ddl", "--json", "--format", "csv"], ""),       # options that contradict
])
def test_quick_and_typer_print_the_same(argv: list[str], stdin: str) -> None:
    quick_run = run(argv, via_typer=False, stdin=stdin)
    typer_run = run(argv, via_typer=True, stdin=stdin)
    assert quick_run[:3] == typer_run[:3]
    assert "typer" not in quick_run[3] and "typer" in typer_run[3]
    assert quick_run[1] or quick_run[2]  # something was said
