"""Front-end timing: ``load_lawset`` of generated families written as DDL text.

Each (family, size) runs in a fresh process (its own peak memory): the family's theory from
``ddlc.reason.families`` is printed as lawset text (``ddlc.printer.theory``), written to a
temporary file, then loaded; the table gives parse (read + parse every file), ground and check
seconds, the whole ``load_lawset`` and the peak resident memory of that process.

    python benchmarks/bench_frontend.py                    # chain, teams, tree at 1e3..1e5
    python benchmarks/bench_frontend.py --sizes 1000000 --families chain
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine  # noqa: E402


def one(family: str, rules: int) -> dict:
    from ddlc import printer
    from ddlc.lawset import analyse
    from ddlc.reason import families

    theory = families.build(family, *families.for_size(family, rules))
    text = printer.theory(theory)
    del theory
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / f"{family}.ddl"
        path.write_text(text, encoding="utf-8")
        size = len(text.encode())
        del text
        base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        timings: dict[str, float] = {}
        t0 = time.perf_counter()
        law = analyse(path, timings)
        total = time.perf_counter() - t0
        errors = [d for d in law.diagnostics if d.is_error]
        assert not errors, errors[:3]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"rules": len(law.theory.rules), "bytes": size, **timings, "load": total,
            "peak_mb": peak / 1024, "base_mb": base / 1024}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", nargs="+", default=["chain", "teams", "tree"])
    ap.add_argument("--sizes", nargs="+", type=int, default=[1_000, 10_000, 100_000])
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--one", nargs=2, metavar=("FAMILY", "RULES"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        print(json.dumps(one(a.one[0], int(a.one[1]))))
        return
    import subprocess

    print(f"# {machine()}")
    print("| family | rules | KB | parse s | ground s | check s | load_lawset s | µs/rule | peak MB |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for fam in a.families:
        for n in a.sizes:
            cmd = [sys.executable, __file__, "--one", fam, str(n)]
            try:
                out = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout, check=True)
            except subprocess.TimeoutExpired:
                print(f"| {fam} | {n} | | over {a.timeout:.0f} s | | | | | |", flush=True)
                continue
            except subprocess.CalledProcessError as e:
                print(f"| {fam} | {n} | | error: {e.stderr.strip().splitlines()[-1][:80]} |", flush=True)
                continue
            r = json.loads(out.stdout.strip().splitlines()[-1])
            print(f"| {fam} | {r['rules']} | {r['bytes'] / 1024:.0f} | {r['parse']:.2f} | "
                  f"{r['ground']:.2f} | {r['check']:.2f} | {r['load']:.2f} | "
                  f"{1e6 * r['load'] / r['rules']:.1f} | {r['peak_mb']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
