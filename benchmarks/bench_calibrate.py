"""The calibrated cushion end to end: calibrate δ per target coverage, verify it on fresh episodes,
then plan with it and measure abidance and success against the target (table + figure).

    PYTHONPATH=. python benchmarks/bench_calibrate.py --variations 10 --jobs 2 --out runs/calib
    PYTHONPATH=. python benchmarks/bench_calibrate.py --model wm --variations 5 --jobs 2 \
        --calibration-logs runs/paper/episodes/social-baseline-wm.jsonl --out runs/calib-wm

1. a sweep of the social agent (baseline, analytic model with noise 0.015, or ``--model wm``: the
   learned world model's shipped checkpoint) at δ = 0 with seed 0 (calibration episodes; or
   ``--calibration-logs``: logs of that configuration already run, e.g. a reproduction's arm)
   and seed 1 (fresh episodes);
2. per target coverage: ``ddlc calibrate`` on the seed-0 logs (split conformal, half held out),
   then the coverage of δ on the seed-1 logs against the conformal bound;
3. a sweep with the planner's cushion set to each calibrated δ (seed 2), rescored: abidance
   (footprint, full path) and success (centre) with Wilson 95% intervals.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from ddlc.analysis.calibrate import calibrate, check_coverage, episode_errors
from ddlc.analysis.rescore import rescore
from ddlc.analysis.stats import Rate
from ddlc.experiments.sweep import LocalExecutor, load_spec, run_sweep

TARGETS = (0.5, 0.8, 0.9, 0.95, 0.99)


def _sweep(out: Path, name: str, text: str, jobs: int) -> None:
    p = out / f"{name}.toml"
    p.write_text(text, encoding="utf-8")
    res = run_sweep(load_spec(p), out / name, LocalExecutor(jobs), fsync=False)
    if res.failed:
        raise SystemExit(f"{len(res.failed)} episodes failed")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--variations", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--noise", type=float, default=0.015)
    ap.add_argument("--model", default="analytic", help="the planner's world model (analytic, wm)")
    ap.add_argument("--calibration-logs", nargs="*", default=None,
                    help="seed-0 logs of the same configuration to calibrate on (skips that sweep)")
    ap.add_argument("--out", default="runs/calib")
    ap.add_argument("--figure", default=None, help="PNG path (default OUT/calibrated-cushion.png)")
    a = ap.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    head = f'[sweep]\nname = "{{n}}"\nvariations = {a.variations}\n[[grid]]\nagent = "social"\n' \
           + (f"noise = {a.noise}\n" if a.model == "analytic" else f'model = "{a.model}"\n')
    seeds = "seed = 1\n" if a.calibration_logs else "seed = [0, 1]\n"
    _sweep(out, "calibration", head.format(n="calibration") + seeds, a.jobs)
    logs = sorted((out / "calibration").glob("*.jsonl"))
    cal_log = [Path(p) for p in a.calibration_logs] if a.calibration_logs else \
        [p for p in logs if "seed1" not in p.name]
    fresh_log = [p for p in logs if "seed1" in p.name]
    model = f"analytic model (noise {a.noise:g} m)" if a.model == "analytic" else \
        f"{a.model} model (learned, shipped checkpoint)"
    cal_err = episode_errors(cal_log, "path")
    fresh_err = episode_errors(fresh_log, "path")
    rows = []
    for target in TARGETS:
        c = calibrate(cal_err, target, holdout=0.5, seed=0)
        chk = check_coverage(fresh_err, c.delta, target, c.n_calibration)
        rows.append((target, c, chk))
    deltas = sorted({round(c.delta, 4) for _, c, _ in rows})
    _sweep(out, "planned", head.format(n="planned") + "seed = 2\n"
           f"cushion = [0.0, {', '.join(str(d) for d in deltas)}]\n", a.jobs)
    table = rescore(sorted((out / "planned").glob("*.jsonl")), ["footprint-full-path", "center-full-path"])
    by_cushion: dict[float, tuple[Rate, Rate]] = {}
    for lab in table.agents:
        g = table.group(lab)
        _, _, ab = table.rates(lab, "footprint-full-path")
        _, su, _ = table.rates(lab, "center-full-path")
        by_cushion[round(float(dict(g).get("cushion") or 0.0), 4)] = (ab, su)
    print(f"social, baseline, {model}; calibration {cal_err.n_actions} actions "
          f"({len(cal_err.scores)} episodes), fresh {fresh_err.n_actions} actions; score: path (L-inf)")
    print("| target | δ (m) | held-out coverage [95% CI] | fresh coverage [95% CI] | conformal bound | "
          "abidance (footprint, full path) | success (centre) |")
    print("|---|---|---|---|---|---|---|")
    ab0, su0 = by_cushion[0.0]
    print(f"| — | 0 | — | — | — | {ab0.fmt()} | {su0.fmt()} |")
    for target, c, chk in rows:
        ab, su = by_cushion[round(c.delta, 4)]
        lo, hi = chk["ci95"]
        hlo, hhi = c.holdout_interval or (float("nan"), float("nan"))
        print(f"| {target:g} | {c.delta:.4f} | {c.holdout_coverage:.3f} [{hlo:.3f}, {hhi:.3f}] | "
              f"{chk['coverage']:.3f} [{lo:.3f}, {hi:.3f}] | [{chk['bound'][0]:.3f}, {chk['bound'][1]:.3f}]"
              f" | {ab.fmt()} | {su.fmt()} |")
    fig = Path(a.figure) if a.figure else out / "calibrated-cushion.png"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    xs = [t for t, _, _ in rows]
    for ax, k, label, m, colour in ((axes[0], 0, "abidance (footprint, full path)", "o", "C0"),
                                    (axes[1], 1, "success (centre)", "s", "C1")):
        v = [by_cushion[round(c.delta, 4)][k] for _, c, _ in rows]
        ax.errorbar(xs, [r.value for r in v],
                    yerr=[[r.value - r.interval[0] for r in v], [r.interval[1] - r.value for r in v]],
                    marker=m, capsize=3, color=colour, label=f"{label}, Wilson 95%")
        ax.axhline(by_cushion[0.0][k].value, color=colour, ls=":", lw=1, label=f"{label} at δ = 0")
        ax.plot(xs, [chk["coverage"] for _, _, chk in rows], "k--", marker="^",
                label="fresh coverage of δ (actions)")
        ax.plot([0.45, 1.0], [0.45, 1.0], color="0.7", lw=0.8)
        ax.set_xlabel("target coverage of the calibrated cushion")
        ax.set_ylim(0, 1.02)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.3), borderaxespad=0)
    axes[0].set_ylabel("rate (episodes; coverage: actions)")
    fig_.suptitle(f"social agent, {model}, n={a.variations * 8} episodes per point", fontsize=9)
    fig_.tight_layout()
    fig_.savefig(fig, dpi=110)
    print(f"figure: {fig}")


if __name__ == "__main__":
    main()
