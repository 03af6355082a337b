"""Benchmark of the clingo engine: paper-lawset decision latency and the scaling families.

    python benchmarks/bench_clingo.py                  # paper lawset + families (60 s per size)
    python benchmarks/bench_clingo.py --paper-only
    python benchmarks/bench_clingo.py --families chain teams --limit 30

Paper lawset: median latency of one deontic decision (``ClingoEngine.reason``: flip the
``in/1`` externals, solve, build ``Conclusions``) on a freshly drawn situation each call, the
same through ``Reasoner.reason`` with facts as text, the one-off grounding, and ``amend`` with
R11 (grounds one new step part).

Families (ddl-semantics.md §3): each size runs in a fresh subprocess with a wall-clock limit
(default 60 s).  ``ground`` is ``ClingoEngine(theory)`` (facts text, parse, ground the
meta-program), ``reason`` one ``reason([])`` call (solve and the ``Conclusions`` value),
``CPU s`` the process CPU time of both, ``peak RSS`` the subprocess maximum (Python, the
Theory objects, clingo's ground program).  Sizes step 1, 3, 10, 30, ... thousand rules until a
size does not finish within the limit.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import sys
import time
from pathlib import Path

from _common import ROWS, paper_situations, per_call, run_one
from _common import machine as _machine

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SIZES = [1_000, 3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000]


def paper_latency(n: int = 2000, seed: int = 0) -> dict:
    import ddlc
    from ddlc.lang.theory import GLit
    from ddlc.reason import Reasoner
    from ddlc.reason.asp import ClingoEngine
    from ddlc.reason.conclusions import Semantics
    from ddlc.resources import data_path

    law = ddlc.load_lawset(data_path("lawsets", "paper.ddl"))
    r11 = ddlc.load_lawset(data_path("lawsets", "paper-r11.ddl"))
    situations = paper_situations(n, seed)
    glits = [[GLit.of(f) for f in s] for s in situations]
    t0 = time.perf_counter()
    engine = ClingoEngine(law.theory, Semantics())
    ground_s = time.perf_counter() - t0
    engine.reason(glits[0])
    times = per_call(engine.reason, glits)
    reasoner = Reasoner(law, engine="clingo")
    times_text = per_call(reasoner.reason, situations)
    t0 = time.perf_counter()
    engine.amend(r11.theory)
    amend_s = time.perf_counter() - t0
    after = per_call(engine.reason, glits[:500])
    wf = ClingoEngine(law.theory, Semantics(well_founded=True))
    times_wf = per_call(wf.reason, glits[:500])
    return {
        "rules": len(law.theory.rules),
        "ground_ms": ground_s * 1e3,
        "median_ms": statistics.median(times) * 1e3,
        "p90_ms": sorted(times)[int(0.9 * n)] * 1e3,
        "median_text_ms": statistics.median(times_text) * 1e3,
        "amend_ms": amend_s * 1e3,
        "median_after_amend_ms": statistics.median(after) * 1e3,
        "median_wf_ms": statistics.median(times_wf) * 1e3,
        "calls": n,
    }


def one_family(family: str, rules: int, sem: dict) -> dict:
    """Run in a subprocess: build, ground, reason; report times and peak memory."""
    from ddlc.reason import families
    from ddlc.reason.asp import ClingoEngine
    from ddlc.reason.conclusions import Semantics

    params = families.for_size(family, rules)
    theory = families.build(family, *params)
    t1, c1 = time.perf_counter(), time.process_time()
    engine = ClingoEngine(theory, Semantics(**sem))
    t2 = time.perf_counter()
    concl = engine.reason([])
    t3, c3 = time.perf_counter(), time.process_time()
    return {
        "params": list(params),
        "rules": len(theory.rules),
        "ground_s": t2 - t1,
        "reason_s": t3 - t2,
        "total_s": t3 - t1,
        "cpu_s": c3 - c1,
        "keys": len(concl.proved),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def run_family(family: str, rules: int, sem: dict, timeout: float) -> dict | str:
    return run_one(__file__, family, rules, sem, timeout)


def machine() -> str:
    import clingo

    return _machine(f"clingo {clingo.__version__}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--paper-only", action="store_true")
    ap.add_argument("--families", nargs="*", help="row names or families to run (default: all)")
    ap.add_argument("--limit", type=float, default=60.0, help="wall-clock seconds per size")
    ap.add_argument("--max-rules", type=int, default=SIZES[-1])
    ap.add_argument("--max-gb", type=float, default=8.0, help="address-space cap per size")
    ap.add_argument("--one", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        # a shared machine: a size that needs more than 8 GB fails instead of swapping
        cap = int(args.max_gb * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
        fam, rules, sem = args.one
        print(json.dumps(one_family(fam, int(rules), json.loads(sem))))
        return

    print(f"machine: {machine()}")
    p = paper_latency()
    print("\n## paper lawset (one deontic decision, fresh random facts each call)\n")
    print(f"ground rules {p['rules']}; grounding once {p['ground_ms']:.1f} ms")
    print(f"ClingoEngine.reason: median {p['median_ms']:.3f} ms, p90 {p['p90_ms']:.3f} ms "
          f"over {p['calls']} calls (target <= 3 ms)")
    print(f"Reasoner.reason (facts as text): median {p['median_text_ms']:.3f} ms")
    print(f"well-founded option: median {p['median_wf_ms']:.3f} ms")
    print(f"amend(R11): {p['amend_ms']:.1f} ms; reason after amend: median "
          f"{p['median_after_amend_ms']:.3f} ms")
    if args.paper_only:
        return

    print(f"\n## families (ground + one reason call, fresh process per size, limit "
          f"{args.limit:.0f} s)\n")
    head = (f"| {'family':24} | {'rules':>9} | {'ground s':>8} | {'reason s':>8} | {'total s':>8} "
            f"| {'CPU s':>7} | {'peak RSS MB':>11} |")
    print(head)
    print("|" + "|".join("-" * len(c) for c in head.split("|")[1:-1]) + "|")
    for name, fam, sem in ROWS:
        if args.families and name not in args.families and fam not in args.families:
            continue
        from ddlc.reason import families

        seen: set[tuple[int, ...]] = set()
        for size in [s for s in SIZES if s <= args.max_rules]:
            params = families.for_size(fam, size)
            if params in seen:  # teams and tree only come in powers of 4 and 3
                continue
            seen.add(params)
            r = run_family(fam, size, sem, args.limit)
            if isinstance(r, str):
                print(f"| {name:24} | {size:>9} | {r:>51} |", flush=True)
                break
            print(f"| {name:24} | {r['rules']:>9} | {r['ground_s']:>8.3f} | {r['reason_s']:>8.3f} "
                  f"| {r['total_s']:>8.3f} | {r['cpu_s']:>7.3f} | {r['peak_rss_mb']:>11.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
