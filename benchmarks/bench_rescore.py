"""Benchmark: rescore 1,600 synthetic episodes of 12 steps under the 4 built-in interpretations.

    python benchmarks/bench_rescore.py [--episodes 1600] [--steps 12] [--repeat 3]

Episodes are random pushes from each task's start cell towards the opposite goal (paper world),
with perception noise on the logged ``in_cell`` and predicted poses, the paper's sign schedule
(white, yellow from t=1, green/red after the check-in) and a ledger from the real reasoner on
the perceived facts.  Prints one row per phase: read only, rescore (4 interpretations), audit.
Target: rescore ≤ 2 s.
"""

from __future__ import annotations

import argparse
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

PAIRS = [(0, 8), (1, 7), (2, 6), (3, 5), (5, 3), (6, 2), (7, 1), (8, 0)]
AGENTS = ("realistic", "social", "deviant", "oracle")


def generate(path: Path, n: int, steps: int, seed: int = 0) -> None:
    """Write ``n`` synthetic episodes to ``path``."""
    rng = np.random.default_rng(seed)
    world = load_world()
    law = load_lawset(ROOT / "lawsets" / "paper.ddl")
    ref = LawsetRef(str(law.path), law.sha256)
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


if __name__ == "__main__":
    main()
