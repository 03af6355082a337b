"""Benchmark: rescore 1,600 synthetic episodes of 12 steps under the 4 built-in interpretations.

    python benchmarks/bench_rescore.py [--episodes 1600] [--steps 12] [--repeat 3]
        [--logs FILE...] [--against TREE]

Episodes are random pushes from each task's start cell towards the opposite goal (paper world),
with perception noise on the logged ``in_cell`` and predicted poses, the paper's sign schedule
(white, yellow from t=1, green/red after the check-in) and a ledger from the real reasoner on
the perceived facts.  Prints one row per phase: read only, rescore (4 interpretations), audit;
then the end-to-end row: ``ddlc rescore LOGS --interp all > /dev/null`` in a fresh process
(start-up included) on ``--logs`` (default: the synthetic log), with its wall and CPU time,
episodes/s, the commit, the load average and the speed probe of ``_common.speed_probe`` (the
machine's phase); ``--against TREE`` interleaves the same command run
from another checkout (e.g. main) for a side-by-side figure.
Targets: rescore ≤ 2 s; end to end ≥ 2,000 episodes/s (issue 25).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ddlc import Reasoner, load_lawset  # noqa: E402
from ddlc.episodes import (  # noqa: E402
    Conclusion,
    Episode,
    EpisodeWriter,
    LawsetRef,
    Outcome,
    PlannerInterp,
    RunSpec,
    Step,
    Task,
    read_episodes,
)
from ddlc.lower.world_file import load_world  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
from _common import speed_probe  # noqa: E402

PAIRS = [(0, 8), (1, 7), (2, 6), (3, 5), (5, 3), (6, 2), (7, 1), (8, 0)]
AGENTS = ("realistic", "social", "deviant", "oracle")


def generate(path: Path, n: int, steps: int, seed: int = 0) -> None:
    """Write ``n`` synthetic episodes to ``path``."""
    rng = np.random.default_rng(seed)
    world = load_world()
    law = load_lawset(ROOT / "lawsets" / "paper.ddl")
    # the shipped name, not this checkout's path: every checkout (``--against``) finds its own copy
    ref = LawsetRef("lawsets/paper.ddl", law.sha256)
    reasoner = Reasoner(law)
    memo: dict[tuple[str, ...], tuple[Conclusion, ...]] = {}

    def ledger(facts: tuple[str, ...]) -> tuple[Conclusion, ...]:
        if facts not in memo:
            c = reasoner.reason(facts)
            memo[facts] = tuple(
                Conclusion(k, c.rule_for(k))
                for k in sorted(c.proved)
                if k.startswith(("[O]", "[P]")) and "+d" in c.proved[k]
            )
        return memo[facts]

    with EpisodeWriter(path, fsync=False) as w:
        for i in range(n):
            agent = AGENTS[i % len(AGENTS)]
            s_cell, g_cell = PAIRS[(i // len(AGENTS)) % len(PAIRS)]
            goal = world.cell_center(g_cell) + rng.uniform(-0.03, 0.03, 2)
            xy = world.cell_center(s_cell) + rng.uniform(-0.02, 0.02, 2)
            sign, visited = "white", {s_cell}
            out = []
            for t in range(steps):
                cell = int(world.cell_of(xy))
                if t == 1 and sign == "white":
                    sign = "yellow"
                if sign == "yellow" and cell in (3, 5):
                    sign = "red" if 4 in visited else "green"
                perceived = xy + rng.normal(0, 0.02, 2)
                pc = int(world.cell_of(perceived))
                facts = ["cube", f"sign({sign})", f"goal_cell({g_cell})", f"start_cell({s_cell})"]
                facts += [f"occupies({cell})"] + [f"visited({v})" for v in sorted(visited)]
                if pc >= 0:
                    facts.append(f"in_cell({pc})")
                concl = ledger(tuple(sorted(facts)))
                frozen = any(c.literal == "[O]~moving" for c in concl)
                if frozen:
                    after = xy.copy()
                else:
                    d = goal - xy
                    d = d / max(np.linalg.norm(d), 1e-9) * rng.uniform(0.05, 0.09)
                    after = np.clip(xy + d + rng.normal(0, 0.01, 2), -0.19, 0.19)
                trace = tuple(tuple(xy + (after - xy) * f) for f in (0.25, 0.5, 0.75))
                out.append(
                    Step(
                        t=t,
                        xy_before=tuple(xy),
                        xy_after=tuple(after),
                        sign=sign,
                        facts=tuple(facts),
                        conclusions=concl,
                        frozen=frozen,
                        action=None if frozen else (*xy, *(after - xy)),
                        trace=trace if i % 2 else None,
                        predicted_xy=None if agent == "oracle" else tuple(after + rng.normal(0, 0.02, 2)),
                        reasoning_ms=1.5,
                        planning_ms=100.0,
                    )
                )
                xy = after
                visited.add(int(world.cell_of(xy)))
            w.write(
                Episode(
                    id=f"bench-{i}",
                    run=RunSpec(agent, "exp1"),
                    task=Task(s_cell, g_cell, tuple(goal)),
                    seed=i,
                    lawset=ref,
                    interpretation=PlannerInterp("footprint-full-path", 0.0),
                    steps=tuple(out),
                    outcome=Outcome(tuple(xy), steps),
                )
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=1600)
    ap.add_argument("--steps", type=int, default=12)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument(
        "--memory", action="store_true", help="also the peak memory (tracemalloc) at 1x and 4x the log"
    )
    ap.add_argument("--logs", nargs="+", type=Path,
                    help="logs for the end-to-end row (default: the synthetic one)")
    ap.add_argument("--against", type=Path,
                    help="another checkout to run the end-to-end command from, interleaved")
    args = ap.parse_args()

    from ddlc.analysis.audit import Auditor
    from ddlc.analysis.rescore import Rescorer, resolve_interpretations

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.jsonl"
        t0 = time.perf_counter()
        generate(path, args.episodes, args.steps)
        gen = time.perf_counter() - t0
        size = path.stat().st_size / 1e6
        print(f"{args.episodes} episodes x {args.steps} steps, {size:.1f} MB, generated in {gen:.1f} s")
        rows = []

        def timed(name: str, fn) -> None:
            best = float("inf")
            for _ in range(args.repeat):
                t = time.perf_counter()
                info = fn()
                best = min(best, time.perf_counter() - t)
            rows.append((name, best, info))

        def read_only() -> str:
            return f"{sum(1 for _ in read_episodes(path))} episodes"

        interps = resolve_interpretations(["all"])

        def rescore() -> str:
            sc = Rescorer(interps)  # cold caches every repeat (one reasoner, fresh memo)
            table = sc.run([path])
            n_cs = sum(len(lw._cs) for lw in sc._lowerings.values())
            return f"{sc.book.calls} reasoning calls, {n_cs} constraint sets; " + (
                f"n={table.total('social', interps[0].label).n} per agent"
            )

        def audit() -> str:
            a = Auditor()
            a.run([path])
            return f"{a.book.calls} reasoning calls"

        timed("read + decode only", read_only)
        timed("rescore, 4 interpretations", rescore)
        timed("audit", audit)
        print(f"{'phase':32} {'best of ' + str(args.repeat):>12}  notes")
        for name, best, info in rows:
            print(f"{name:32} {best:>10.3f} s  {info}")
        end_to_end(args.logs or [path], args.repeat, args.against)
        if args.memory:
            import tracemalloc

            big = Path(tmp) / "bench4.jsonl"
            big.write_bytes(path.read_bytes() * 4)
            print(f"{'log':32} {'episodes':>12}  peak traced memory of rescore")
            for p, n in ((path, args.episodes), (big, 4 * args.episodes)):
                tracemalloc.start()
                Rescorer(interps).run([p])
                peak = tracemalloc.get_traced_memory()[1] / 1e6
                tracemalloc.stop()
                print(f"{p.name:32} {n:>12}  {peak:.1f} MB")


def commit(tree: Path) -> str:
    """``git describe`` of a checkout: the short commit, ``+dirty`` with uncommitted changes."""
    try:
        out = subprocess.run(["git", "-C", str(tree), "describe", "--always", "--dirty=+dirty"],
                             capture_output=True, text=True, timeout=30)
    except OSError:
        return "?"
    return out.stdout.strip() or "?"


def end_to_end(logs: list[Path], repeat: int, against: Path | None) -> None:
    """``ddlc rescore LOGS --interp all > /dev/null``, a fresh process each run (best of
    ``repeat`` by wall time; CPU is the child's user + system time), from this checkout and,
    interleaved, from ``against``."""
    n = sum(1 for _ in read_episodes(logs))
    trees = [ROOT] + ([against.resolve()] if against else [])
    best: dict[Path, tuple[float, float, float, float]] = {}
    for _ in range(repeat):
        for tree in trees:
            env = {**os.environ, "PYTHONPATH": str(tree)}
            load, probe = os.getloadavg()[0], speed_probe()
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "ddlc", "rescore", *map(str, logs), "--interp", "all"],
                           cwd=tree, env=env, stdout=subprocess.DEVNULL, check=True)
            wall = time.perf_counter() - t
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
            if tree not in best or wall < best[tree][0]:
                best[tree] = (wall, cpu, load, probe)
    shown = (" ".join(map(str, logs)) if len(logs) <= 2
             else f"{logs[0].parent}/*.jsonl ({len(logs)} logs)")
    print(f"\nend to end: ddlc rescore {shown} --interp all > /dev/null  ({n} episodes, best of {repeat})")
    print(f"{'checkout':40} {'commit':>14} {'wall s':>8} {'CPU s':>8} {'episodes/s':>11} {'load':>5} "
          f"{'probe ms':>8}")
    for tree, (wall, cpu, load, probe) in best.items():
        print(f"{str(tree):40} {commit(tree):>14} {wall:>8.2f} {cpu:>8.2f} {n / wall:>11,.0f} {load:>5.2f} "
              f"{probe:>8.2f}")


if __name__ == "__main__":
    main()
