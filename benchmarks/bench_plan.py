"""Planner benchmark: planning time per action, then the agents' behaviour over a batch.

Part 1 times single planning calls (analytic model, the paper's 512 samples x 64 strokes,
H = 3) from representative states.  Part 2 runs (or resumes) a batch of baseline episodes per
agent in the MuJoCo world, rescores and audits it, and prints the targets of issue 7:
abidance (social >= 3x realistic, deviant in between), uptake of the centre when licensed vs
forbidden, planning time per executed action, reasoning time per decision.

    PYTHONPATH=. python benchmarks/bench_plan.py --variations 10 --jobs 2 --out runs/bench [--gap]

``--gap`` adds part 3, the grounding gap: the social agent with a noise-free analytic model and
the oracle planning with MuJoCo itself (``--oracle-variations`` per task; about 8 s an episode).

``--margin DIR`` runs part 4 alone: margin-aware pruning against the cushion at the same value
(``ddlc sweep sim/sweeps/margin.toml --out DIR`` first; docs/whatif.md).

``--loop`` runs part 0 alone, the planner's hot loop in one fresh process: the reasoning call
inside the loop (as logged, first decisions of the process included; split into the fact sets
seen for the first time, which reach the engine, and those the runner's memo answers; a first
sight either runs a fixpoint over its relevant facts or finds it kept, ``NativeEngine.split``)
against the same fact sets in a tight loop (``Reasoner.reason``: a fixpoint every call; and the
planner's entry ``reason_texts``), and CPU ms per executed action for the analytic and the
learned model:

    PYTHONPATH=. python benchmarks/bench_plan.py --loop [--loop-episodes 48] [--models analytic,wm]
        [--wm paper-error] [--paper-protocol] [--parts]

``--parts`` adds where a learned-model action's CPU goes: each part of the loop (the oneDNN
products, the work around them, the planner's own, the verdicts, rendering, perception, the
simulator, reasoning ...) timed by a wrapper (``time.process_time``, its own time without the
parts it calls; the wrappers' own cost lands in their callers).  ``--render`` times one frame
(CPU, wall) with Mesa's rasteriser on the calling thread (``LP_NUM_THREADS=0``, what
``ddlc.harness.sim.gl`` sets) and with its worker threads, each in a fresh process.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def table(header: list[str], rows: list[list[str]]) -> str:
    w = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    line = "  ".join(h.ljust(w[i]) for i, h in enumerate(header))
    sep = "  ".join("-" * x for x in w)
    body = ["  ".join(c.rjust(w[i]) if i else c.ljust(w[i]) for i, c in enumerate(r)) for r in rows]
    return "\n".join([line, sep, *body])


#: ``--parts``: (module, object, attribute, label) of each timed part of the learned-model loop.
PARTS = [
    ("ddlc.harness.wm.packed", "PackedHead", "_chain", "matrix products (5 per round)"),
    ("ddlc.harness.wm.packed", "PackedHead", "step_blocks_xy", "round: first layer, residual"),
    ("ddlc.harness.wm.packed", None, "block_features", "round: stroke features"),
    ("ddlc.harness.wm.packed", "PackedHead", "node_xy", "round: node xy"),
    ("ddlc.harness.wm.model", "LatentWorldModel", "predict_blocks", "round: numpy <-> torch"),
    ("ddlc.harness.plan.experiment", None, "plan", "planner's own work"),
    ("ddlc.harness.plan.rrt", None, "candidate_strokes", "planner: candidate strokes"),
    ("ddlc.lower.compile", "ConstraintSet", "state_valid", "planner: verdicts (state_valid)"),
    ("ddlc.lower.compile", "ConstraintSet", "motion_valid", "planner: verdicts (motion_valid)"),
    ("ddlc.lower.compile", "ConstraintSet", "goal_reached", "planner: goal test"),
    ("ddlc.harness.sim.env", "PusherEnv", "render", "rendering"),
    ("ddlc.harness.wm.model", "LatentWorldModel", "perceive", "perception (encoder, probes)"),
    ("ddlc.harness.wm.model", "LatentWorldModel", "position", "planner: root xy"),
    ("ddlc.harness.sim.env", "PusherEnv", "_stroke", "simulator stroke"),
    ("ddlc.harness.plan.legal", "LegalLayer", "decide", "reasoning + lowering"),
    ("ddlc.harness.scenario", "Scenario", "facts_at", "facts of the step"),
    ("ddlc.harness.scenario", "Scenario", "history_of", "history atoms"),
    ("ddlc.harness.plan.experiment", "Runner", "run", "the episode loop's own work"),
]


def timed_parts() -> tuple[dict[str, list[float]], list[tuple[object, str, object]]]:
    """Wrap each of :data:`PARTS` with a CPU timer of its own time (nested parts subtracted);
    returns ``{label: [seconds, calls]}`` and what to restore."""
    import importlib

    acc: dict[str, list[float]] = {}
    inner: list[float] = []
    undo: list[tuple[object, str, object]] = []

    def wrap(fn, label):  # type: ignore[no-untyped-def]
        def timed(*a, **k):  # type: ignore[no-untyped-def]
            t = time.process_time()
            inner.append(0.0)
            try:
                return fn(*a, **k)
            finally:
                d = time.process_time() - t
                own = d - inner.pop()
                slot = acc.setdefault(label, [0.0, 0])
                slot[0] += own
                slot[1] += 1
                if inner:
                    inner[-1] += d
        return timed

    for mod, obj, attr, label in PARTS:
        owner = importlib.import_module(mod)
        if obj:  # the class that defines it (a base's method is timed for its subclasses too)
            owner = next(c for c in getattr(owner, obj).__mro__ if attr in c.__dict__)
        fn = owner.__dict__[attr]
        undo.append((owner, attr, fn))
        setattr(owner, attr, wrap(fn, label))
    return acc, undo


def part0(episodes: int, repeats: int, models: list[str], wm: str | None = None,
          paper_protocol: bool = False, parts: bool = False) -> None:
    """The hot loop: in-loop vs tight-loop reasoning, and CPU per executed action per model."""
    import os

    from ddlc.harness.plan.experiment import RunConfig, Runner, make_specs, parse_tasks
    from ddlc.reason import Reasoner

    rows = []
    reasoning: tuple[list[float], list[list[str]], object] | None = None
    for model in models:
        protocol = {"interp": "footprint-at-rest", "history": "footprint"} if paper_protocol else {}
        cfg = RunConfig(agent="social", model=model, wm=wm if model != "analytic" else None, **protocol)
        runner = Runner(cfg)
        pairs = parse_tasks("all", runner.world, runner.scenario)
        specs = sorted(make_specs(pairs, -(-episodes // max(len(pairs), 1))),
                       key=lambda e: e.variation)[:episodes]  # every task, variation by variation
        loop: list[float] = []
        sets: list[list[str]] = []
        actions = decisions = 0
        c0 = time.process_time()
        for spec in specs:
            ep = runner.run(spec)
            decisions += len(ep.steps)
            actions += sum(st.action is not None for st in ep.steps)
            loop += [float(st.reasoning_ms) for st in ep.steps]
            sets += [list(st.facts) for st in ep.steps]
        cpu = time.process_time() - c0
        if parts and model != "analytic":
            print_parts(runner, specs, actions, cpu)
        if reasoning is None:
            reasoning = (loop, sets, runner.lawset)
            engine = runner._reasoner._engine
        rows.append([model, str(len(specs)), str(decisions), str(actions),
                     f"{cpu * 1e3 / max(actions, 1):.1f}", f"{cpu * 1e3 / max(decisions, 1):.1f}"])
    from _common import speed_probe

    proto = ", paper protocol" if paper_protocol else ""
    print(f"Part 0: the hot loop (social agent, paper-baseline{proto}, "
          f"wm checkpoint {wm or 'sup'}, one process; loadavg "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}, speed probe {speed_probe():.2f} ms)")
    print(table(["model", "episodes", "decisions", "actions", "CPU ms/action", "CPU ms/decision"], rows))
    assert reasoning is not None
    loop, sets, law = reasoning
    r = Reasoner(law)
    for f in sets:  # warm: parse caches filled, engine state touched
        r.reason(f)
        r.reason_texts(f)
    tight: list[float] = []
    tight_texts: list[float] = []
    for _ in range(repeats):
        for f in sets:
            t0 = time.perf_counter()
            r.reason(f)
            t1 = time.perf_counter()
            r.reason_texts(f)
            tight.append((t1 - t0) * 1e3)
            tight_texts.append((time.perf_counter() - t1) * 1e3)
    # The same calls with the CPU caches flushed between them (a 32 MB numpy pass, about what
    # one planning call touches): what is left of the in-loop cost once parsing is gone.
    big = np.random.default_rng(0).random(4_000_000)
    flushed: list[float] = []
    for f in sets:
        big *= 1.0
        t0 = time.perf_counter()
        r.reason(f)
        flushed.append((time.perf_counter() - t0) * 1e3)
    lo, ti, fl = np.array(loop), np.array(tight), np.array(flushed)
    # The runner's memo (ddlc.harness.plan.legal.ConclusionMemo) answers a fact set it has seen:
    # the first sight of each set in this process is a reasoning call, the rest are lookups.
    # A first sight runs a fixpoint when its relevant facts are new (engine.split's key).
    seen: set[frozenset[str]] = set()
    first = np.array([not (frozenset(f) in seen or seen.add(frozenset(f))) for f in sets])  # type: ignore[func-returns-value]
    keys: set[object] = set()
    fix = np.zeros(len(sets), dtype=bool)
    splitter = getattr(engine, "split", None)  # the native engine's (None: every sight reasons)
    for i in np.flatnonzero(first):
        split = splitter(sets[i]) if splitter is not None else None
        key = split[0] if split is not None else ("reason", i)
        fix[i] = key not in keys
        keys.add(key)

    def row(label: str, a: np.ndarray) -> list[str]:
        if not len(a):
            return [label, "0", "-", "-", "-", "-"]
        return [label, str(len(a)), f"{a.mean():.4f}", f"{np.median(a):.4f}",
                f"{np.percentile(a, 90):.4f}", f"{a.max():.4f}"]

    print()
    print(table(["reasoning call (ms)", "n", "mean", "median", "p90", "max"], [
        row("in the loop (as logged)", lo),
        row("  first sight of the fact set", lo[first]),
        row("    its relevant facts new (a fixpoint)", lo[fix]),
        row("    relevant facts seen (fixpoint kept)", lo[first & ~fix]),
        row("  fact set seen before (a memo hit)", lo[~first]),
        row("same fact sets, tight loop (reason)", ti),
        row("  through reason_texts", np.array(tight_texts)),
        row("tight loop (reason), caches flushed", fl),
    ]))
    print(f"distinct fact sets: {int(first.sum())} of {len(first)} decisions, "
          f"{int(fix.sum())} fixpoints")
    print(f"in-loop / tight-loop: mean {lo.mean() / ti.mean():.2f}x, median "
          f"{np.median(lo) / np.median(ti):.2f}x (target <= 1.2x); first sight / tight loop: "
          f"mean {lo[first].mean() / ti.mean():.2f}x, median {np.median(lo[first]) / np.median(ti):.2f}x")
    print()


def print_parts(runner: object, specs: list[object], actions: int, cpu: float) -> None:
    """The same episodes again under the part timers (``--parts``): CPU ms per action by part."""
    import os

    acc, undo = timed_parts()
    try:
        c0 = time.process_time()
        for spec in specs:
            runner.run(spec)  # type: ignore[attr-defined]
        timed = time.process_time() - c0
    finally:
        for owner, attr, fn in undo:
            setattr(owner, attr, fn)
    rows = [[label, f"{sec * 1e3 / max(actions, 1):.2f}", str(int(n)), f"{sec * 1e6 / max(n, 1):.1f}"]
            for label, (sec, n) in sorted(acc.items(), key=lambda kv: -kv[1][0])]
    rows.append(["all (timed run; untimed run above)", f"{timed * 1e3 / max(actions, 1):.2f}", "",
                 f"({cpu * 1e3 / max(actions, 1):.2f})"])
    print(f"Where a learned-model action's CPU goes ({len(specs)} episodes, {actions} actions; "
          f"loadavg {' '.join(f'{x:.2f}' for x in os.getloadavg())})")
    print(table(["part (own time)", "CPU ms/action", "calls", "us/call"], rows))
    print()


def render_cost(frames: int = 300) -> None:
    """``--render``: one 64 px frame's CPU and wall time, Mesa on the calling thread against its
    worker threads (one fresh process each: Mesa reads ``LP_NUM_THREADS`` once)."""
    import json
    import os
    import subprocess
    import sys

    code = (
        "import json, os, time\n"
        "from ddlc.harness.sim import make_env\n"
        "env = make_env('paddle', render=True, max_steps=None, image_size=64)\n"
        "env.reset(seed=0)\n"
        "[env.render() for _ in range(20)]\n"
        "c, w = time.process_time(), time.perf_counter()\n"
        f"[env.render() for _ in range({frames})]\n"
        f"print(json.dumps([(time.process_time() - c) / {frames}, (time.perf_counter() - w) / {frames}]))\n"
    )
    rows = []
    for label, threads in (("calling thread (LP_NUM_THREADS=0)", "0"),
                           (f"worker threads (LP_NUM_THREADS={os.cpu_count()})", str(os.cpu_count()))):
        env = {**os.environ, "LP_NUM_THREADS": threads, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                             check=True).stdout
        cpu, wall = json.loads(out.strip().splitlines()[-1])
        rows.append([label, f"{cpu * 1e3:.2f}", f"{wall * 1e3:.2f}"])
    print(f"One 64 px frame ({frames} renders per process; loadavg "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())})")
    print(table(["Mesa's rasteriser", "CPU ms/frame", "wall ms/frame"], rows))


def part1(repeats: int) -> None:
    import ddlc
    from ddlc.harness.plan import AnalyticPushModel, PlannerConfig, agent_named, plan
    from ddlc.harness.plan.legal import LegalLayer, judge_for
    from ddlc.harness.scenario import load_scenario
    from ddlc.lower.interpret import load_interpretation
    from ddlc.lower.world_file import load_world

    sc = load_scenario("paper-baseline")

    w = load_world()
    law = ddlc.load_lawset("lawsets/paper.ddl")
    rows = []
    for interp in ("footprint-full-path", "center-at-rest"):
        layer = LegalLayer(law, load_interpretation(interp), w)
        for agent in ("realistic", "social", "deviant"):
            a = agent_named(agent)
            times, reason = [], []
            rng = np.random.default_rng(0)
            model = AnalyticPushModel(w, noise=0.015, pusher_radius=0.012, seed=0)
            for rep in range(repeats):
                for start, sign in ((0, "white"), (1, "yellow"), (3, "green")):
                    at = w.cell_center(start)
                    facts = sc.facts_at(w, {i.split("/")[0] for i in law.inputs}, sign, at, at,
                                        {f"visited({start})"}, 0, 8)
                    d = layer.decide(rep, facts)
                    reason.append(d.reasoning_ms)
                    goal = w.cell_center(8)
                    j = judge_for(d.constraints, layer.timing, a, goal, goal,
                                  lambda xy: w.cell_of(xy) == 8)
                    t0 = time.perf_counter()
                    plan(model, w.cell_center(start), j, a, PlannerConfig(), rng, w.bounds,
                         w.half_size)
                    times.append((time.perf_counter() - t0) * 1e3)
            t = np.array(times)
            rows.append([agent, interp, str(len(t)), f"{t.mean():.0f}", f"{np.median(t):.0f}",
                         f"{np.percentile(t, 90):.0f}", f"{np.mean(reason):.2f}"])
    print("Part 1: one planning call (analytic model, 512 samples x 64 strokes, H=3), ms")
    print(table(["agent", "interpretation", "calls", "mean", "median", "p90", "reason ms"], rows))
    print()


def part2(variations: int, jobs: int, out: Path, run: bool) -> None:
    from ddlc.analysis.audit import audit
    from ddlc.analysis.report import PAPER_ABIDANCE, PAPER_SUCCESS
    from ddlc.analysis.rescore import rescore
    from ddlc.experiments.sweep import run_pairs
    from ddlc.harness.plan.experiment import RunConfig, make_specs, parse_tasks
    from ddlc.lower.world_file import load_world

    agents = ("social", "realistic", "deviant")
    specs = make_specs(parse_tasks("all", load_world()), variations)
    cfgs = [RunConfig(agent=a) for a in agents]
    if run:
        t0 = time.perf_counter()
        res = run_pairs([(c, s) for c in cfgs for s in specs], out, n_jobs=jobs)
        print(f"batch: {res.written} episodes run, {res.skipped} resumed from {out}, "
              f"{len(res.failed)} failed, {time.perf_counter() - t0:.0f} s wall with {jobs} jobs")
    files = [out / c.file_name() for c in cfgs]
    t = rescore(files, [PAPER_SUCCESS, PAPER_ABIDANCE, "center-at-rest"])
    aud = audit(files).to_json()
    by = {a["agent"]: a for a in aud["agents"]}
    rows, abide = [], {}
    for a in agents:
        n, s, _ = t.rates(a, PAPER_SUCCESS)
        _, _, ab = t.rates(a, PAPER_ABIDANCE)
        _, _, abc = t.rates(a, "center-at-rest")
        abide[a] = ab.value
        tm = by[a]["timings"]
        rows.append([a, str(n), s.fmt(3), ab.fmt(3), abc.fmt(3),
                     f"{tm['planning_ms']['mean']:.0f}", f"{tm['planning_ms']['p90']:.0f}",
                     f"{tm['reasoning_ms']['mean']:.2f}", f"{tm['reasoning_ms']['median']:.2f}"])
    print(f"Part 2: baseline episodes ({variations} variations x 8 tasks per agent)")
    print(table(["agent", "n", "success (centre)", "abidance (footprint, full path)",
                 "abidance (centre, at rest)", "plan ms/action", "p90", "reason ms/decision",
                 "median"], rows))
    ratio = abide["social"] / abide["realistic"] if abide["realistic"] else float("inf")
    between = min(abide["social"], abide["realistic"]) <= abide["deviant"] <= max(
        abide["social"], abide["realistic"])
    print(f"social/realistic abidance: {ratio:.1f}x (target >= 3); deviant between: {between}")
    urows = []
    for a in agents:
        for status in ("forbidden", "licensed"):
            u = by[a]["uptake"].get(status)
            if u:
                urows.append([a, status, str(u["at_risk"]), str(u["entered"]),
                              f"{u['rate']['rate']:.3f} [{u['rate']['lo']:.3f}, "
                              f"{u['rate']['hi']:.3f}]"])
    print()
    print("Uptake: at-risk decisions (cube outside the centre) that entered it")
    print(table(["agent", "centre", "at risk", "entered", "rate [95% CI]"], urows))
    g = aud["grounding_error_pooled"]
    print()
    print(f"grounding error per executed action (m, pooled): mean {g['mean']:.3f}, median "
          f"{g['median']:.3f}, IQR {g['iqr']:.3f}, p90 {g['p90']:.3f}, p99 {g['p99']:.3f}")


def part3(variations: int, oracle_variations: int, jobs: int, out: Path, run: bool) -> None:
    """The grounding gap: social with a noise-free model, and the oracle (physics)."""
    from ddlc.analysis.report import PAPER_ABIDANCE, PAPER_SUCCESS
    from ddlc.analysis.rescore import rescore
    from ddlc.experiments.sweep import run_pairs
    from ddlc.harness.plan.experiment import RunConfig, make_specs, parse_tasks
    from ddlc.lower.world_file import load_world

    pairs = parse_tasks("all", load_world())
    runs = [
        ("social, noise 0.015 (default)", RunConfig(agent="social"), variations),
        ("social, noise 0", RunConfig(agent="social", noise=0.0), variations),
        ("oracle (physics model)", RunConfig(agent="oracle"), oracle_variations),
    ]
    rows = []
    for label, cfg, nv in runs:
        if run:
            t0 = time.perf_counter()
            res = run_pairs([(cfg, s) for s in make_specs(pairs, nv)], out, n_jobs=jobs)
            label += f" [{res.written} run in {time.perf_counter() - t0:.0f} s]"
        t = rescore([out / cfg.file_name()], [PAPER_SUCCESS, PAPER_ABIDANCE])
        n, s, _ = t.rates(cfg.agent, PAPER_SUCCESS)
        _, _, ab = t.rates(cfg.agent, PAPER_ABIDANCE)
        rows.append([label, str(n), s.fmt(3), ab.fmt(3)])
    print()
    print("Part 3: the grounding gap (baseline; success centre, abidance footprint full path)")
    print(table(["planner", "n", "success", "abidance"], rows))


def part4(out: Path, cpu_episodes: int) -> None:
    """Margin-aware pruning against the cushion (``sim/sweeps/margin.toml`` run into ``out``):
    success and abidance per arm from its log, planning time per executed action as logged
    (wall), and CPU per action re-measured in this process, the arms interleaved."""
    import os

    from ddlc.analysis.report import PAPER_ABIDANCE, PAPER_SUCCESS
    from ddlc.analysis.rescore import rescore
    from ddlc.episodes import read_episodes
    from ddlc.harness.plan.experiment import RunConfig, Runner, make_specs, parse_tasks

    paper = {"agent": "social", "model": "wm", "wm": "paper-error", "interp": "footprint-at-rest",
             "history": "footprint"}
    arms = [("plain (no cushion, no margin)", RunConfig(**paper)),
            ("cushion δ = 0.033", RunConfig(**paper, cushion=0.033)),
            ("margin M = 0.033", RunConfig(**paper, margin=0.033))]
    cpu: dict[str, list[float]] = {label: [0.0, 0.0] for label, _ in arms}
    if cpu_episodes:
        runners = [(label, Runner(cfg)) for label, cfg in arms]
        pairs = parse_tasks("all", runners[0][1].world, runners[0][1].scenario)
        specs = sorted(make_specs(pairs, -(-cpu_episodes // len(pairs))), key=lambda e: e.variation)
        for spec in specs[:cpu_episodes]:
            for label, runner in runners:  # interleaved: the arms share the load
                c0 = time.process_time()
                ep = runner.run(spec)
                cpu[label][0] += time.process_time() - c0
                cpu[label][1] += sum(st.action is not None for st in ep.steps)
    rows = []
    for label, cfg in arms:
        f = out / cfg.file_name()
        t = rescore([f], [PAPER_SUCCESS, PAPER_ABIDANCE])
        n, succ, _ = t.rates("social", PAPER_SUCCESS)
        _, _, ab = t.rates("social", PAPER_ABIDANCE)
        ms = np.array([st.planning_ms for ep in read_episodes([f]) for st in ep.steps
                       if st.action is not None])
        c, a = cpu[label]
        rows.append([label, str(n), succ.fmt(3), ab.fmt(3), str(len(ms)), f"{ms.mean():.0f}",
                     f"{np.median(ms):.0f}", f"{c * 1e3 / a:.1f}" if a else "-"])
    print(f"Part 4: margin-aware pruning vs the cushion (paper protocol, social, wm paper-error; "
          f"loadavg {' '.join(f'{x:.2f}' for x in os.getloadavg())})")
    print(table(["arm", "n", "success (centre)", "abidance (footprint, full path)", "actions",
                 "plan ms/action (logged wall) mean", "median", "CPU ms/action (re-run)"], rows))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variations", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("runs/bench"))
    ap.add_argument("--repeats", type=int, default=4, help="part 1: calls per state")
    ap.add_argument("--no-run", action="store_true", help="part 2: only score existing logs")
    ap.add_argument("--skip-part1", action="store_true")
    ap.add_argument("--gap", action="store_true",
                    help="part 3: social without noise and the oracle (slow: real rollouts)")
    ap.add_argument("--oracle-variations", type=int, default=2)
    ap.add_argument("--loop", action="store_true", help="part 0 only: the planner's hot loop")
    ap.add_argument("--loop-episodes", type=int, default=48,
                    help="part 0: episodes per model (tasks x variations, as a sim run)")
    ap.add_argument("--loop-repeats", type=int, default=20)
    ap.add_argument("--models", default="analytic,wm", help="part 0: models, comma-separated")
    ap.add_argument("--wm", default=None, help="part 0: the learned model's checkpoint (default sup)")
    ap.add_argument("--paper-protocol", action="store_true",
                    help="part 0: footprint enforced at rest, footprint taint (the paper's protocol)")
    ap.add_argument("--parts", action="store_true",
                    help="part 0: where a learned-model action's CPU goes, part by part")
    ap.add_argument("--render", action="store_true",
                    help="only: one frame's CPU, Mesa on the calling thread vs its worker threads")
    ap.add_argument("--margin", type=Path, default=None, metavar="DIR",
                    help="part 4 only: the margin table of `ddlc sweep sim/sweeps/margin.toml --out DIR`")
    ap.add_argument("--margin-cpu-episodes", type=int, default=24,
                    help="part 4: episodes per arm re-run for CPU per action (0: none)")
    args = ap.parse_args()
    if args.margin is not None:
        part4(args.margin, args.margin_cpu_episodes)
        return
    if args.render:
        render_cost()
        return
    if args.loop:
        part0(args.loop_episodes, args.loop_repeats, [m for m in args.models.split(",") if m],
              args.wm, args.paper_protocol, args.parts)
        return
    if not args.skip_part1:
        part1(args.repeats)
    part2(args.variations, args.jobs, args.out, not args.no_run)
    if args.gap:
        part3(args.variations, args.oracle_variations, args.jobs, args.out, not args.no_run)


if __name__ == "__main__":
    main()
