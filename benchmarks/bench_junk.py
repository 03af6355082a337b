"""Junk-line floods (issue 26): ``ddlc check`` on 10^6 junk lines at the start, middle or end of
a lawset of good rules, in a fresh process each (wall time and peak RSS).

    python benchmarks/bench_junk.py [--junk 1000000] [--good 100000] [--max-errors 100]

Reading stops after ``--max-errors`` errors (``ddlc check --max-errors``), so the junk costs at
most that many lines of the grammar's error recovery; the good rules before it cost the fast path.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import machine

JUNK = "@@@ junk {} >> > <"


def lawset(where: str, junk: int, good: int) -> str:
    rules = [f"r{i}: a{i} => a{i + 1}" for i in range(good)]
    flood = [JUNK.format(i) for i in range(junk)]
    if where == "start":
        lines = flood + rules
    elif where == "middle":
        lines = rules[: good // 2] + flood + rules[good // 2:]
    else:
        lines = rules + flood
    return "\n".join(lines) + "\n"


def one(path: Path, max_errors: int) -> tuple[float, float, int, str]:
    """(wall s, peak RSS MiB, exit code, the last line of output) of ``ddlc check`` on ``path``."""
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    t0 = time.perf_counter()
    with tempfile.TemporaryFile("w+") as out:
        p = subprocess.Popen([sys.executable, "-m", "ddlc", "check", "--max-errors", str(max_errors),
                              str(path)], stdout=out, stderr=subprocess.STDOUT, env=env)
        _, status, usage = os.wait4(p.pid, 0)  # this child's own peak RSS
        p.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t0
        rss = usage.ru_maxrss / 1024
        out.seek(0)
        text = out.read()
    stop = next((ln for ln in text.splitlines() if "too many errors" in ln), "(no stop)")
    return wall, rss, p.returncode, stop.split("error[E001]: ")[-1][:60]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--junk", type=int, default=1_000_000)
    ap.add_argument("--good", type=int, default=100_000)
    ap.add_argument("--max-errors", type=int, default=100)
    a = ap.parse_args()
    print(f"# {machine()}; load average {os.getloadavg()[0]:.2f}")
    print(f"# {a.junk:,} junk lines among {a.good:,} rules, --max-errors {a.max_errors}")
    print(f"{'where':<8} {'MiB file':>9} {'wall s':>7} {'peak RSS MiB':>13} {'exit':>4}  stop")
    with tempfile.TemporaryDirectory() as d:
        for where in ("start", "middle", "end"):
            p = Path(d) / f"{where}.ddl"
            p.write_text(lawset(where, a.junk, a.good), encoding="utf-8")
            wall, rss, rc, stop = one(p, a.max_errors)
            print(f"{where:<8} {p.stat().st_size / 2**20:>9.1f} {wall:>7.2f} {rss:>13.0f} {rc:>4}  {stop}")
            p.unlink()
    print(f"# load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
