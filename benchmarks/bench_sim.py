"""Simulator speed: a stroke without rendering, a frame, a step with a frame, candidate strokes
for the planner, and dataset collection throughput.  Prints a table (targets from issue 6).

    PYTHONPATH=. python benchmarks/bench_sim.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402

from ddlc.harness.sim import gl  # noqa: E402
from ddlc.harness.sim.collect import CollectConfig, aimed_stroke, collect  # noqa: E402
from ddlc.harness.sim.env import PusherEnv  # noqa: E402


def timed(fn: Callable[[], object], n: int) -> list[float]:
    """Wall times (ms) of ``n`` calls of ``fn``, after one warm-up call."""
    fn()
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t) * 1e3)
    return out


def row(table: Table, what: str, ms: list[float], target: str, unit: str = "ms") -> None:
    med = statistics.median(ms)
    p90 = float(np.quantile(ms, 0.9))
    table.add_row(what, f"{med:.3f}", f"{p90:.3f}", f"{statistics.fmean(ms):.3f}", unit, target)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = ap.parse_args()
    n = 100 if args.quick else 500
    console = Console()

    env = PusherEnv(render=False, max_steps=None)
    env.reset(seed=0)
    state = env.get_state()
    rng = np.random.default_rng(0)
    strokes = [aimed_stroke(env, rng, CollectConfig()) for _ in range(64)]
    it = iter(range(10**9))

    def stroke() -> None:
        env.set_state(state)
        env.step(strokes[next(it) % len(strokes)])

    t = Table(title=f"ddlc sim benchmarks (MUJOCO_GL={gl.backend()}, {os.cpu_count()} CPUs)")
    for c in ("what", "median", "p90", "mean", "unit", "target"):
        t.add_column(c, justify="left" if c in ("what", "target") else "right")
    row(t, "stroke, no rendering (aimed, with contact)", timed(stroke, n), "<= 10 ms")
    sim_ms = 1e3 * (env.data.time - state.time)
    batch = np.asarray(strokes)
    per = [x / len(batch) for x in timed(lambda: env.simulate_strokes(state, batch), n // 20)]
    row(t, "simulate_strokes, per candidate (64 per call)", per, "")

    for size in (64, 224):
        r = PusherEnv(render=True, image_size=size, max_steps=None)
        r.reset(seed=0)
        row(t, f"frame {size}x{size}", timed(r.render, n), "<= 5 ms" if size == 64 else "")
        if size == 64:
            rs = r.get_state()

            def step64(r: PusherEnv = r, rs: object = rs) -> None:
                r.set_state(rs)  # type: ignore[arg-type]
                r.step(strokes[next(it) % len(strokes)])

            row(t, "step with a 64x64 frame", timed(step64, n), "")
        r.close()

    episodes = 8 if args.quick else 24
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            rep = collect(Path(d), episodes, CollectConfig(steps=12), workers=workers, progress=False)
        t.add_row(
            f"collect {episodes} x 12 strokes, 64 px, {workers} worker(s)",
            f"{rep.strokes_per_s:.0f}",
            "",
            "",
            "strokes/s",
            f"{rep.seconds:.2f} s incl. start-up",
        )
    console.print(t)
    console.print(f"one stroke = {sim_ms:.0f} ms of simulated time at dt = {env.model.opt.timestep} s")
    fidelity(console, env, 300)


def fidelity(console: Console, env: PusherEnv, n: int) -> None:
    """How far MuJoCo's result is from the planner's analytic push model (ddlc.harness.plan.models)."""
    from ddlc.harness.plan.models import push_box

    rng = np.random.default_rng(1)
    env.reset(options={"cube_xy": (0.0, 0.0)})
    state = env.get_state()
    strokes = []
    for _ in range(n):
        th = rng.uniform(0, 2 * np.pi)
        u = np.array([np.cos(th), np.sin(th)])
        side = np.array([-u[1], u[0]]) * rng.uniform(-0.06, 0.06)
        back = env.half_size / np.abs(u).max() + env.pusher_radius + 0.005 + rng.uniform(0, 0.02)
        strokes.append(np.r_[-u * back + side, u * rng.uniform(0.05, 0.09)])
    s = np.asarray(strokes)
    res = env.simulate_strokes(state, s)
    model, push = push_box(np.zeros(2), s, env.half_size, env.pusher_radius, env.clearance)
    err = np.linalg.norm(res.cube_xy - model, axis=1)
    hit, blocked = (push > 0) & ~res.blocked, res.blocked
    t = Table(title=f"MuJoCo vs analytic push model, {n} strokes (random direction and offset)")
    for c in ("strokes", "n", "median err (mm)", "p90 (mm)", "max (mm)"):
        t.add_column(c, justify="left" if c == "strokes" else "right")
    rows = (
        ("hits (start clear of the cube)", hit),
        ("misses", (push == 0) & ~blocked),
        ("start on the cube (sim: blocked)", blocked),
    )
    for name, mask in rows:
        if not mask.any():
            continue
        e = err[mask] * 1e3
        t.add_row(
            name, str(int(mask.sum())), f"{np.median(e):.2f}", f"{np.quantile(e, 0.9):.2f}", f"{e.max():.2f}"
        )
    console.print(t)


if __name__ == "__main__":
    main()
