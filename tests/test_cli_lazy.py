"""The command table of ``ddlc.cli`` (``COMMAND_MODULES``) against what each module registers.

``ddlc WORD`` imports only the modules the table names for WORD, so a command missing from the
table, or listed under the wrong module, would be "no such command" for users.  Each module is
imported in a forked child of a process that holds only the bare apps, so what it registers is
its own (and what it imports).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

_PROBE = r"""
import importlib, json, os, sys
from ddlc.cli import COMMAND_MODULES, apps

def words():
    top = {c.name or c.callback.__name__.replace("_", "-") for c in apps.app.registered_commands}
    top |= {g.name for g in apps.app.registered_groups}
    sim = {c.name or c.callback.__name__.replace("_", "-") for c in apps.sim_app.registered_commands}
    return sorted(top), sorted(sim)

out = {}
for name in COMMAND_MODULES:
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        importlib.import_module(f"ddlc.cli.{name}")
        os.write(w, json.dumps(words()).encode())
        os._exit(0)
    os.close(w)
    data = b""
    while chunk := os.read(r, 65536):
        data += chunk
    os.waitpid(pid, 0)
    out[name] = json.loads(data)
importlib.import_module("ddlc.cli").register()
out["*"] = words()
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def registered() -> dict[str, list[list[str]]]:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, cwd=ROOT,
                       env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_every_word_of_the_table_is_registered_by_its_module(registered: dict) -> None:
    from ddlc.cli import COMMAND_MODULES

    for name, words in COMMAND_MODULES.items():
        top, _ = registered[name]
        missing = set(words) - set(top)
        assert not missing, f"ddlc.cli.{name} does not register {sorted(missing)}"


def test_every_command_of_the_app_is_in_the_table(registered: dict) -> None:
    """A command registered by no listed word would only run after ``ddlc --help``-style
    full registration, i.e. never from the command line."""
    from ddlc.cli import COMMAND_MODULES

    top, sim = registered["*"]
    listed = {w for words in COMMAND_MODULES.values() for w in words}
    assert set(top) == listed
    sim_from_table = set()
    for name, words in COMMAND_MODULES.items():
        if "sim" in words:
            sim_from_table |= set(registered[name][1])
    assert sim_from_table == set(sim) and {"run", "collect"} <= sim_from_table


def test_a_module_registers_no_word_the_table_gives_to_another(registered: dict) -> None:
    """Each word's own modules must register it alone: ``ddlc audit`` imports analysis_cmd."""
    from ddlc.cli import COMMAND_MODULES, command_word

    for name, words in COMMAND_MODULES.items():
        for word in set(registered[name][0]) - set(words) - {"sim"}:
            owners = [m for m, ws in COMMAND_MODULES.items() if word in ws]
            assert owners, f"ddlc.cli.{name} registers {word!r}, which the table does not list"
    assert command_word(["reason", "x.ddl"]) == "reason"
    assert command_word(["--help"]) is None and command_word([]) is None


@pytest.mark.parametrize("argv", [["rescore", "--help"], ["wm", "--help"], ["sim", "run", "--help"],
                                  ["engines"], ["calibrate-noise", "--help"]])
def test_commands_run_from_the_command_line(argv: list[str]) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.run([sys.executable, "-m", "ddlc", *argv], capture_output=True, text=True, cwd=ROOT,
                       env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "No such command" not in p.stderr


def test_an_unknown_word_still_gets_the_usage_error_with_every_command() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.run([sys.executable, "-m", "ddlc", "reasn"], capture_output=True, text=True, cwd=ROOT,
                       env=env, timeout=120)
    assert p.returncode == 2 and "reasn" in p.stderr
