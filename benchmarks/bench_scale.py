"""Benchmark from text: each family written as DDL text, then load, index and reason timed apart.

    python benchmarks/bench_scale.py                          # native, every family, 10^3..10^6 rules
    python benchmarks/bench_scale.py --engines native clingo --max-exp 5
    python benchmarks/bench_scale.py --families chain mix --engines clingo paper-asp \\
        --asp-encoding /tmp/ddl_asp                           # the paper's ASP encoding beside clingo
    python benchmarks/bench_scale.py --engines ddlc paper-asp spindle --sizes 10000 100000 \\
        --asp-encoding DDL_ASP --spindle SPINDLE_BUILD --output --repeat 3   # issue 25's side by side

For every family of ddl-semantics.md §3 (the rows of ``_common.ROWS``) and size, the parent
process writes the theory as a ``.ddl`` file (``ddlc.lang.printer.theory``; not timed), then each
engine runs in a fresh subprocess with a wall-clock limit:

* ``load``: ``ddlc.lang.lawset.analyse`` on the file (read, parse, ground, check; split into
  ``parse``/``ground``/``check`` columns), failing on any error as ``load_lawset`` does;
* ``index``: ``NativeEngine(theory)`` or ``ClingoEngine(theory)`` (for clingo: writing the
  facts and grounding the meta-program);
* ``reason``: one ``reason([])`` call, including the ``Conclusions`` value;
* ``load``, ``index``, ``reason``, ``CPU s``: process CPU seconds of each step and of all
  three (steadier than wall clock on a shared machine); ``parse``/``ground``/``check``: the
  wall-clock split of ``load``; ``wall s``: wall clock of all three; ``peak MB``: the
  subprocess's maximum RSS (``VmHWM`` at its end);
* ``proc CPU``, ``proc wall``: the whole child process measured from outside (``wait4``):
  interpreter or JVM start, imports and the three steps; what "end to end from text" costs a
  user who runs the engine on a file.

``paper-asp`` is the ASP encoding the paper's stack used (Governatori's Defeasible-Deontic-Logic
repository, ``Basic/defeasible-ab.asp``; pass a checkout with ``--asp-encoding``, it is not part
of ddlc).  The parent writes the same theory as that encoding's facts (``atom/1``, ``fact/1``,
``strictRule/2``, ``defeasibleRule/2``, ``defeater/2``, ``body/2``, ``superior/2``); ``load`` is
clingo parsing the encoding and the facts, ``index`` grounding (which, with facts known, also
computes the whole extension), ``reason`` one solve.  Its process (``peers/paper_asp.py``) imports
the standard library and clingo only, not this script's modules (which import ddlc).  It has
no well-founded, no-team-defeat
row of its own, so only default-semantics rows (and ``levels-`` under its propagation file
``defeasible-ap.asp``) run it.

``spindle`` is SPINdle 2.2.x (H.-P. Lam, NICTA), built from its public source by
``benchmarks/peers/build_spindle.sh SRC BUILD`` and passed as ``--spindle BUILD``.  The parent
writes the same theory as DFL (``benchmarks/peers/dfl.py``); a fresh JVM runs
``benchmarks/peers/SpindleRun.java``: ``load`` parsing the DFL file, ``index`` SPINdle's
regular-form transformation and defeater removal, ``reason`` ``getConclusions`` (process CPU
of the JVM, all threads).  SPINdle has no option without team defeat, so that row does not
run it.  ``benchmarks/peers/agree.py`` checks that the two agree on every comparable row.

``ddlc`` is the command line as a user runs it: ``ddlc reason FILE --all > FILE.out`` (the
row's semantics as options; ``ddlc-modal-all`` adds ``--modal all``), measured from outside
only.  With ``--output`` paper-asp (``#show`` of its four conclusion predicates) and SPINdle
also write every conclusion to a file; ``out lines`` counts the lines written.

Engines alternate per family and size (their order rotates with ``--repeat``), so every
ratio compares runs minutes apart at most.  The row kept is the run with the median
``proc CPU``, ``CPU min-max`` its range, ``load 1m`` the range of the 1-minute load average at
the runs' starts.  A last table gives each peer's end-to-end time (``proc CPU`` and ``proc
wall``) over ``ddlc``'s (or native's), for the rows both ran.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import ROWS, compile_ddlc, machine
from peers import dfl, spindle
from peers.paper_asp import peak_mb
from peers.proc import measure

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

ENGINES = ("native", "clingo", "paper-asp", "spindle", "ddlc", "ddlc-modal-all")
#: the four tags of the paper encoding (+D, -D, +d, -d): what ``--output`` makes it write
# ------------------------------------------------------------------ writing the inputs
def write_inputs(family: str, rules: int, where: Path, asp: bool,
                 dfl_text: bool = False) -> tuple[dict[str, Path], int]:
    """The family as DDL text (and as the paper encoding's facts, as DFL); paths by engine."""
    from ddlc.lang import printer
    from ddlc.reason import families

    theory = families.build(family, *families.for_size(family, rules))
    ddl = where / f"{family}-{rules}.ddl"
    ddl.write_text(printer.theory(theory), encoding="utf-8")
    paths = {"native": ddl, "clingo": ddl, "ddlc": ddl, "ddlc-modal-all": ddl}
    if asp:
        paths["paper-asp"] = where / f"{family}-{rules}.lp"
        paths["paper-asp"].write_text(asp_facts(theory), encoding="utf-8")
    if dfl_text:
        paths["spindle"] = where / f"{family}-{rules}.dfl"
        paths["spindle"].write_text(dfl.theory(theory), encoding="utf-8")
    return paths, len(theory.rules)


def asp_facts(theory) -> str:
    """A ground theory without modes as facts of the paper's ASP encoding."""
    from ddlc.lang.theory import Kind

    def lit(x) -> str:
        return f"non({x.atom})" if x.neg else x.atom

    kind = {Kind.STRICT: "strictRule", Kind.DEFEASIBLE: "defeasibleRule",
            Kind.DEFEATER: "defeater"}
    out = [f"atom({a})." for a in theory.atoms()]
    out += [f"fact({lit(f)})." for f in theory.facts]
    for r in theory.rules:
        if r.mode is not None or len(r.head) != 1:
            raise ValueError("the paper encoding's basic part takes rules without modes")
        rid = r.id.lower()
        out.append(f"{kind[r.kind]}({rid},{lit(r.head[0])}).")
        out += [f"body({rid},{lit(b.lit)})." for b in r.body]
    out += [f"superior({a.lower()},{b.lower()})." for a, b in theory.superiority]
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------ one measurement (child)
def one(engine: str, path: str, sem: dict, out: str | None = None) -> dict:
    from ddlc.lang.lawset import analyse
    from ddlc.reason.conclusions import Semantics

    if engine == "native":  # import only the engine measured: its start-up is part of proc CPU
        from ddlc.reason.native import NativeEngine as cls
    else:
        from ddlc.reason.asp import ClingoEngine as cls
    c0 = time.process_time()  # imports done: every timed span is the work itself
    t0 = time.perf_counter()
    split: dict[str, float] = {}
    law = analyse(path, timings=split)
    errors = [d for d in law.diagnostics if d.is_error]
    if errors:
        raise SystemExit(f"{path}: {len(errors)} errors, first: {errors[0].message}")
    t1, c1 = time.perf_counter(), time.process_time()
    load_mb = peak_mb()
    eng = cls(law.theory, Semantics(**sem))
    t2, c2 = time.perf_counter(), time.process_time()
    concl = eng.reason([])
    t3, c3 = time.perf_counter(), time.process_time()
    return {"rules": len(law.theory.rules), "load_s": t1 - t0, **{k + "_s": v for k, v in split.items()},
            "index_s": t2 - t1, "reason_s": t3 - t2, "total_s": t3 - t0,
            "load_cpu": c1 - c0, "index_cpu": c2 - c1, "reason_cpu": c3 - c2, "cpu_s": c3 - c0,
            "keys": len(concl.proved), "load_peak_mb": load_mb, "peak_mb": peak_mb()}


def _cli_flags(sem: dict) -> list[str]:
    """``ddlc reason`` options for the semantics of a row."""
    flags = ["--well-founded"] if sem.get("well_founded") else []
    if sem.get("ambiguity") == "propagation":
        flags += ["--ambiguity", "propagation"]
    if sem.get("team_defeat") is False:
        flags.append("--no-team-defeat")
    return flags


def _lines(path: Path) -> int | None:
    try:
        with open(path, "rb") as f:
            return sum(1 for _ in f)
    except OSError:
        return None


def _run_cli(engine: str, path: Path, sem: dict, args: argparse.Namespace, out: Path) -> dict | str:
    """``ddlc reason FILE --all`` as a user runs it, its standard output a file; measured from
    outside (through ``/usr/bin/time`` for the child's own peak RSS where it exists)."""
    ddlc = Path(sys.executable).parent / "ddlc"
    base = [str(ddlc)] if ddlc.is_file() else [sys.executable, "-m", "ddlc"]
    cmd = base + ["reason", str(path), "--all", *_cli_flags(sem)]
    if engine == "ddlc-modal-all":
        cmd += ["--modal", "all"]
    timer = ["/usr/bin/time", "-f", "MAXRSS_KB %M"] if Path("/usr/bin/time").is_file() else []
    shell = " ".join(map(shlex.quote, timer + cmd)) + " > " + shlex.quote(str(out))
    p = measure(["/bin/sh", "-c", "exec " + shell], args.timeout)
    if p.timed_out:
        return f"over {args.timeout:.0f} s"
    if p.returncode != 0:
        return "error: " + (p.stderr.strip().splitlines() or ["?"])[-1][:70]
    rss = [ln.split()[1] for ln in p.stderr.splitlines() if ln.startswith("MAXRSS_KB ")]
    return {"proc_wall": p.wall_s, "proc_cpu": p.cpu_s,
            "peak_mb": int(rss[-1]) / 1024 if rss else p.peak_mb}


def run_child(engine: str, path: Path, sem: dict, args: argparse.Namespace) -> dict | str:
    """One engine on one file in a fresh process; its JSON plus the outside measurements.
    With ``--output`` (and always for the ``ddlc`` CLI rows) every conclusion goes to a file."""
    load1 = os.getloadavg()[0]
    out = path.with_suffix(f".{engine}.out") if args.output or engine.startswith("ddlc") else None
    if engine.startswith("ddlc"):
        r = _run_cli(engine, path, sem, args, out)  # type: ignore[arg-type]
    elif engine == "spindle":
        r = spindle.run(args.spindle, path, sem, args.timeout, conclusions=out)
    else:
        if engine == "paper-asp":  # a process of its own: the standard library and clingo only
            cmd = [sys.executable, str(Path(__file__).parent / "peers" / "paper_asp.py"), str(path),
                   json.dumps(sem), args.asp_encoding or "", *([str(out)] if out else [])]
        else:
            cmd = [sys.executable, __file__, "--one", engine, str(path), json.dumps(sem), str(out or "")]
        p = measure(cmd, args.timeout)
        if p.timed_out:
            r = f"over {args.timeout:.0f} s"
        elif p.returncode != 0:
            r = "error: " + (p.stderr.strip().splitlines() or ["?"])[-1][:70]
        else:
            r = json.loads(p.stdout.strip().splitlines()[-1])
            r.update(proc_wall=p.wall_s, proc_cpu=p.cpu_s)  # peak_mb: the child's own VmHWM
    if isinstance(r, dict):
        r["load1"] = load1
        if out is not None:
            r["out_lines"] = _lines(out)
            out.unlink(missing_ok=True)
    return r


# ------------------------------------------------------------------ the table (parent)
def _row(name: str, n: int, engine: str, r: dict) -> str:
    def f(k: str, w: int, d: int = 3) -> str:
        v = r.get(k)
        return f"{v:>{w}.{d}f}" if v is not None else " " * (w - 1) + "-"

    return (f"| {name:22} | {n:>8} | {engine:14} | {f('load_cpu', 7)} | {f('parse_s', 6, 2)} "
            f"| {f('ground_s', 6, 2)} | {f('check_s', 6, 2)} | {f('index_cpu', 7)} "
            f"| {f('reason_cpu', 8)} | {f('cpu_s', 7)} | {f('total_s', 7)} | {f('proc_cpu', 8)} "
            f"| {f('proc_wall', 9)} | {r.get('cpu_range', '-'):>11} | {r['peak_mb']:>7.0f} "
            f"| {f('out_lines', 9, 0)} | {r.get('load_range', '-'):>9} |")


def _paper_runs(fam: str, sem: dict) -> bool:
    return not sem or sem == {"ambiguity": "propagation"}


def _runs(engine: str, fam: str, sem: dict) -> bool:
    if engine == "paper-asp":
        return _paper_runs(fam, sem)
    if engine == "spindle":
        return dfl.options(sem) is not None
    return True


def _median(runs: list[dict]) -> dict:
    """The run with the median end-to-end CPU (the lower middle one for an even count), with
    ``cpu_range`` (min-max proc CPU over the runs) and ``load_range`` (1-min load at their starts)."""
    r = dict(sorted(runs, key=lambda r: r["proc_cpu"])[(len(runs) - 1) // 2])
    cpu = [x["proc_cpu"] for x in runs]
    load = [x["load1"] for x in runs]
    r["cpu_range"] = f"{min(cpu):.2f}-{max(cpu):.2f}"
    r["load_range"] = f"{min(load):.1f}-{max(load):.1f}"
    return r


def _ratios(results: dict[tuple[str, int], dict[str, dict]], engines: list[str]) -> None:
    base = next((e for e in ("ddlc", "native") if e in engines), None)
    peers = [e for e in engines if e != base]
    if base is None or not peers:
        return
    print(f"\nEnd to end from text, each over {base} (proc CPU, proc wall; > 1: {base} faster):\n")
    head = f"| {'family':22} | {'rules':>8} | " + " | ".join(
        f"{e + ' CPU':>15} | {e + ' wall':>16}" for e in peers) + " |"
    print(head)
    print("|" + "|".join("-" * len(c) for c in head.split("|")[1:-1]) + "|")
    for (name, n), by in results.items():
        nat = by.get(base)
        if not isinstance(nat, dict):
            continue
        cells = []
        for e in peers:
            r = by.get(e)
            if r is None:
                cells.append(f"{'-':>15} | {'-':>16}")
            elif isinstance(r, str):
                cells.append(f"{'error' if r.startswith('error') else r:>15} | {'-':>16}")
            else:
                cells.append(f"{r['proc_cpu'] / nat['proc_cpu']:>14.2f}x | "
                             f"{r['proc_wall'] / nat['proc_wall']:>15.2f}x")
        print(f"| {name:22} | {n:>8} | " + " | ".join(cells) + " |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--engines", nargs="*", default=["native"], choices=ENGINES)
    ap.add_argument("--families", nargs="*", help="row names or families to run (default: all)")
    ap.add_argument("--min-exp", type=int, default=3)
    ap.add_argument("--max-exp", type=int, default=6, help="largest size 10^N rules")
    ap.add_argument("--sizes", nargs="*", type=int, help="explicit rule counts (over the exps)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per engine and size")
    ap.add_argument("--asp-encoding", help="checkout of the paper's ASP encoding (paper-asp)")
    ap.add_argument("--spindle", help="SPINdle build folder of benchmarks/peers/build_spindle.sh")
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs per engine, family and size (order rotated; median row kept)")
    ap.add_argument("--output", action="store_true",
                    help="paper-asp and spindle write every conclusion to a file (ddlc rows always do)")
    ap.add_argument("--json", help="append every run (one JSON object a line) to this file")
    ap.add_argument("--source", action="store_true",
                    help="time the ddlc rows without ddlc's bytecode compiled first (each run then "
                         "compiles its sources where PYTHONDONTWRITEBYTECODE is set)")
    ap.add_argument("--one", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        engine, path, sem, out = args.one
        print(json.dumps(one(engine, path, json.loads(sem), out or None)))
        return

    import clingo

    if "spindle" in args.engines:
        if not args.spindle:
            ap.error("--engines spindle needs --spindle BUILD (benchmarks/peers/build_spindle.sh)")
        spindle.classpath(args.spindle)  # fails early if it is not built
    if "paper-asp" in args.engines and not args.asp_encoding:
        ap.error("--engines paper-asp needs --asp-encoding DIR")
    java = ""
    if "spindle" in args.engines:
        v = subprocess.run(["java", "-version"], capture_output=True, text=True).stderr
        java = ", " + v.splitlines()[0].replace('"', "") + ", SPINdle 2.2.2"
    print(f"machine: {machine(f'clingo {clingo.__version__}{java}')}")
    if any(e.startswith("ddlc") for e in args.engines):
        print(f"ddlc bytecode: {compile_ddlc(args.source)}")
    sizes = args.sizes or [10**e for e in range(args.min_exp, args.max_exp + 1)]
    head = (f"| {'family':22} | {'rules':>8} | {'engine':14} | {'load':>7} | {'parse':>6} "
            f"| {'ground':>6} | {'check':>6} | {'index':>7} | {'reason':>8} | {'CPU s':>7} "
            f"| {'wall s':>7} | {'proc CPU':>8} | {'proc wall':>9} | {'CPU min-max':>11} "
            f"| {'peak MB':>7} | {'out lines':>9} | {'load 1m':>9} |")
    print(head)
    print("|" + "|".join("-" * len(c) for c in head.split("|")[1:-1]) + "|", flush=True)
    failed: set[tuple[str, str]] = set()  # (row, engine) that timed out: larger sizes skipped
    results: dict[tuple[str, int], dict[str, dict | str]] = {}
    with tempfile.TemporaryDirectory(prefix="bench_scale_") as tmp:
        for name, fam, sem in ROWS:
            if args.families and name not in args.families and fam not in args.families:
                continue
            seen: set[int] = set()
            for size in sizes:
                engines = [e for e in args.engines if (name, e) not in failed and _runs(e, fam, sem)]
                if not engines:
                    break
                paths, n = write_inputs(fam, size, Path(tmp), "paper-asp" in engines,
                                        "spindle" in engines)
                if n in seen:  # teams and tree only reach some sizes
                    continue
                seen.add(n)
                for e in args.engines:
                    if (name, e) in failed and _runs(e, fam, sem):
                        results.setdefault((name, n), {})[e] = "not run"
                        print(f"| {name:22} | {n:>8} | {e:14} | "
                              f"{'not run: over the limit at a smaller size':>140} |", flush=True)
                runs: dict[str, list[dict | str]] = {e: [] for e in engines}
                for k in range(args.repeat):
                    shift = k % len(engines)
                    for e in engines[shift:] + engines[:shift]:
                        if (name, e) in failed:
                            continue
                        r = run_child(e, paths[e], sem, args)
                        if args.json:
                            with open(args.json, "a", encoding="utf-8") as f:
                                f.write(json.dumps({"row": name, "rules": n, "engine": e, "round": k,
                                                    "result": r}) + "\n")
                        if isinstance(r, str):
                            failed.add((name, e))
                        runs[e].append(r)
                for e in engines:
                    bad = [r for r in runs[e] if isinstance(r, str)]
                    if bad:
                        results.setdefault((name, n), {})[e] = bad[0]
                        print(f"| {name:22} | {n:>8} | {e:14} | {bad[0]:>140} |", flush=True)
                    elif runs[e]:
                        r = _median(runs[e])  # type: ignore[arg-type]
                        results.setdefault((name, n), {})[e] = r
                        print(_row(name, n, e, r), flush=True)
                for p in set(paths.values()):
                    p.unlink()
    _ratios(results, args.engines)

if __name__ == "__main__":
    main()
