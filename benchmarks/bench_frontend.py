"""Front-end timing: ``analyse`` (what ``load_lawset`` runs) of generated families as DDL text.

For each (family, size) the family's theory from ``ddlc.reason.families`` is printed as lawset
text (``ddlc.lang.printer.theory``) and written to a temporary file by a child process; a fresh
process (its own peak memory) then loads it.  The table gives parse (read + parse every file),
ground and check seconds (wall clock), the whole load (wall and process CPU), microseconds per
ground rule and the peak resident memory of that process.  (The parent never holds a theory:
Linux counts a parent's resident size at the spawn in its child's peak RSS.)  With ``--reason``
the process then indexes the theory and reasons once with the native engine
(``NativeEngine(theory)``, ``reason([])``): the ``e2e`` columns are load + index + reason, wall
and CPU, and the peak includes the engine.  ``--compare DIR`` loads the same files with the ddlc
of another checkout too (e.g. the commit before a change), interleaved, so both rows see the
same machine load.

    python benchmarks/bench_frontend.py                        # chain, teams, tree at 1e3..1e5
    python benchmarks/bench_frontend.py --sizes 1000000 --families chain --reason
    python benchmarks/bench_frontend.py --compare /path/to/old/checkout --sizes 10000 100000
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine  # noqa: E402


def one(path: Path, reason: bool = False) -> dict:
    """Load ``path`` in this process (then index and reason, with ``reason``); the timings and
    peak memory as a dict."""
    from ddlc.lang.lawset import analyse
    from ddlc.reason.conclusions import Semantics
    from ddlc.reason.native import NativeEngine

    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    timings: dict[str, float] = {}
    c0 = time.process_time()
    t0 = time.perf_counter()
    try:
        law = analyse(path, timings)
    except TypeError:  # an older ddlc without per-stage timings
        timings = {"parse": float("nan"), "ground": float("nan"), "check": float("nan")}
        t0 = time.perf_counter()
        law = analyse(path)
    total = time.perf_counter() - t0
    load_cpu = time.process_time() - c0
    errors = [d for d in law.diagnostics if d.is_error]
    assert not errors, errors[:3]
    load_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    out = {"rules": len(law.theory.rules), **timings, "load": total, "load_cpu": load_cpu,
           "load_peak_mb": load_peak / 1024, "base_mb": base / 1024}
    if reason:
        engine = NativeEngine(law.theory, Semantics())
        engine.reason([])
        out.update(e2e=time.perf_counter() - t0, e2e_cpu=time.process_time() - c0)
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", nargs="+", default=["chain", "teams", "tree"])
    ap.add_argument("--sizes", nargs="+", type=int, default=[1_000, 10_000, 100_000])
    ap.add_argument("--compare", metavar="DIR", help="also load with the ddlc of this checkout")
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--reason", action="store_true",
                    help="then index and reason once with the native engine (end to end)")
    ap.add_argument("--one", metavar="FILE", help=argparse.SUPPRESS)
    ap.add_argument("--write", nargs=3, metavar=("FAMILY", "N", "FILE"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        print(json.dumps(one(Path(a.one), a.reason)), flush=True)
        os._exit(0)  # not timed, but freeing millions of objects one by one takes a while
    if a.write:
        from ddlc.lang import printer
        from ddlc.reason import families

        fam, n, out = a.write
        Path(out).write_text(printer.theory(families.build(fam, *families.for_size(fam, int(n)))),
                             encoding="utf-8")
        os._exit(0)

    variants = [("this", None)] + ([("compare", a.compare)] if a.compare else [])
    print(f"# {machine()}")
    e2e = " e2e s | e2e CPU s |" if a.reason else ""
    print("| front end | family | rules | KB | parse s | ground s | check s | load s | load CPU s | "
          f"µs/rule |{e2e} peak MB |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|" + ("---:|---:|" if a.reason else "")
          + "---:|")
    with tempfile.TemporaryDirectory() as d:
        for fam in a.families:
            for n in a.sizes:
                path = Path(d) / f"{fam}-{n}.ddl"
                # written by a child: a child's peak RSS (ru_maxrss) starts from its parent's
                # resident size when it is spawned, so this parent never holds a theory
                subprocess.run([sys.executable, __file__, "--write", fam, str(n), str(path)],
                               check=True)
                kb = path.stat().st_size / 1024
                for name, src in variants:
                    env = dict(os.environ)
                    if src:
                        env["PYTHONPATH"] = src
                    cmd = [sys.executable, __file__, "--one", str(path)] + (["--reason"] if a.reason else [])
                    try:
                        out = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout,
                                             check=True, env=env)
                    except subprocess.TimeoutExpired:
                        print(f"| {name} | {fam} | {n} | {kb:.0f} | over {a.timeout:.0f} s |", flush=True)
                        continue
                    except subprocess.CalledProcessError as e:
                        err = (e.stderr.strip().splitlines() or ["?"])[-1][:80]
                        print(f"| {name} | {fam} | {n} | {kb:.0f} | error: {err} |", flush=True)
                        continue
                    r = json.loads(out.stdout.strip().splitlines()[-1])
                    cpu = r.get("load_cpu", float("nan"))
                    ends = f" {r['e2e']:.2f} | {r['e2e_cpu']:.2f} |" if a.reason else ""
                    print(f"| {name} | {fam} | {r['rules']} | {kb:.0f} | {r['parse']:.2f} | "
                          f"{r['ground']:.2f} | {r['check']:.2f} | {r['load']:.2f} | {cpu:.2f} | "
                          f"{1e6 * r['load'] / r['rules']:.1f} |{ends} {r['peak_mb']:.0f} |", flush=True)
                path.unlink()


if __name__ == "__main__":
    main()
