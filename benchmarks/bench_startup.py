"""Start-up: what a fresh ``ddlc`` process costs before and around its work, layer by layer.

    python benchmarks/bench_startup.py [--rounds 15] [--lawset FILE.ddl]

Each row is a fresh process, measured from outside (``wait4``: user + system CPU, and wall
clock); the rows alternate round by round, so a change in the machine's speed reaches them
alike.  The rows, each adding to the one before: the interpreter; the standard library ddlc's
reasoning path imports; that plus typer (the CLI framework); ddlc's reasoning-path modules
(without typer); both; ``ddlc reason`` on a one-rule lawset (start-up with the least work); the
same through typer (the quick path off: what ``ddlc/cli/params.py`` saves); the same on
``--lawset`` (default: the shipped paper lawset; its annotated lines, declarations and chains
take the fast path of ``ddlc/lang/plain.py``, no grammar); and ``ddlc --version``.  ddlc's
modules are compiled to bytecode first, as ``pip install`` does (``--source``: not).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import compile_ddlc, machine

ROOT = Path(__file__).resolve().parent.parent
STDLIB = ("typing, re, dataclasses, enum, pathlib, array, collections, functools, itertools, "
          "operator, contextlib, io")
DDLC = "ddlc.lang.lawset, ddlc.reason.native.engine, ddlc.reason, ddlc.lang.facts"
#: ``ddlc ARGV`` with the commands typer need not read sent to typer all the same
VIA_TYPER = ("import sys, ddlc.cli; ddlc.cli.QUICK_COMMANDS.clear(); sys.argv[0] = 'ddlc'; "
             "from ddlc.__main__ import main; main()")


def rows(one_rule: Path, lawset: str) -> dict[str, list[str]]:
    py = sys.executable
    return {
        "python -c pass": [py, "-c", "pass"],
        "+ the standard library": [py, "-c", f"import {STDLIB}"],
        "+ typer": [py, "-c", f"import {STDLIB}, typer"],
        "ddlc's reasoning modules": [py, "-c", f"import {DDLC}"],
        "ddlc's reasoning modules + typer": [py, "-c", f"import typer, {DDLC}"],
        "ddlc reason ONE-RULE --all": [py, "-m", "ddlc", "reason", str(one_rule), "--all"],
        "the same through typer": [py, "-c", VIA_TYPER, "reason", str(one_rule), "--all"],
        f"ddlc reason {Path(lawset).name} --fact cube": [py, "-m", "ddlc", "reason", lawset,
                                                        "--fact", "cube"],
        "ddlc --version": [py, "-m", "ddlc", "--version"],
    }


def measure(cmd: list[str], cwd: str) -> tuple[float, float]:
    """CPU and wall seconds of one fresh process (its output discarded)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=cwd)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    if status != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit status {status}")
    return ru.ru_utime + ru.ru_stime, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--lawset", default=str(ROOT / "lawsets" / "paper.ddl"))
    ap.add_argument("--source", action="store_true",
                    help="time without ddlc's bytecode compiled first (where PYTHONDONTWRITEBYTECODE is "
                         "set, each process then compiles every ddlc module it imports)")
    args = ap.parse_args()
    compiled = compile_ddlc(args.source)
    with tempfile.TemporaryDirectory(prefix="bench_startup_") as tmp:
        one = Path(tmp) / "one.ddl"
        one.write_text("r1: a => b\n", encoding="utf-8")
        table = rows(one, args.lawset)
        cpu: dict[str, list[float]] = {k: [] for k in table}
        wall: dict[str, list[float]] = {k: [] for k in table}
        load0 = os.getloadavg()[0]
        for _ in range(args.rounds):
            for name, cmd in table.items():  # cwd: a folder without a ddlc of its own
                c, w = measure(cmd, tmp)
                cpu[name].append(c)
                wall[name].append(w)
        load1 = os.getloadavg()[0]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=ROOT).stdout.strip() or "?"
    print(f"machine: {machine()}")
    print(f"ddlc bytecode: {compiled}")
    print(f"commit {commit}, {args.rounds} rounds, load 1m {load0:.1f} -> {load1:.1f}")
    print(f"| {'process':40} | CPU ms median | CPU ms min | wall ms median |")
    print(f"|{'-' * 42}|---------------|------------|----------------|")
    for name in table:
        print(f"| {name:40} | {statistics.median(cpu[name]) * 1e3:13.1f} | {min(cpu[name]) * 1e3:10.1f} "
              f"| {statistics.median(wall[name]) * 1e3:14.1f} |")


if __name__ == "__main__":
    main()
