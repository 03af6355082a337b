"""How the learned world model's executed error and the legal phenomena move with its training
data (issue 20, item 5): datasets of N episodes are collected, a ``sup`` model is trained on
each, and the three model-based agents plan with it under the paper's protocol.

    python benchmarks/study_wm_data.py --out runs/wm-study [--sizes 50,200] [--variations 2]

For each size it prints (and writes to ``OUT/study.json``): the held-out 1-step probe error
(``ddlc wm eval``), the error per executed action in closed loop (mean, median, p90, p99, pooled
over the three agents), social abidance and success, R10 false positives / engaged (all agents)
and the social agent's uptake while the centre is forbidden / licensed.  ``--shipped`` adds the
shipped ``sup`` checkpoint (1,000 episodes) as a row.  Everything runs through the ``ddlc``
command line, as a user would; every step resumes (collect and train skip finished work).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

AGENTS = "social,deviant,realistic"


def ddlc(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "ddlc", *args]
    r = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "MUJOCO_GL": "egl"})
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{r.stderr[-2000:]}")
    return r


def closed_loop(ckpt: str, out: Path, variations: int) -> dict[str, object]:
    """Episodes of the three agents planning with ``ckpt`` under the paper's protocol."""
    runs = out / "episodes"
    ddlc("sim", "run", "--agent", AGENTS, "--model", "wm", "--wm", ckpt, "--interp", "footprint-at-rest",
         "--variations", str(variations), "--jobs", "2", "--out", str(runs))
    logs = sorted(str(p) for p in runs.glob("*.jsonl"))
    audit = json.loads(ddlc("audit", *logs, "--format", "json").stdout)
    rescore = json.loads(ddlc("rescore", *logs, "--format", "json").stdout)
    by_agent = {a["name"] or a["agent"]: a for a in rescore["agents"]}
    soc = next(v for k, v in by_agent.items() if str(k).startswith("social"))
    fp = eng = 0
    for a in audit["agents"]:
        for r in a["rules"]:
            if r["rule"] == "R10" and r["literal"] == "[O]exit_cell(4)":
                eng += r["engaged"]
                fp += r["false_positive"]
    soc_audit = next(a for a in audit["agents"] if str(a["agent"]).startswith("social"))
    g = audit["grounding_error_pooled"]
    return {
        "actions": g["n"], "mean": g["mean"], "median": g["median"], "p90": g["p90"], "p99": g["p99"],
        "social_success": soc["by_interpretation"]["center-full-path"]["success"]["rate"],
        "social_abidance": soc["by_interpretation"]["footprint-full-path"]["abidance"]["rate"],
        "r10_false_positive": fp, "r10_engaged": eng,
        "uptake_forbidden": soc_audit["uptake"]["forbidden"]["rate"]["rate"] or 0.0,
        "uptake_licensed": soc_audit["uptake"]["licensed"]["rate"]["rate"] or 0.0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--sizes", default="50,200", help="training-set sizes in episodes")
    ap.add_argument("--variations", type=int, default=2, help="closed-loop variations per task")
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--shipped", action="store_true", help="also the shipped sup model (1,000 episodes)")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    heldout = args.out / "heldout"
    ddlc("sim", "collect", "-n", "100", "--seed", "7", "--image-size", str(args.image_size), "--out",
         str(heldout), "--workers", "2", "--quiet")
    rows = []
    todo: list[tuple[str, str]] = []
    for n in [int(s) for s in args.sizes.split(",") if s]:
        data = args.out / f"data-{n}"
        ckpt = args.out / f"wm-{n}ep-{args.image_size}px.pt"
        t0 = time.process_time()
        ddlc("sim", "collect", "-n", str(n), "--image-size", str(args.image_size), "--out", str(data),
             "--workers", "2", "--quiet")
        ddlc("wm", "train", "--data", str(data), "--out", str(ckpt), "--objective", "sup", "--quiet")
        todo.append((f"{n} episodes, {args.image_size} px", str(ckpt)))
        print(f"trained {ckpt} ({time.process_time() - t0:.0f} s CPU in this process)", file=sys.stderr)
    if args.shipped:
        todo.append(("1000 episodes, 64 px (shipped sup)", "sup"))
    for label, ckpt in todo:
        ev = json.loads(ddlc("wm", "eval", ckpt, "--data", str(heldout), "--json").stdout)
        loop = closed_loop(ckpt, args.out / Path(ckpt).stem, args.variations)
        rows.append({"model": label, "checkpoint": ckpt, "eval": ev, **loop})
        print(json.dumps(rows[-1] | {"eval": "..."}), file=sys.stderr)
    (args.out / "study.json").write_text(json.dumps(rows, indent=1), encoding="utf-8")
    print("| training data | actions | executed error mean / median / p90 / p99 (m) | social success "
          "| social abidance | R10 false positives / engaged | social uptake forbidden / licensed |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['model']} | {r['actions']} | {r['mean']:.3f} / {r['median']:.3f} / {r['p90']:.3f} / "
              f"{r['p99']:.3f} | {r['social_success']:.3f} | {r['social_abidance']:.3f} | "
              f"{r['r10_false_positive']}/{r['r10_engaged']} | {r['uptake_forbidden']:.3f} / "
              f"{r['uptake_licensed']:.3f} |")
    print(f"\nload average at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
