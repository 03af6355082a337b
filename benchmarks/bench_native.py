"""Benchmark of the native engine: paper-lawset decision latency and the scaling families.

    python benchmarks/bench_native.py                 # everything, families up to 10^6 rules
    python benchmarks/bench_native.py --max-exp 5     # families up to 10^5 rules
    python benchmarks/bench_native.py --paper-only

Paper lawset: median latency of one deontic decision (``NativeEngine.reason`` on a fresh,
randomly drawn situation each call: sign colour, probe cell, true cell, goal, visited centre),
and of the same call through ``Reasoner.reason`` with facts given as text; then
``NativeEngine.reason_texts`` (the planner's entry) on the same situations, on a fresh engine:
each call reasons the relevant facts, or finds their fixpoint kept from an earlier call (the
count of fixpoints is printed), so its median is not the fixpoint's.

Families (ddl-semantics.md §3): each size runs in a fresh subprocess; ``index`` is
``NativeEngine(theory)`` (compiling the theory and propagating what holds whatever the facts),
``reason`` is one ``reason()`` call including the ``Conclusions`` value (every key of
``all_keys``), ``total`` their sum (wall clock), ``CPU s`` the process CPU time of the same
span (robust on a shared machine); ``peak RSS`` is the subprocess's maximum resident memory
(Python, numpy, the generated Theory objects and the engine); ``growth`` is total time over the
previous size's (CPU time).  numpy is imported before the clock starts: the engine imports it
only for inputs of ``slots.BULK`` (2^18) elements and more, once per process.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import time
from pathlib import Path

from _common import ROWS, machine, paper_situations, per_call, run_one, speed_probe

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))



def paper_latency(n: int = 3000, seed: int = 0) -> dict:
    import ddlc
    from ddlc.lang.theory import GLit
    from ddlc.reason import Reasoner
    from ddlc.reason.native import NativeEngine
    from ddlc.resources import data_path

    law = ddlc.load_lawset(data_path("lawsets", "paper.ddl"))
    situations = paper_situations(n, seed)
    glits = [[GLit.of(f) for f in s] for s in situations]
    t0 = time.perf_counter()
    engine = NativeEngine(law.theory)
    index_s = time.perf_counter() - t0
    engine.reason(glits[0])  # warm the key list
    probe = speed_probe()
    times = per_call(engine.reason, glits)
    probe_after = speed_probe()
    reasoner = Reasoner(law)
    times_text = per_call(reasoner.reason, situations)
    fresh = NativeEngine(law.theory)
    fresh.reason_texts(situations[0])
    times_fast = per_call(fresh.reason_texts, situations)
    return {
        "median_fast_ms": statistics.median(times_fast) * 1e3,
        "fixpoints": fresh.fixpoints,
        "rules": len(law.theory.rules),
        "keys": len(engine.keys()),
        "index_ms": index_s * 1e3,
        "median_ms": statistics.median(times) * 1e3,
        "p90_ms": sorted(times)[int(0.9 * n)] * 1e3,
        "median_text_ms": statistics.median(times_text) * 1e3,
        "calls": n,
        "probe_ms": (probe, probe_after),
    }


def no_team_stress(kind: str, n: int, mode: str | None = None):
    """``n`` rules ``r_i: => p`` / ``=> ~p`` alternating (``same-head``; ``=> [O]p`` with
    ``mode="O"``), and with the superiority chain ``r_0 > r_1 > ...`` (``sup-chain``): the
    cases where a per-(attack, supporter) table of no team defeat is quadratic."""
    from ddlc.lang.theory import GLit, GRule, Kind, Theory

    p = GLit("p")
    rules = tuple(GRule(f"r{i}", f"r{i}", Kind.DEFEASIBLE, mode, (),
                        (p if i % 2 == 0 else p.complement(),)) for i in range(n))
    sup = tuple((f"r{i}", f"r{i + 1}") for i in range(n - 1)) if kind == "sup-chain" else ()
    return Theory(rules=rules, superiority=sup)


NO_TEAM_ROWS = ("same-head", "sup-chain")


def one_family(family: str, rules: int, sem: dict) -> dict:
    """Run in a subprocess: build, index, reason; report times and peak memory."""
    import numpy  # noqa: F401  (before the clock: the engine's bulk helpers import it lazily)

    from ddlc.reason import engine_class, families
    from ddlc.reason.conclusions import Semantics

    sem = dict(sem)
    engine_cls = engine_class(sem.pop("engine", "native"))
    mode = sem.pop("mode", None)
    t0 = time.perf_counter()
    if family in NO_TEAM_ROWS:
        params: tuple = (rules,)
        theory = no_team_stress(family, rules, mode)
    else:
        params = families.for_size(family, rules)
        theory = families.build(family, *params)
    t1, c1 = time.perf_counter(), time.process_time()
    engine = engine_cls(theory, Semantics(**sem))
    t2, c2 = time.perf_counter(), time.process_time()
    concl = engine.reason([])
    t3, c3 = time.perf_counter(), time.process_time()
    return {
        "cpu_s": c3 - c1,
        "index_cpu_s": c2 - c1,
        "reason_cpu_s": c3 - c2,
        "params": list(params),
        "rules": len(theory.rules),
        "build_s": t1 - t0,
        "index_s": t2 - t1,
        "reason_s": t3 - t2,
        "total_s": t3 - t1,
        "keys": len(concl.proved),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def run_family(family: str, rules: int, sem: dict, timeout: float) -> dict | None:
    res = run_one(__file__, family, rules, sem, timeout)
    if isinstance(res, str):
        print(f"{family} {rules}: {res}", file=sys.stderr)
        return None
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--max-exp", type=int, default=6, help="largest family size 10^N rules")
    ap.add_argument("--min-exp", type=int, default=3)
    ap.add_argument("--paper-only", action="store_true")
    ap.add_argument("--families", nargs="*", help="row names to run (default: all)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per family size")
    ap.add_argument("--one", nargs=3, help=argparse.SUPPRESS)
    ap.add_argument("--no-team", nargs="*", type=int, metavar="N",
                    help="only the no-team-defeat stress rows (same-head, sup-chain) at these sizes")
    ap.add_argument("--engine", default="native", help="with --no-team: native or clingo")
    ap.add_argument("--mode", default=None, choices=["O", "P"], help="with --no-team: [O] or [P] rules")
    args = ap.parse_args()
    if args.one:
        fam, rules, sem = args.one
        print(json.dumps(one_family(fam, int(rules), json.loads(sem))))
        return

    print(f"machine: {machine()}")
    if args.no_team is not None:
        head = f"[{args.mode}]p and [{args.mode}]~p" if args.mode else "p and ~p"
        print(f"\n## no team defeat, {args.engine}: n rules for {head} (fresh process per size)\n")
        print("| row | rules | index s | reason s | peak RSS MB |\n|---|---|---|---|---|")
        for name in NO_TEAM_ROWS:
            for n in args.no_team or (1000, 3000, 10000, 30000):
                r = run_family(name, n, {"team_defeat": False, "engine": args.engine, "mode": args.mode},
                               args.timeout)
                if r is None:
                    print(f"| {name} | {n} | timeout or error | | |")
                    break
                print(f"| {name} | {r['rules']} | {r['index_s']:.3f} | {r['reason_s']:.3f} "
                      f"| {r['peak_rss_mb']:.0f} |", flush=True)
        return
    p = paper_latency()
    print("\n## paper lawset (one deontic decision, fresh random facts each call)\n")
    print(f"ground rules {p['rules']}, keys {p['keys']}, index {p['index_ms']:.2f} ms")
    print(f"NativeEngine.reason: median {p['median_ms']:.3f} ms, p90 {p['p90_ms']:.3f} ms "
          f"over {p['calls']} calls (target <= 0.05 ms); speed probe {p['probe_ms'][0]:.2f} ms before, "
          f"{p['probe_ms'][1]:.2f} after, load {os.getloadavg()[0]:.2f}")
    print(f"Reasoner.reason (facts as text, parsed): median {p['median_text_ms']:.3f} ms")
    print(f"NativeEngine.reason_texts (fresh engine, same situations): median "
          f"{p['median_fast_ms']:.3f} ms, {p['fixpoints']} fixpoints in {p['calls']} calls")
    if args.paper_only:
        return

    print("\n## families (index + one reason call, fresh process per size)\n")
    head = (f"| {'family':24} | {'rules':>9} | {'index s':>8} | {'reason s':>8} | {'total s':>8} "
            f"| {'CPU s':>7} | {'growth':>6} | {'peak RSS MB':>11} |")
    print(head)
    print("|" + "|".join("-" * (len(c)) for c in head.split("|")[1:-1]) + "|")
    for name, fam, sem in ROWS:
        if args.families and name not in args.families and fam not in args.families:
            continue
        prev = None
        for e in range(args.min_exp, args.max_exp + 1):
            r = run_family(fam, 10**e, sem, args.timeout)
            if r is None:
                print(f"| {name:24} | {'10^' + str(e):>9} | {'timeout or error':>48} |")
                break
            growth = f"{r['cpu_s'] / prev:.1f}x" if prev else ""
            prev = r["cpu_s"]
            print(f"| {name:24} | {r['rules']:>9} | {r['index_s']:>8.3f} | {r['reason_s']:>8.3f} "
                  f"| {r['total_s']:>8.3f} | {r['cpu_s']:>7.3f} | {growth:>6} "
                  f"| {r['peak_rss_mb']:>11.0f} |", flush=True)


if __name__ == "__main__":
    main()
