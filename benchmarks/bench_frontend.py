"""Front-end timing: ``analyse`` (what ``load_lawset`` runs) of generated families as DDL text.

For each (family, size) the family's theory from ``ddlc.reason.families`` is printed as lawset
text (``ddlc.printer.theory``) and written to a temporary file; a fresh process (its own peak
memory) then loads it.  The table gives parse (read + parse every file), ground and check
seconds, the whole load, microseconds per ground rule and the peak resident memory of that
process.  ``--compare DIR`` loads the same files with the ddlc of another checkout too (e.g. the
commit before a change), interleaved, so both rows see the same machine load.

    python benchmarks/bench_frontend.py                        # chain, teams, tree at 1e3..1e5
    python benchmarks/bench_frontend.py --sizes 1000000 --families chain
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


def one(path: Path) -> dict:
    """Load ``path`` in this process; the timings and peak memory as a dict."""
    from ddlc.lawset import analyse

    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    try:
        law = analyse(path, timings)
    except TypeError:  # an older ddlc without per-stage timings
        timings = {"parse": float("nan"), "ground": float("nan"), "check": float("nan")}
        t0 = time.perf_counter()
        law = analyse(path)
    total = time.perf_counter() - t0
    errors = [d for d in law.diagnostics if d.is_error]
    assert not errors, errors[:3]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"rules": len(law.theory.rules), **timings, "load": total, "peak_mb": peak / 1024,
            "base_mb": base / 1024}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", nargs="+", default=["chain", "teams", "tree"])
    ap.add_argument("--sizes", nargs="+", type=int, default=[1_000, 10_000, 100_000])
    ap.add_argument("--compare", metavar="DIR", help="also load with the ddlc of this checkout")
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--one", metavar="FILE", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        print(json.dumps(one(Path(a.one))))
        return
    from ddlc import printer
    from ddlc.reason import families

    variants = [("this", None)] + ([("compare", a.compare)] if a.compare else [])
    print(f"# {machine()}")
    print("| front end | family | rules | KB | parse s | ground s | check s | load s | µs/rule | peak MB |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as d:
        for fam in a.families:
            for n in a.sizes:
                path = Path(d) / f"{fam}-{n}.ddl"
                path.write_text(printer.theory(families.build(fam, *families.for_size(fam, n))),
                                encoding="utf-8")
                kb = path.stat().st_size / 1024
                for name, src in variants:
                    env = dict(os.environ)
                    if src:
                        env["PYTHONPATH"] = src
                    cmd = [sys.executable, __file__, "--one", str(path)]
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
                    print(f"| {name} | {fam} | {r['rules']} | {kb:.0f} | {r['parse']:.2f} | "
                          f"{r['ground']:.2f} | {r['check']:.2f} | {r['load']:.2f} | "
                          f"{1e6 * r['load'] / r['rules']:.1f} | {r['peak_mb']:.0f} |", flush=True)
                path.unlink()


if __name__ == "__main__":
    main()
