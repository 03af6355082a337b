"""The paper's ASP encoding (``defeasible-ab.asp`` / ``-ap.asp`` under clingo) timed in a process
of its own: ``python peers/paper_asp.py FACTS SEM_JSON ENCODING_DIR [OUT]`` prints one JSON line.

The process imports the standard library and clingo only, so the encoding's end-to-end CPU is
its interpreter, clingo and the work, not ddlc's modules (bench_scale.py's own child imports
them).  ``peak_mb`` is also the in-process rows' peak (bench_scale.one).
"""

from __future__ import annotations

import json
import resource
import sys
import time
from pathlib import Path

#: only the conclusions, shown as clingo prints them (one atom a line)
PAPER_SHOW = "#show definite/1. #show definiteRefuted/1. #show defeasible/1. #show refuted/1.\n"


def peak_mb() -> float:
    """This process's peak RSS since its exec (``VmHWM``; ``ru_maxrss`` would also count the
    parent's RSS at the fork, which Linux carries over the exec)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run(path: str, sem: dict, asp_dir: str, out: str | None = None) -> dict:
    """Load, ground and solve ``path`` (the encoding's facts) with the encoding; the timings."""
    import clingo

    part = "defeasible-ap.asp" if sem.get("ambiguity") == "propagation" else "defeasible-ab.asp"
    c0 = time.process_time()
    t0 = time.perf_counter()
    ctl = clingo.Control(["--warn=none"])
    ctl.load(str(Path(asp_dir) / "Basic" / part))
    ctl.load(path)
    if out:
        ctl.add("base", [], PAPER_SHOW)
    t1, c1 = time.perf_counter(), time.process_time()
    ctl.ground([("base", [])])
    t2, c2 = time.perf_counter(), time.process_time()
    n = [0]

    def on_model(m) -> None:
        if out:
            syms = m.symbols(shown=True)
            n[0] = len(syms)
            with open(out, "w", encoding="utf-8") as f:
                f.write("\n".join(map(str, syms)) + "\n")
        else:
            n[0] = len(m.symbols(atoms=True))

    ctl.solve(on_model=on_model)
    t3, c3 = time.perf_counter(), time.process_time()
    return {"rules": None, "load_s": t1 - t0, "index_s": t2 - t1, "reason_s": t3 - t2,
            "total_s": t3 - t0, "load_cpu": c1 - c0, "index_cpu": c2 - c1, "reason_cpu": c3 - c2,
            "cpu_s": c3 - c0, "keys": n[0], "load_peak_mb": None, "peak_mb": peak_mb()}


if __name__ == "__main__":
    if len(sys.argv) not in (4, 5):
        raise SystemExit("usage: paper_asp.py FACTS SEM_JSON ENCODING_DIR [OUT]")
    out_file = sys.argv[4] if len(sys.argv) > 4 else None
    print(json.dumps(run(sys.argv[1], json.loads(sys.argv[2]), sys.argv[3], out_file)))
