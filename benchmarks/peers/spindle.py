"""Run SPINdle (built by ``build_spindle.sh``) on a DFL file in a fresh JVM, timed.

The JVM runs ``SpindleRun`` (this directory): load = parsing the DFL file into a theory,
index = SPINdle's regular-form transformation and defeater removal, reason =
``getConclusions``; each as wall and process-CPU seconds measured inside the JVM (the CPU of
all its threads, JIT and GC included).  From outside, :func:`run` adds the whole process:
wall from fork to exit (JVM start included), user + system CPU; peak RSS is the JVM's own
``VmHWM`` (SpindleRun reads it at the end).
"""

from __future__ import annotations

import json
from pathlib import Path

from . import dfl
from .proc import measure

MARK = "SPINDLE_RESULT "
#: SPINdle's reasoner recurses along dependency chains (well-founded circle(10^4) overflows
#: the default 8 MB thread stack), so the JVM gets a large one; the heap is the JVM default.
JVM_ARGS = ("-Xss1g",)


def classpath(build: str | Path) -> str:
    """The classpath ``build_spindle.sh`` wrote into ``build``; ValueError if it is not built."""
    cp = Path(build) / "classpath.txt"
    if not cp.is_file():
        raise ValueError(f"{build}: no classpath.txt; run benchmarks/peers/build_spindle.sh SRC {build}")
    return cp.read_text().strip()


def command(build: str | Path, path: str | Path, opts: dict[str, str],
            conclusions: str | Path | None = None, java: str = "java") -> list[str]:
    return [java, *JVM_ARGS, "-cp", classpath(build), "SpindleRun", str(path),
            str(Path(conclusions).resolve()) if conclusions else "-", *(f"{k}={v}" for k, v in opts.items())]


def run(build: str | Path, path: str | Path, sem: dict, timeout: float,
        conclusions: str | Path | None = None) -> dict | str:
    """One run: SpindleRun's JSON (``peak_mb`` included) plus ``proc_wall``, ``proc_cpu``;
    ``"over N s"`` or ``"error: ..."`` on failure."""
    opts = dfl.options(sem)
    if opts is None:
        return "error: no SPINdle option for these semantics"
    # SPINdle creates a log/ folder in its working directory: run it beside the theory file
    p = measure(command(build, Path(path).resolve(), opts, conclusions), timeout,
                cwd=str(Path(path).resolve().parent))
    if p.timed_out:
        return f"over {timeout:.0f} s"
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith(MARK)]
    if p.returncode != 0 or not lines:
        tail = (p.stderr.strip() or p.stdout.strip()).splitlines() or ["?"]
        bad = [ln for ln in tail if "Exception" in ln or "Error" in ln]
        return "error: " + (bad[0] if bad else tail[-1]).strip()[:70]
    r = json.loads(lines[-1][len(MARK):])
    r.update(proc_wall=p.wall_s, proc_cpu=p.cpu_s)
    if r.get("peak_mb", -1) < 0:  # no /proc: the outside figure, an upper bound
        r["peak_mb"] = p.peak_mb
    return r


def read_conclusions(path: str | Path) -> dict[str, set[str]]:
    """A SpindleRun conclusions file as ddlc's ``proved`` shape: key -> set of tags."""
    out: dict[str, set[str]] = {}
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.strip():
            tag, lit = line.split(" ", 1)
            out.setdefault(dfl.to_ddlc_key(lit.strip()), set()).add(tag)
    return out
