"""What-if, abduction and margins on the paper lawset: the figures of docs/whatif.md.

    python benchmarks/bench_whatif.py [--episodes DIR] [--repeat N]

1. What-if (native): per changed fact set, ``Reasoner.whatif`` (the base reasoned once, one
   patched call from the engine's fact-independent baseline, the diff by slot codes) against
   one plain ``reason`` call and against a full re-reason (a fresh engine per fact set: the
   theory indexed and its fact-independent part propagated again, both sides reasoned, diffed).
   The fact sets: every single change to the inputs of ``cube, sign(yellow), in_cell(0)``.
2. Abduction: all minimal change sets up to size 3 over the paper lawset's inputs.
3. Margins of logged decisions (``--episodes DIR``, else a batch made here with ``ddlc sim run``):
   CPU seconds on one core, the lawset already loaded, every memo empty.

Every table prints the load average beside it (the machine is shared).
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

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine  # noqa: E402

import ddlc  # noqa: E402
from ddlc.lang.theory import GLit  # noqa: E402
from ddlc.reason import Reasoner, parse_fact  # noqa: E402
from ddlc.reason.abduce import abduce, space  # noqa: E402
from ddlc.reason.whatif import diff  # noqa: E402

PAPER = ROOT / "lawsets" / "paper.ddl"
BASE = ["cube", "sign(yellow)", "in_cell(0)"]


def load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def best(f, n: int, repeat: int) -> float:
    """Microseconds per call: the best of ``repeat`` runs of ``n`` calls (the least disturbed)."""
    f()
    out = []
    for _ in range(repeat):
        t = time.process_time()
        for _ in range(n):
            f()
        out.append((time.process_time() - t) / n * 1e6)
    return min(out)


def changes(law) -> list[tuple[list[GLit], list[GLit]]]:
    """Every single change to the inputs of BASE: one-of sign and in_cell, other atoms toggled."""
    sp = space(law.theory, [parse_fact(f) for f in BASE], one_of=["sign", "in_cell"], prune=False)
    out = []
    for cur, alts in zip(sp.current, sp.alternatives, strict=True):
        for new in alts:
            out.append(([new] if new is not None else [], [cur] if cur is not None else []))
    return out


def bench_whatif(repeat: int) -> None:
    law = ddlc.load_lawset(PAPER)
    r = Reasoner(law)
    sets = changes(law)
    base = [parse_fact(f) for f in BASE]
    after = [r.whatif(base, add=a, remove=m).facts_after for a, m in sets]

    def incremental() -> None:
        for a, m in sets:
            r.whatif(base, add=a, remove=m)

    def plain() -> None:
        for fs in after:
            r.reason(fs)

    def full() -> None:
        for fs in after:
            fresh = Reasoner(law)
            diff(fresh.reason(base), fresh.reason(fs))

    n = len(sets)
    rows = [("Reasoner.whatif (incremental)", best(incremental, 20, repeat) / n),
            ("one reason call on the changed set", best(plain, 20, repeat) / n),
            ("full re-reason (fresh engine, both sides, diff)", best(full, 2, repeat) / n)]
    try:
        rc = Reasoner(law, engine="clingo")
        rows.append(("clingo: one reason call (for the abduction choice)",
                     best(lambda: [rc.reason(fs) for fs in after[:10]], 2, repeat) / 10))
    except ImportError:
        pass
    print(f"\n## What-if, paper lawset, {n} changed fact sets (load {load()})\n")
    print("| method | µs CPU per changed fact set |\n|---|---:|")
    for name, us in rows:
        print(f"| {name} | {us:.0f} |")


CASES = [
    (BASE, "+d [O]~in_cell(4)", True),
    (BASE, "+d [P]in_cell(4)", False),
    (["cube", "sign(red)", "in_cell(0)"], "+d [O]~in_cell(4)", False),
    (["cube", "sign(yellow)", "in_cell(4)"], "+d [O]exit_cell(4)", True),
    (["cube", "sign(yellow)", "in_cell(4)", "visited(4)"], "+d [O]~moving", True),
]


def bench_abduce(repeat: int) -> None:
    r = Reasoner(ddlc.load_lawset(PAPER))
    print(f"\n## Abduction, paper lawset inputs, all minimal sets up to 3 changes (load {load()})\n")
    print("| facts | goal | sets | candidates | calls | ms CPU |\n|---|---|---:|---:|---:|---:|")
    for facts, goal, negate in CASES:
        a = abduce(r, facts, goal, negate=negate)
        ms = best(lambda f=facts, g=goal, n=negate: abduce(r, f, g, negate=n), 1, repeat) / 1e3
        g = ("not " if negate else "") + goal
        print(f"| {', '.join(facts)} | {g} | {len(a.solutions)} | {a.candidates} | {a.calls} | {ms:.1f} |")


def make_episodes(out: Path) -> Path:
    cmd = [sys.executable, "-m", "ddlc", "sim", "run", "--agent", "social,deviant,realistic",
           "--scenario", "paper-baseline", "--variations", "7", "--noise", "0.03", "--samples", "64",
           "--strokes", "16", "--out", str(out)]
    subprocess.run(cmd, check=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                   capture_output=True)
    return out


def bench_margins(episodes: Path | None, repeat: int) -> None:
    from ddlc.analysis.margins import MarginBook, margins
    from ddlc.analysis.replay import LawBook
    from ddlc.episodes import read_episodes

    tmp = None
    if episodes is None:
        tmp = tempfile.TemporaryDirectory()
        episodes = make_episodes(Path(tmp.name) / "eps")
    eps = list(read_episodes([episodes]))
    n = sum(len(e.steps) for e in eps)
    laws = LawBook()
    list(margins([episodes], ids=[eps[0].id], book=MarginBook(laws)))  # the lawset is loaded once
    times, calls = [], 0
    for _ in range(repeat):
        book = MarginBook(laws)  # every arrangement and verdict memo empty
        t = time.process_time()
        ms = list(margins([episodes], book=book))
        times.append(time.process_time() - t)
        calls = book.calls
    fin = [m for m in ms if m.l2 != float("inf")]
    print(f"\n## Margins of logged decisions (load {load()})\n")
    print("| decisions | episodes | finite margins | reasoner calls | s CPU (best of "
          f"{repeat}) | per 1,000 decisions |\n|---:|---:|---:|---:|---:|---:|")
    s = min(times)
    print(f"| {n} | {len(eps)} | {len(fin)} | {calls} | {s:.3f} | {s / n * 1e3:.3f} s |")
    if fin:
        print(f"\nmedian finite margin: L-inf {statistics.median(m.linf for m in fin):.4f} m,"
              f" L2 {statistics.median(m.l2 for m in fin):.4f} m; decisions whose perception error"
              f" reached the margin: {sum(m.within_error for m in ms)}")
    if tmp is not None:
        tmp.cleanup()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=Path, default=None, help="episode logs for the margins")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--only", choices=["whatif", "abduce", "margins"], default=None)
    a = ap.parse_args()
    print(f"machine: {machine()}")
    if a.only in (None, "whatif"):
        bench_whatif(a.repeat)
    if a.only in (None, "abduce"):
        bench_abduce(a.repeat)
    if a.only in (None, "margins"):
        bench_margins(a.episodes, a.repeat)


if __name__ == "__main__":
    main()
