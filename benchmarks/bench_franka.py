"""The Franka embodiment's speed: one stroke simulated (the arm's whole approach, push, lift and
return, no rendering), a frame at 64 and 224 px, a step with a frame, candidate strokes, and
collection throughput; paddle strokes timed in the same run for comparison.  Prints a table
(targets from issue 24) and the machine's load average beside it.  ``--profile`` prints only
where a stroke's CPU time goes: waypoint IK, Cartesian IK, the servo loop's physics steps, the
settle and park, with the physics steps and DLS iterations per stroke.

    PYTHONPATH=. MUJOCO_GL=egl python benchmarks/bench_franka.py [--quick] [--profile]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402

from benchmarks.bench_sim import row, timed  # noqa: E402
from ddlc.harness.sim import gl, make_env  # noqa: E402
from ddlc.harness.sim.collect import CollectConfig, aimed_stroke, collect  # noqa: E402


def loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "n/a"


def profile(console: Console, n: int) -> None:
    """CPU time per stroke in each part of the push controller (``time.process_time``)."""
    from ddlc.harness.sim import franka_control, franka_env

    cls = franka_env.FrankaPushEnv
    parts = {"_solve": "waypoint IK (3 waypoints, up to 60 DLS steps each)",
             "_line_traj": "Cartesian IK (a DLS knot every 5 physics steps)",
             "_run": "servo loop: physics steps, feed-forward, contact sensor",
             "_finish": "settle (cube at rest) and park"}
    spent = dict.fromkeys(parts, 0.0)
    calls = {"dls": 0}
    originals = {name: getattr(cls, name) for name in parts}

    def wrap(name: str, f):  # type: ignore[no-untyped-def]
        def g(self, *a, **k):  # type: ignore[no-untyped-def]
            t = time.process_time()
            try:
                return f(self, *a, **k)
            finally:
                spent[name] += time.process_time() - t
        return g

    dls = franka_control.ArmKinematics.dls_step

    def counted(self, *a, **k):  # type: ignore[no-untyped-def]
        calls["dls"] += 1
        return dls(self, *a, **k)

    env = make_env("franka", render=False, max_steps=None)
    env.reset(seed=0)
    state = env.get_state()
    rng = np.random.default_rng(0)
    strokes = [aimed_stroke(env, rng, CollectConfig()) for _ in range(n)]
    env.step(strokes[0])
    for name, f in originals.items():
        setattr(cls, name, wrap(name, f))
    franka_control.ArmKinematics.dls_step = counted
    steps = 0
    try:
        t0 = time.process_time()
        for s in strokes:
            env.set_state(state)
            info = env.step(s)[4]
            steps += int(round((info["time"] - state.time) / env.model.opt.timestep))
        total = time.process_time() - t0
    finally:
        for name, f in originals.items():
            setattr(cls, name, f)
        franka_control.ArmKinematics.dls_step = dls
        env.close()
    t = Table(title=f"where a Franka stroke's CPU time goes ({n} aimed strokes, load {loadavg()})")
    for c in ("part", "ms per stroke", "share"):
        t.add_column(c, justify="left" if c == "part" else "right")
    for name, label in parts.items():
        t.add_row(label, f"{1e3 * spent[name] / n:.2f}", f"{spent[name] / total:.0%}")
    rest = total - sum(spent.values())
    t.add_row("the rest (stroke set-up, state restore, observation)", f"{1e3 * rest / n:.2f}",
              f"{rest / total:.0%}")
    t.add_row("total", f"{1e3 * total / n:.2f}", "100%")
    console.print(t)
    console.print(f"per stroke: {steps / n:.0f} physics steps of {env.model.opt.timestep * 1e3:.0f} ms, "
                  f"{calls['dls'] / n:.0f} DLS iterations")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--profile", action="store_true", help="only the stroke's CPU split")
    args = ap.parse_args()
    n = 20 if args.quick else 60
    console = Console()
    console.print(f"load average before: {loadavg()}")
    if args.profile:
        profile(console, 2 * n)
        console.print(f"load average after: {loadavg()}")
        return
    t = Table(title=f"ddlc Franka benchmarks (MUJOCO_GL={gl.backend()}, {os.cpu_count()} CPUs)")
    for c in ("what", "median", "p90", "mean", "unit", "target"):
        t.add_column(c, justify="left" if c in ("what", "target") else "right")

    sim_s: dict[str, list[float]] = {}
    cpu_ms: dict[str, float] = {}
    outcomes: Counter[str] = Counter()
    for emb in ("franka", "paddle"):
        env = make_env(emb, render=False, max_steps=None)
        env.reset(seed=0)
        state = env.get_state()
        rng = np.random.default_rng(0)
        strokes = [aimed_stroke(env, rng, CollectConfig()) for _ in range(64)]
        it = iter(range(10**9))
        sims: list[float] = []

        def stroke(env=env, state=state, strokes=strokes, it=it, sims=sims, emb=emb) -> None:
            env.set_state(state)
            _, _, _, _, info = env.step(strokes[next(it) % len(strokes)])
            sims.append(info["time"] - state.time)
            if emb == "franka":
                outcomes[info.get("outcome", "ok")] += 1

        reps = n if emb == "franka" else 10 * n
        cpu0 = time.process_time()
        row(t, f"{emb}: one stroke, no rendering (aimed)", timed(stroke, reps),
            "<= 50 ms" if emb == "franka" else "<= 10 ms")
        cpu_ms[emb] = 1e3 * (time.process_time() - cpu0) / (reps + 1)
        sim_s[emb] = sims
        if emb == "franka":
            batch = np.asarray(strokes[:8])
            per = [x / len(batch) for x in timed(lambda env=env, s=state, b=batch: env.simulate_strokes(s, b),
                                                  max(2, n // 10))]
            row(t, "franka: simulate_strokes, per candidate (8 per call)", per, "")
        env.close()

    for size in (64, 224):
        p = make_env("paddle", render=True, image_size=size, max_steps=None)
        p.reset(seed=0)
        row(t, f"paddle: frame {size}x{size}", timed(p.render, 10 * n), "")
        p.close()
        r = make_env("franka", render=True, image_size=size, max_steps=None)
        r.reset(seed=0)
        row(t, f"franka: frame {size}x{size} (arm parked)", timed(r.render, 10 * n), "<= 5 ms")
        if size == 64:
            rs = r.get_state()
            rng = np.random.default_rng(1)
            strokes = [aimed_stroke(r, rng, CollectConfig()) for _ in range(16)]
            it2 = iter(range(10**9))

            def step64(r=r, rs=rs, strokes=strokes, it2=it2) -> None:
                r.set_state(rs)
                r.step(strokes[next(it2) % len(strokes)])

            row(t, "franka: step with a 64x64 frame", timed(step64, n), "")
        r.close()

    episodes = 4 if args.quick else 8
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            rep = collect(Path(d), episodes, CollectConfig(steps=12, embodiment="franka"), workers=workers,
                          progress=False)
            wall = time.perf_counter() - t0
        t.add_row(f"franka: collect {episodes} x 12 strokes, 64 px, {workers} worker(s)",
                  f"{rep.strokes_per_s:.1f}", "", "", "strokes/s", f"{wall:.1f} s incl. start-up")
    console.print(t)
    for emb, s in sim_s.items():
        console.print(f"{emb}: one stroke = {statistics.median(s):.2f} s simulated (median of {len(s)}), "
                      f"{cpu_ms[emb]:.2f} ms of CPU time (mean; the wall time less waiting for a core)")
    console.print(f"franka stroke outcomes in the timing loop: {dict(outcomes)}")
    console.print(f"load average after: {loadavg()}")


if __name__ == "__main__":
    main()
