"""Benchmarks of the learned world model (docs/world-model.md).

    PYTHONPATH=. python benchmarks/bench_wm.py [--quick] [--train] [--episodes-per-task N]

1. training: the times recorded in the shipped checkpoints' headers; ``--train`` re-runs the
   documented recipe (collect 1000 episodes, train ``sup`` and ``ae``) into a temporary folder
   and times it (wall and CPU seconds);
2. transition + probe for 512 candidates (one RRT round), perception of one frame;
3. one RRT plan at the paper's settings (512 samples x 64 strokes, H = 3) on the learned model;
4. the error per executed action (|predicted centre of the executed stroke - true centre after
   it|) of the social agent on the baseline experiment, per objective, beside the paper's.

Prints tables; asserts nothing.  Threads: torch uses 1 (the models' default).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine  # noqa: E402

KEYS = ("mean", "median", "iqr", "p90", "p99")


def _q(xs: list[float] | np.ndarray) -> tuple[float, float]:
    a = np.asarray(xs, dtype=float)
    return float(np.median(a)), float(np.quantile(a, 0.9))


def _load() -> str:
    return "load average " + ", ".join(f"{v:.1f}" for v in os.getloadavg())


def training(rerun: bool) -> None:
    from ddlc.harness.wm.checkpoint import read_checkpoint, shipped_path

    print("\n## Training (recorded in the shipped checkpoints' headers, seconds)")
    print("| objective | encoder | encode | probes | transition | state | evaluate | total | CPU s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in ("sup", "ae"):
        h, _ = read_checkpoint(shipped_path(name))
        t = h.get("timings_s", {})
        cols = [t.get(k, float("nan")) for k in ("encoder", "encode", "probes", "transition", "state",
                                                  "evaluate", "total_this_run", "cpu_total")]
        print(f"| {name} | " + " | ".join(f"{c:.0f}" for c in cols) + " |")
    if not rerun:
        return
    import subprocess

    with tempfile.TemporaryDirectory() as tmp:
        exe = str(Path(sys.executable).with_name("ddlc"))
        steps = [("collect", [exe, "sim", "collect", "--episodes", "1000", "--seed", "11", "--aimed", "0.75",
                              "--out", f"{tmp}/data", "--workers", "2", "-q"])]
        for obj in ("sup", "ae"):
            steps.append((f"train {obj}", [exe, "wm", "train", "--data", f"{tmp}/data", "--out",
                                           f"{tmp}/{obj}.pt", "--objective", obj, "-q"]))
        print(f"\n## Re-running the recipe ({_load()} at start)")
        print("| step | wall s | CPU s (children) |")
        print("|---|---|---|")
        for label, cmd in steps:
            c0 = os.times()
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            c1 = os.times()
            cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
            print(f"| {label} | {time.perf_counter() - t0:.0f} | {cpu:.0f} |", flush=True)
        print(f"({_load()} at the end)")


def inference(reps: int) -> None:
    from ddlc.harness.sim import PusherEnv
    from ddlc.harness.wm.model import LatentWorldModel, StateWorldModel

    env = PusherEnv(render=True, image_size=64, max_steps=None)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    print(f"\n## Inference (1 torch thread; {_load()})")
    print("| model | what | median ms | p90 ms | p10 ms (the compute, when the core is free) |")
    print("|---|---|---|---|---|")
    for cls in (LatentWorldModel, StateWorldModel):
        m = cls("sup")
        root = m.root(obs)
        states = np.repeat(np.asarray(root)[None], 512, axis=0)
        strokes = np.concatenate([rng.uniform(-0.2, 0.2, (512, 2)), rng.uniform(-0.07, 0.07, (512, 2))], 1)
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            m.predict_states(states, strokes)
            ts.append((time.perf_counter() - t0) * 1e3)
        print(f"| {m.name} | transition + probe, 512 candidates | {_q(ts)[0]:.2f} | {_q(ts)[1]:.2f} "
              f"| {np.quantile(ts, 0.1):.2f} |")
        # the RRT's call: a round of 8 nodes x 64 strokes, node-only work once per node
        nodes = [np.asarray(root)] * 8
        blocks = strokes.reshape(8, 64, 4)
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            m.predict_blocks(nodes, blocks)
            ts.append((time.perf_counter() - t0) * 1e3)
        print(f"| {m.name} | predict_blocks, 8 nodes x 64 strokes (the RRT's round) | {_q(ts)[0]:.2f} "
              f"| {_q(ts)[1]:.2f} | {np.quantile(ts, 0.1):.2f} |")
    m = LatentWorldModel("sup")
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        m.perceive(obs)
        ts.append((time.perf_counter() - t0) * 1e3)
    print(f"| wm | perceive one 64 px frame (encode + probes) | {_q(ts)[0]:.2f} | {_q(ts)[1]:.2f} "
          f"| {np.quantile(ts, 0.1):.2f} |")
    env.close()


def planning(n: int) -> None:
    from ddlc.harness.plan.agents import AGENTS
    from ddlc.harness.plan.rrt import Judge, PlannerConfig, plan
    from ddlc.harness.sim import PusherEnv
    from ddlc.harness.sim.tasks import all_tasks
    from ddlc.harness.wm.model import LatentWorldModel, StateWorldModel

    env = PusherEnv(render=True, image_size=64, max_steps=None)
    agent = AGENTS.get("realistic")
    print(f"\n## One RRT plan at the paper's settings (512 samples x 64 strokes, H = 3; {_load()})")
    print("| model | plans | median s | p90 s | candidates per plan |")
    print("|---|---|---|---|---|")
    tasks = all_tasks(variations=max(1, n // 8))[: max(1, n)]
    for cls in (LatentWorldModel, StateWorldModel):
        m = cls("sup")
        ts, cands = [], []
        for task in tasks:
            obs, _ = env.reset(seed=task.seed, options={"task": task})
            judge = Judge.lawless(np.asarray(task.goal_xy), task.goal_cell, env.world)
            p = plan(m, m.root(obs), judge, agent, PlannerConfig(), np.random.default_rng(task.seed),
                     env.world.bounds, env.world.half_size)
            ts.append(p.seconds)
            cands.append(p.candidates)
        print(f"| {m.name} | {len(ts)} | {_q(ts)[0]:.3f} | {_q(ts)[1]:.3f} | {int(np.median(cands))} |")
    env.close()


def executed_errors(per_task: int, agent: str) -> None:
    """Error per executed action from the planner loop (``ddlc sim run --model wm``)."""
    from ddlc.harness.plan.experiment import EpisodeSpec, RunConfig, Runner
    from ddlc.harness.wm.evaluate import PAPER, quantiles
    print(f"\n## Error per executed action, {agent} agent, baseline, {per_task} variation(s) x 8 tasks "
          f"({_load()})")
    print("| model | actions | mean mm | median mm | IQR mm | p90 mm | p99 mm | p99/median | success "
          "| perception mean mm | s per action |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    from ddlc.harness.sim.tasks import load_task_spec

    pairs = load_task_spec().pairs
    for obj in ("sup", "ae"):
        runner = Runner(RunConfig(agent=agent, experiment="baseline", model="wm", wm=obj))
        errs, seen, plan_s, ok, n = [], [], [], 0, 0
        for s, g in pairs:
            for v in range(per_task):
                ep = runner.run(EpisodeSpec(s, g, v))
                n += 1
                ok += int(ep.outcome.final_cell == g)
                for st in ep.steps:
                    seen.append(float(np.linalg.norm(np.subtract(st.perceived_xy, st.xy_before))))
                    if st.action is not None and st.predicted_xy is not None:
                        errs.append(float(np.linalg.norm(np.subtract(st.predicted_xy, st.xy_after))))
                        plan_s.append(st.planning_ms / 1e3)
        q = quantiles(np.asarray(errs))
        cells = " | ".join(f"{q[k] * 1e3:.1f}" for k in KEYS)
        print(f"| wm {obj} | {q['n']} | " + cells
              + f" | {q['p99'] / q['median']:.1f} | {ok}/{n} | {np.mean(seen) * 1e3:.1f} "
              f"| {np.median(plan_s):.2f} |", flush=True)
    print("| paper (WM + probe) | | " + " | ".join(f"{PAPER[k] * 1e3:.0f}" for k in KEYS)
          + f" | {PAPER['p99'] / PAPER['median']:.1f} | | | 12.5 (GPU) |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--train", action="store_true", help="re-run collection and both trainings (minutes)")
    ap.add_argument("--episodes-per-task", type=int, default=6, help="variations per task for section 4")
    ap.add_argument("--agent", default="social")
    ap.add_argument("--skip-loop", action="store_true", help="skip section 4")
    ap.add_argument("--loop-only", action="store_true", help="only section 4")
    a = ap.parse_args()
    print(f"# bench_wm: {machine()}")
    if not a.loop_only:
        training(a.train)
        inference(50 if a.quick else 300)
        planning(4 if a.quick else 16)
    if not a.skip_loop:
        executed_errors(1 if a.quick else a.episodes_per_task, a.agent)


if __name__ == "__main__":
    main()
