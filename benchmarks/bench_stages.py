"""Where the memory of ``ddlc reason FILE --all`` lives, stage by stage, in one process.

For each checkout (this one, and with ``--compare DIR`` another, alternating per round) a fresh
process runs what the command runs -- ``load_lawset`` (read, parse, ground), ``Reasoner`` (the
native index and baselines), ``reason([])``, the conclusions written to /dev/null -- with the
cyclic collector off, as the command has it, and prints after each stage its CPU seconds
(``os.times``, user + system, since the stage before), the resident size (``VmRSS``), the
peak so far (``VmHWM``) and the Python blocks allocated (``sys.getallocatedblocks``).

    python benchmarks/bench_stages.py /tmp/fam/tree-1000000.ddl --compare /work/main --rounds 2
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import gc, os, sys
gc.disable()
def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) // 1024
last = os.times()
def mark(name):
    global last
    t = os.times()
    cpu = t.user - last.user + t.system - last.system
    last = t
    print(f"{name}\t{cpu:.2f}\t{status('VmRSS')}\t{status('VmHWM')}\t{sys.getallocatedblocks()}")
from ddlc.cli.output import Format
from ddlc.cli.reasoning import write_conclusions
from ddlc.lang.lawset import load_lawset
from ddlc.reason import Reasoner
mark("imports")
law = load_lawset(sys.argv[1], warnings=False)
mark("load_lawset")
r = Reasoner(law, engine="native")
mark("index + baselines")
c = r.reason([])
mark("reason")
with open(os.devnull, "w") as f:
    write_conclusions(c, Format.table, True, False, "reachable", f)
mark("output")
"""


def run(tree: Path, path: Path) -> list[list[str]]:
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, "-c", CHILD, str(path)], env=env, cwd="/tmp",
                         capture_output=True, text=True, check=True).stdout
    return [line.split("\t") for line in out.splitlines()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", type=Path)
    ap.add_argument("--compare", type=Path, metavar="DIR", help="also run the ddlc of this checkout")
    ap.add_argument("--rounds", type=int, default=1)
    a = ap.parse_args()
    trees = [ROOT] + ([a.compare] if a.compare else [])
    print(f"{a.file}; load average {os.getloadavg()[0]:.2f} at the start")
    print("| checkout | round | stage | CPU s | RSS MiB | peak MiB | blocks |\n|---|---|---|---|---|---|---|")
    for k in range(a.rounds):
        for tree in trees if k % 2 == 0 else trees[::-1]:
            for name, cpu, rss, hwm, blocks in run(tree, a.file.resolve()):
                print(f"| {tree} | {k + 1} | {name} | {cpu} | {rss} | {hwm} | {int(blocks):,} |")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
