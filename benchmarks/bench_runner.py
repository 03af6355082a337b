"""The one runner: ``ddlc sim run --jobs N`` wall time, interleaved across checkouts, and a sweep
resumed after its driver was SIGKILLed.

    PYTHONPATH=. python benchmarks/bench_runner.py --trees /path/to/before . --rounds 3

Part 1 runs the same ``sim run`` (social and deviant, every task, ``--variations`` each,
``--jobs``) in each checkout of ``--trees`` in turn, ``--rounds`` times (interleaved, so a change
in the machine's load hits both), each in a fresh process and a fresh folder; the wall time
includes start-up.  Part 2 (this checkout) starts ``ddlc sweep`` of the same episodes with
``--jobs 2``, SIGKILLs the driver once ``--kill-at`` episodes are logged, times how long its
workers outlive it, reruns the sweep and checks that every episode is logged exactly once.
The 1-minute load average is printed beside every figure.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from _common import machine  # noqa: E402
from procs import alive, children  # noqa: E402


def load() -> str:
    return Path("/proc/loadavg").read_text().split()[0]


def logged(out: Path) -> list[str]:
    return [json.loads(x)["id"] for f in sorted(out.glob("*.jsonl")) for x in f.read_text().splitlines()]


def sim_run(tree: Path, out: Path, variations: int, jobs: int) -> float:
    cmd = [sys.executable, "-m", "ddlc", "sim", "run", "--agent", "social,deviant", "--tasks", "all",
           "--variations", str(variations), "--jobs", str(jobs), "--out", str(out)]
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(tree)}
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=tree, env=env, check=True, capture_output=True)
    return time.perf_counter() - t0


def part1(trees: list[Path], rounds: int, variations: int, jobs: int) -> None:
    times: dict[Path, list[tuple[float, str]]] = {t: [] for t in trees}
    for r in range(rounds):
        for tree in trees:
            with tempfile.TemporaryDirectory() as tmp:
                before = load()
                sec = sim_run(tree, Path(tmp) / "o", variations, jobs)
                n = len(logged(Path(tmp) / "o"))
                times[tree].append((sec, f"{before}->{load()}"))
                print(f"round {r + 1}: {tree} {sec:.1f} s, {n} episodes, load {before}->{load()}", flush=True)
    print(f"\n`ddlc sim run --agent social,deviant --tasks all --variations {variations} --jobs {jobs}`, "
          f"wall s (interleaved, {rounds} rounds)")
    print("| checkout | runs (s) | median | load1 |")
    print("|---|---|---|---|")
    for tree, ts in times.items():
        med = statistics.median(s for s, _ in ts)
        print(f"| {tree} | {', '.join(f'{s:.1f}' for s, _ in ts)} | {med:.1f} | "
              f"{'; '.join(lo for _, lo in ts)} |")


SPEC = """[sweep]
name = "resume"
batch = 2
tasks = "all"
variations = {variations}
[[grid]]
agent = ["social", "deviant"]
"""


def part2(variations: int, kill_at: int) -> None:
    root = Path(__file__).resolve().parent.parent
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(root)}
    with tempfile.TemporaryDirectory() as tmp:
        spec, out = Path(tmp) / "spec.toml", Path(tmp) / "o"
        spec.write_text(SPEC.format(variations=variations))
        cmd = [sys.executable, "-m", "ddlc", "sweep", str(spec), "--out", str(out), "--jobs", "2"]
        l0 = load()
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        while not out.exists() or len(logged(out)) < kill_at:
            time.sleep(0.05)
        workers = children(proc.pid, b"spawn_main")
        proc.kill()
        proc.wait()
        killed = time.perf_counter()
        while [w for w in workers if alive(w)]:
            time.sleep(0.005)
        gone = time.perf_counter() - killed
        before = len(logged(out))
        t1 = time.perf_counter()
        r = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, check=True)
        resumed = time.perf_counter() - t1
        ids = logged(out)
        found = re.search(r"\d+ episodes written, \d+ already logged, \d+ failed, \d+ retried",
                          " ".join(r.stderr.split()))
        summary = found.group(0) if found else "?"
    print(f"\nsweep of 2 agents x 8 tasks x {variations} variations, `--jobs 2`, batch 2 "
          f"(load {l0} -> {load()})")
    print("| killed after | logged then | workers gone after the SIGKILL | resumed run | logged, unique |")
    print("|---|---|---|---|---|")
    print(f"| {killed - t0:.1f} s | {before} | {len(workers)} workers, {gone * 1e3:.0f} ms | "
          f"{resumed:.1f} s: {summary} | {len(ids)}, {len(set(ids))} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trees", nargs="+", type=Path, default=[Path(".")])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--variations", type=int, default=4)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--kill-at", type=int, default=20)
    ap.add_argument("--no-resume", action="store_true", help="part 1 only")
    a = ap.parse_args()
    print(machine())
    part1([t.resolve() for t in a.trees], a.rounds, a.variations, a.jobs)
    if not a.no_resume:
        part2(a.variations, a.kill_at)


if __name__ == "__main__":
    main()
