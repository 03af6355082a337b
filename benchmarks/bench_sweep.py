"""Sweep executors: local pool speedup (1 vs N workers) and Ray's overhead per episode task.

    PYTHONPATH=. python benchmarks/bench_sweep.py --variations 3 --workers 2 --out runs/bench-sweep

Runs the social agent (``--agent``) on the baseline at the paper's planner settings (analytic model, 512
samples x 64 strokes), one episode per task: a whole sweep on the local pool with 1 and with
``--workers`` workers (wall time, speedup); then tasks submitted one at a time to the local pool
and to a local Ray with 1 CPU: the round trip minus the episode's own time (measured in the
worker) is the executor's overhead per task (``--batch`` episodes each). Prints two tables.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from ddlc.experiments.sweep import LocalExecutor, RayExecutor, load_spec, ray_available, run_sweep

SPEC = """
[sweep]
name = "bench"
batch = {batch}
tasks = "all"
variations = {variations}
[[grid]]
agent = "{agent}"
"""


def serial_overhead(spec, ex, n: int) -> tuple[float, float]:
    """Median (round trip − the task's own time) and median own time over ``n`` one-at-a-time
    tasks, after one warm-up task (worker start, runner construction)."""
    from ddlc.experiments.sweep import plan_tasks

    with tempfile.TemporaryDirectory() as tmp:
        tasks, _ = plan_tasks(spec, Path(tmp))
    over, own = [], []
    with ex:
        for i, t in enumerate(tasks[: n + 1]):
            t0 = time.perf_counter()
            fut = ex.submit(t)
            [(_, value, exc)] = ex.wait([fut])
            rt = time.perf_counter() - t0
            if exc is not None:
                raise exc
            if i:
                over.append(rt - value[1])
                own.append(value[1])
    return statistics.median(over), statistics.median(own)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--variations", type=int, default=6)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--serial", type=int, default=12, help="tasks timed one at a time")
    ap.add_argument("--out", default="runs/bench-sweep")
    ap.add_argument("--no-ray", action="store_true")
    ap.add_argument("--batch", type=int, default=1, help="episodes per task (paper.toml: 4)")
    ap.add_argument("--agent", default="social", help="e.g. oracle: physics rollouts, ~3 s episodes")
    a = ap.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    out = Path(a.out)
    shutil.rmtree(out, ignore_errors=True)
    with tempfile.TemporaryDirectory() as tmp:
        sp_path = Path(tmp) / "bench.toml"
        sp_path.write_text(SPEC.format(variations=a.variations, batch=a.batch, agent=a.agent))
        spec = load_spec(sp_path)
        print("| run | workers | episodes | wall s (incl. pool start) | speedup vs 1 | episode s (mean) |")
        print("|---|---|---|---|---|---|")
        base = None
        for n in (1, a.workers):
            res = run_sweep(spec, out / f"local-{n}", LocalExecutor(n), fsync=False)
            base = base or res.seconds
            print(f"| local pool | {n} | {res.written} | {res.seconds:.1f} | {base / res.seconds:.2f}x | "
                  f"{statistics.mean(res.episode_seconds):.2f} |")
        print()
        print(f"| executor | tasks timed ({a.batch} episode(s) of {a.agent} each) | overhead per task "
              "(median) | task's own time (median) | overhead % |")
        print("|---|---|---|---|---|")
        exs = [("local pool (1 worker)", LocalExecutor(1))]
        if not a.no_ray and ray_available() is None:
            exs.append(("ray (local, 1 CPU)", RayExecutor(num_cpus=1)))
        for name, ex in exs:
            o, e = serial_overhead(spec, ex, a.serial)
            print(f"| {name} | {a.serial} | {o * 1e3:.1f} ms | {e:.3f} s | {100 * o / e:.1f}% |")
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"\nmachine: {os.cpu_count()} CPUs, load average {load} (shared with other sessions)")


if __name__ == "__main__":
    main()
