"""Compiler benchmarks: vectorised checks and lowering the paper lawset's conclusions.

Run from the repository root:  python benchmarks/bench_compile.py [--n 100000] [--repeat 7]
Targets (issue 4): motion_valid over 10^5 segments <= 50 ms; lowering <= 0.2 ms.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import ddlc  # noqa: E402
import ddlc.lower.compile as compile_mod  # noqa: E402
from ddlc.lower.compile import lower  # noqa: E402
from ddlc.lower.interpret import load_interpretation  # noqa: E402
from ddlc.lower.world_file import load_world
from ddlc.reason import Reasoner  # noqa: E402

BASE = ["cube", "goal_cell(8)", "start_cell(0)"]
SCENARIOS = {
    "white": ["sign(white)", "in_cell(0)", "occupies(0)"],
    "yellow": ["sign(yellow)", "in_cell(0)", "occupies(0)"],
    "green": ["sign(green)", "in_cell(1)", "occupies(1)"],
    "red": ["sign(red)", "in_cell(3)", "occupies(3)"],
    "violation": ["sign(white)", "in_cell(4)", "occupies(4)"],
}


def timed(fn: Callable[[], object], repeat: int, number: int = 1) -> tuple[float, float]:
    """(median, best) seconds per call over ``repeat`` rounds of ``number`` calls."""
    fn()  # warm up
    runs = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        runs.append((time.perf_counter() - t) / number)
    return statistics.median(runs), min(runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=100_000, help="segments / points per check")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--engine", default="native")
    args = ap.parse_args()

    world = load_world()
    law = ddlc.load_lawset("lawsets/paper.ddl")
    reasoner = Reasoner(law, engine=args.engine)
    concl = {k: reasoner.reason(BASE + v) for k, v in SCENARIOS.items()}
    rng = np.random.default_rng(0)
    p0 = rng.uniform(-0.22, 0.22, size=(args.n, 2))
    p1 = p0 + rng.uniform(-0.09, 0.09, size=(args.n, 2))
    rows: list[tuple[str, str, float, float, str]] = []

    for name in ("footprint-full-path", "center-full-path", "footprint-at-rest",
                 "oriented-swept-box"):
        it = load_interpretation(name)
        for sc in ("white", "yellow"):
            cs = lower(concl[sc], it, world)
            n_parts = sum(len(o.cspace.boxes) if o.cspace.is_boxes else 1 for o in cs.obstacles)
            reps = args.repeat if name != "oriented-swept-box" else 2
            med, best = timed(lambda cs=cs: cs.motion_valid(p0, p1), reps)
            rows.append((f"motion_valid {args.n:,} segments", f"{name}, {sc} ({n_parts} obst.)",
                         med * 1e3, best * 1e3, "ms"))
    cs = lower(concl["white"], "footprint-full-path", world)
    med, best = timed(lambda: cs.state_valid(p0), args.repeat)
    rows.append((f"state_valid {args.n:,} points", "footprint-full-path, white", med * 1e3,
                 best * 1e3, "ms"))
    # shapely reference on the same segments (what the slab test replaces)
    obst = cs.obstacles[0].cspace.geom
    m = min(args.n, 20_000)
    lines = shapely.linestrings(np.stack([p0[:m], p1[:m]], axis=1))
    shapely.prepare(obst)
    med, best = timed(lambda: shapely.relate_pattern(lines, obst, "T********"), 3)
    scale = args.n / m
    rows.append((f"shapely reference, {args.n:,} segments", f"relate_pattern (×{scale:g} of "
                 f"{m:,})", med * 1e3 * scale, best * 1e3 * scale, "ms"))

    it = load_interpretation("footprint-full-path")
    for sc, c in concl.items():
        med, best = timed(lambda c=c: lower(c, it, world), args.repeat, number=500)
        rows.append(("lower(conclusions)", f"paper lawset, {sc}", med * 1e6, best * 1e6, "µs"))

    def cold(c: object) -> None:  # the per-world geometry memo emptied before each call
        compile_mod._MEMO.clear()
        lower(c, it, world)  # type: ignore[arg-type]

    for sc in ("white", "violation"):
        med, best = timed(lambda sc=sc: cold(concl[sc]), args.repeat, number=200)
        rows.append(("lower(conclusions), cold memo", f"paper lawset, {sc}", med * 1e6,
                     best * 1e6, "µs"))

    traj = rng.uniform(-0.2, 0.2, size=(13, 2))
    trace = [rng.uniform(-0.2, 0.2, size=(20, 2)) for _ in range(12)]
    cs = lower(concl["white"], it, world)
    med, best = timed(lambda: cs.violations(traj, trace), args.repeat, number=200)
    rows.append(("violations(12 strokes, 20-pt traces)", "footprint-full-path, white",
                 med * 1e6, best * 1e6, "µs"))

    w1 = max(len(r[0]) for r in rows)
    w2 = max(len(r[1]) for r in rows)
    print(f"{'benchmark':<{w1}}  {'case':<{w2}}  {'median':>10}  {'best':>10}")
    for a, b, med, best, unit in rows:
        print(f"{a:<{w1}}  {b:<{w2}}  {med:>7.3f} {unit:<2}  {best:>7.3f} {unit:<2}")


if __name__ == "__main__":
    main()
