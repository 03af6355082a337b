"""Start-up (issue 25, item 2): a command imports only what it runs.  Behaviour, not timing:
``python -X importtime`` lists every module a process imported; the heavy ones must be absent."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
HEAVY = ("numpy", "torch", "mujoco", "matplotlib", "pyarrow", "shapely", "gymnasium")


def imported(*argv: str, full: bool = False) -> tuple[set[str], subprocess.CompletedProcess[str]]:
    """The top-level modules (``full``: the dotted names) ``python -X importtime ARGV``
    imported, and the process."""
    p = subprocess.run([sys.executable, "-X", "importtime", *argv], capture_output=True, text=True,
                       cwd=ROOT, env=ENV, timeout=120)
    mods = set()
    for line in p.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            name = line.rsplit("|", 1)[1].strip()
            mods.add(name if full else name.split(".")[0])
    return mods, p


def test_version_imports_neither_the_cli_framework_nor_any_heavy_module() -> None:
    mods, p = imported("-m", "ddlc", "--version")
    assert p.returncode == 0 and p.stdout.startswith("ddlc ")
    assert "ddlc" in mods  # the measurement works
    for m in (*HEAVY, "typer", "rich", "pydantic", "lark", "clingo"):
        assert m not in mods, f"ddlc --version imports {m}"


def test_building_the_command_line_imports_no_heavy_module() -> None:
    """Every command module loads (``ddlc.cli.app``) without the planner, engines or plots."""
    mods, p = imported("-c", "from ddlc.cli import app")
    assert p.returncode == 0, p.stderr
    assert "typer" in mods
    for m in (*HEAVY, "lark", "clingo"):
        assert m not in mods, f"importing the command line imports {m}"


@pytest.mark.parametrize("argv", [["reason", "lawsets/paper.ddl", "--fact", "cube"],
                                  ["check", "lawsets/paper.ddl"], ["engines"]])
def test_language_commands_never_load_the_simulator_plots_or_arrow(argv: list[str]) -> None:
    mods, p = imported("-m", "ddlc", *argv)
    assert p.returncode == 0, p.stderr
    for m in ("torch", "mujoco", "matplotlib", "pyarrow", "shapely", "gymnasium"):
        assert m not in mods, f"ddlc {' '.join(argv)} imports {m}"


@pytest.mark.parametrize("extra", [[], ["--all", "--format", "json"], ["--all", "--modal", "all",
                                                                         "--format", "csv"]])
def test_reason_imports_neither_numpy_nor_the_cli_framework(extra: list[str]) -> None:
    """Issue 25 item 1: ``ddlc reason`` on a lawset runs the native engine on plain arrays (numpy
    only accelerates builds of 2^16 elements and more), and a plain command line runs without
    typer (ddlc/cli/params.py reads it from the table typer's command is built from)."""
    mods, p = imported("-m", "ddlc", "reason", "lawsets/paper.ddl", "--fact", "cube", "--fact",
                       "sign(red)", "--ambiguity", "propagation", "--amend", "lawsets/paper-r11.ddl",
                       *extra)
    assert p.returncode == 0, p.stderr
    assert "[O]~off_grid" in p.stdout  # R1 (stay on the grid) in every format
    assert "ddlc" in mods  # the measurement works
    for m in ("numpy", "torch", "mujoco", "matplotlib", "pyarrow", "pydantic", "typer", "click", "rich",
              "lark"):
        assert m not in mods, f"ddlc reason imports {m}"


def test_reason_on_plain_lines_imports_no_grammar_json_or_digest(tmp_path: Path) -> None:
    """A lawset of the printer's plain lines, conclusions as a table: no Lark, and none of the
    modules only other paths need (JSON and CSV output, the lawset's sha256, temporary files,
    TOML)."""
    law = tmp_path / "plain.ddl"
    law.write_text(">> a\nr1: a => b\nr2: b => ~c\nr3: a => c\nr3 > r2\n", encoding="utf-8")
    mods, p = imported("-m", "ddlc", "reason", str(law), "--all")
    assert p.returncode == 0, p.stderr
    assert "+d c" in p.stdout.splitlines()
    assert "ddlc" in mods  # the measurement works
    for m in ("lark", "json", "csv", "hashlib", "tempfile", "tomllib", "typer"):
        assert m not in mods, f"ddlc reason on plain lines imports {m}"


def test_plain_option_values_are_still_checked_without_pydantic() -> None:
    """The options coerced without pydantic keep typer's checks: a choice outside the enum and
    a missing path are usage errors naming the option."""
    p = subprocess.run([sys.executable, "-m", "ddlc", "reason", "lawsets/paper.ddl", "--ambiguity", "maybe"],
                       capture_output=True, text=True, cwd=ROOT, env=ENV, timeout=120)
    assert p.returncode == 2 and "'--ambiguity'" in p.stderr and "'blocking', 'propagation'" in p.stderr
    p = subprocess.run([sys.executable, "-m", "ddlc", "reason", "lawsets/paper.ddl", "--fact", "cube",
                        "--modal", "all"], capture_output=True, text=True, cwd=ROOT, env=ENV, timeout=120)
    assert p.returncode == 0 and "+d [O]~in_cell(4)" in p.stdout, p.stderr


def test_output_is_complete_when_the_process_skips_its_teardown() -> None:
    """main() leaves with os._exit after flushing: a large output piped must arrive whole."""
    p = subprocess.run([sys.executable, "-m", "ddlc", "reason", "lawsets/paper.ddl", "--fact", "cube",
                        "--all", "--modal", "all", "--format", "csv"], capture_output=True, text=True,
                       cwd=ROOT, env=ENV, timeout=120)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "tag,literal,rule" and len(lines) > 400 and p.stdout.endswith("\n")


_MODULES_AT_EXIT = (
    "import atexit, json, sys\n"
    "atexit.register(lambda: print(json.dumps(sorted(sys.modules)), file=sys.stderr))\n"
    "sys.argv = ['ddlc', *json.loads(sys.argv[1])]\n"
    "from ddlc.__main__ import main\n"
    "main()\n"
)


@pytest.mark.parametrize(("argv", "word"), [
    (["reason", "lawsets/paper.ddl", "--fact", "cube"], None),
    (["reason", "lawsets/paper.ddl", "--ambiguity", "maybe"], "reason"),
    (["explain", "lawsets/paper.ddl", "cube"], "explain"),
    (["check", "lawsets/paper.ddl"], "check"),
    (["sim", "agents"], "sim"),
])
def test_a_command_imports_only_its_own_command_module(argv: list[str], word: str | None) -> None:
    """``ddlc WORD ...`` registers only the modules of ``COMMAND_MODULES`` that hold WORD (the
    modules are listed at exit: ``-X importtime`` does not see ``importlib.import_module``); a
    plain ``ddlc reason`` registers none (it runs without typer), one typer must read (a choice
    outside ``--ambiguity``'s) registers reason's."""
    import json

    from ddlc.cli import COMMAND_MODULES

    p = subprocess.run([sys.executable, "-c", _MODULES_AT_EXIT, json.dumps(argv)], capture_output=True,
                       text=True, cwd=ROOT, env=ENV, timeout=120)
    assert p.returncode == (2 if "maybe" in argv else 0), p.stderr
    mods = set(json.loads(p.stderr.strip().splitlines()[-1]))
    assert ("typer" in mods) is (word is not None)
    loaded = {m for m in COMMAND_MODULES if f"ddlc.cli.{m}" in mods}
    assert loaded == {m for m, words in COMMAND_MODULES.items() if word in words}, loaded


def test_reason_runs_no_checker() -> None:
    """``ddlc reason`` shows no warnings, so it loads the lawset without the checker (``ddlc check``
    runs it)."""
    import json

    p = subprocess.run([sys.executable, "-c", _MODULES_AT_EXIT, json.dumps(["reason", "lawsets/paper.ddl"])],
                       capture_output=True, text=True, cwd=ROOT, env=ENV, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "ddlc.lang.check" not in json.loads(p.stderr.strip().splitlines()[-1])
    p = subprocess.run([sys.executable, "-c", _MODULES_AT_EXIT, json.dumps(["check", "lawsets/paper.ddl"])],
                       capture_output=True, text=True, cwd=ROOT, env=ENV, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "ddlc.lang.check" in json.loads(p.stderr.strip().splitlines()[-1])


def test_a_bounded_number_option_is_read_without_pydantic() -> None:
    """``rescore`` has ``--cushion`` (``min=0``): a plain literal in range is read without
    pydantic; a value typer must judge (out of range) gets typer's own message."""
    log = "tests/data/v1/social-baseline.jsonl"
    mods, p = imported("-m", "ddlc", "rescore", log, "--interp", "center-full-path")
    assert p.returncode == 0, p.stderr
    assert "ddlc" in mods and "pydantic" not in mods
    mods, p = imported("-m", "ddlc", "rescore", log, "--interp", "center-full-path", "--cushion", "0.01")
    assert p.returncode == 0 and "δ=0.01" in p.stdout, p.stderr
    assert "pydantic" not in mods
    p = subprocess.run([sys.executable, "-m", "ddlc", "rescore", log, "--cushion", "-1"], capture_output=True,
                       text=True, cwd=ROOT, env=ENV, timeout=120)
    assert p.returncode == 2, p.stderr
    assert "'--cushion': Input should be greater than or equal to 0" in p.stderr, p.stderr
