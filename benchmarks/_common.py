"""Helpers shared by the benchmark scripts: the machine line, running one size in a subprocess,
the paper's situations and timing a call per input."""

from __future__ import annotations

import json
import os
import platform
import random
import subprocess
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path


def machine(extra: str = "") -> str:
    """CPU model, core count, Python and OS, plus ``extra`` (e.g. a solver version)."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    tail = f", {extra}" if extra else ""
    return (f"{cpu}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}{tail}, "
            f"{platform.system()} {platform.release()}; load {os.getloadavg()[0]:.2f}, "
            f"speed probe {speed_probe():.2f} ms")


def compile_ddlc(source: bool) -> str:
    """Compile ddlc's modules to bytecode before the ddlc rows are timed, as ``pip install``
    does for an installed package (the peers' Python parts are installed, so compiled).  An
    editable checkout where PYTHONDONTWRITEBYTECODE is set never writes ``__pycache__``, and
    each fresh ``ddlc`` process then compiles every module it imports (about 50 ms)."""
    import compileall

    root = str(Path(__file__).resolve().parent.parent)  # this checkout's ddlc
    if root not in sys.path:
        sys.path.insert(0, root)
    import ddlc

    pkg = Path(ddlc.__file__).parent
    if source:
        flag = os.environ.get("PYTHONDONTWRITEBYTECODE", "")
        return f"not compiled first (--source); PYTHONDONTWRITEBYTECODE={flag}"
    ok = compileall.compile_dir(str(pkg), quiet=1)
    return f"compiled first ({pkg}{'' if ok else ', with errors'})"


def speed_probe(rounds: int = 9) -> float:
    """Median ms of :func:`_probe_work`, a fixed pure-Python loop (the same instructions on
    every run and every commit).  This machine's speed swings about 2x between phases within
    one evening, load average aside; a figure printed beside the probe taken at its time says
    which phase it was measured in (a higher probe: a slower phase or a busier machine).
    Eight untimed calls first: CPython 3.11 runs a function's first calls unspecialised (its
    first seven took 5.7 ms here, the next 4.1)."""
    for _ in range(8):
        _probe_work()
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        _probe_work()
        times.append(time.perf_counter() - t0)
    return sorted(times)[rounds // 2] * 1e3


def _probe_work(n: int = 1 << 12) -> int:
    """A worklist over a bytearray and a list of counters, the shape of the native engine's
    loop (integer events, indexing, a counter reaching zero pushes more events)."""
    status = bytearray(n)
    counts = [3] * n
    stack = list(range(0, 2 * n, 3))
    push, pop = stack.append, stack.pop
    done = 0
    while stack:
        ev = pop()
        X = (ev >> 1) % n
        if status[X]:
            continue
        counts[X] -= 1
        if counts[X] == 0:
            status[X] = 1
            done += 1
        else:
            push((ev * 7 + 5) % (2 * n))
    return done


def run_one(script: str, family: str, rules: int, sem: dict, timeout: float) -> dict | str:
    """Run ``script --one FAMILY RULES SEM`` in a fresh process (its own peak memory); the last
    stdout line is its JSON result.  Returns ``"over N s"`` or ``"error: …"`` on failure."""
    cmd = [sys.executable, script, "--one", family, str(rules), json.dumps(sem)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=True)
    except subprocess.TimeoutExpired:
        return f"over {timeout:.0f} s"
    except subprocess.CalledProcessError as e:
        return "error: " + (e.stderr.strip().splitlines() or ["?"])[-1][:60]
    return json.loads(out.stdout.strip().splitlines()[-1])


#: The benchmark families of ddl-semantics §3 both engines run: (row name, family, semantics).
ROWS = [
    ("chain", "chain", {}),
    ("chain-strict", "chain-strict", {}),
    ("circle", "circle", {}),
    ("circle (well-founded)", "circle", {"well_founded": True}),
    ("levels", "levels", {}),
    ("levels- (propagation)", "levels-", {"ambiguity": "propagation"}),
    ("teams", "teams", {}),
    ("teams (no team defeat)", "teams", {"team_defeat": False}),
    ("tree k=3", "tree", {}),
    ("dag k=3", "dag", {}),
    ("mix k=9", "mix", {}),
]


def paper_situations(n: int, seed: int = 0) -> list[list[str]]:
    """``n`` random deontic decisions on the paper lawset (sign, probe cell, true cell, goal,
    visited centre or not): the facts of one decision each."""
    rng = random.Random(seed)

    def situation() -> list[str]:
        facts = ["cube", "start_cell(0)", f"goal_cell({rng.randrange(9)})",
                 f"sign({rng.choice(['white', 'yellow', 'green', 'red'])})",
                 f"in_cell({rng.randrange(9)})", f"occupies({rng.randrange(9)})"]
        if rng.random() < 0.3:
            facts.append("visited(4)")
        return facts

    return [situation() for _ in range(n)]


def per_call(call: Callable[[object], object], inputs: Iterable[object]) -> list[float]:
    """Seconds of wall clock of ``call(x)`` for each input, in order."""
    times = []
    for x in inputs:
        t = time.perf_counter()
        call(x)
        times.append(time.perf_counter() - t)
    return times
