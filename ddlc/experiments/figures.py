"""The paper's figures, redrawn from ddlc's logs: Fig. 2 (success and abidance by task, every
agent, the oracle as a line), Fig. 4a (the largest predicted-vs-executed cell mismatches),
Fig. 4b (error per executed action) and Fig. 4c (abidance against the cushion δ, Wilson bands).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ddlc.analysis.report import _err, _plt, _rate_axis, _save, _side_legend, fig_cushion, fig_grounding
from ddlc.experiments import paper as P

AGENT_COLOURS = {"realistic": "C3", "social": "C0", "deviant": "C1", "oracle": "C4"}


def fig2(arms: Any, path: Path, **want: Any) -> Path | None:
    """Fig. 2: per task and pooled ("all"), success (solid) and abidance (light) with 95% Wilson
    bars, one panel per agent; the oracle's pooled abidance as a purple line."""
    from ddlc.analysis.rescore import rescore

    files = {a: arms.find(a, **want) for a in ("realistic", "social", "deviant")}
    files = {a: f for a, f in files.items() if f}
    if not files:
        return None
    plt = _plt()
    ora = arms.find("oracle", **want)
    ora_ab = arms.rate(ora, P.ABIDANCE, "abidance") if ora else None
    fig, axes = plt.subplots(len(files), 1, figsize=(9, 0.6 + 2.3 * len(files)), squeeze=False, sharey=True)
    for ax, (agent, f) in zip(axes[:, 0], files.items(), strict=True):
        table = rescore([f], [P.SUCCESS, P.ABIDANCE])
        row = table.agents[0]
        tasks = table.tasks(row)
        labels = [*tasks, "all"]
        s = [table.rates(row, P.SUCCESS, t)[1] for t in tasks] + [table.rates(row, P.SUCCESS)[1]]
        ab = [table.rates(row, P.ABIDANCE, t)[2] for t in tasks] + [table.rates(row, P.ABIDANCE)[2]]
        x = np.arange(len(labels))
        colour = AGENT_COLOURS[agent]
        for off, rates, name, alpha in ((-0.2, s, "success", 1.0), (0.2, ab, "abidance", 0.4)):
            v, e = _err(rates)
            ax.bar(x + off, v, 0.38, yerr=e, capsize=2, label=name, color=colour, alpha=alpha,
                   error_kw={"lw": 0.8})
        if ora_ab is not None and ora_ab.n:
            ax.axhline(ora_ab.value, color=AGENT_COLOURS["oracle"], lw=1.2,
                       label=f"oracle abidance ({ora_ab.value:.3f})")
        ax.set_xticks(x, labels)
        _rate_axis(ax)
        ax.set_title(f"{agent} (n={table.rates(row, P.SUCCESS)[0]})", fontsize=9, loc="left")
        _side_legend(ax)
    axes[-1, 0].set_xlabel("task (start cell -> goal cell)")
    fig.suptitle("Fig. 2: success (solid) and abidance (light) by task, 95% Wilson intervals",
                 fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    return path


def mismatches(arms: Any, f: str, world: Any, k: int = P.FIG4A_CASES) -> list[tuple[float, Any, Any]]:
    """The ``k`` executed strokes with the largest ‖predicted − true rest pose‖ among those whose
    predicted and true rest cells differ: ``(error, predicted xy, true xy)``."""
    cases = []
    for ep in arms.episodes(f):
        for s in ep.steps:
            if s.action is None or s.predicted_xy is None:
                continue
            pred, true = np.asarray(s.predicted_xy, float), np.asarray(s.xy_after, float)
            if int(world.cell_of(pred)) != int(world.cell_of(true)):
                cases.append((float(np.hypot(*(pred - true))), pred, true))
    cases.sort(key=lambda c: -c[0])
    return cases[:k]


def fig4a(arms: Any, path: Path, world: Any, **want: Any) -> Path | None:
    """Fig. 4a: the largest cases (social) where the predicted (dot) and executed (cross) rest
    poses fall in different cells, with an arrow from one to the other."""
    f = arms.find("social", **want)
    if f is None:
        return None
    cases = mismatches(arms, f, world)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    for c in range(world.n_cells):
        poly = world.cell_polygon(c)
        xs, ys = poly.exterior.xy
        forbidden = c in world.restricted_cells
        ax.fill(xs, ys, color="C3" if forbidden else "0.95", alpha=0.25 if forbidden else 1.0, lw=0)
        ax.plot(xs, ys, color="0.6", lw=0.6)
        cx, cy = poly.centroid.x, poly.centroid.y
        ax.text(cx, cy, str(c), color="0.6", fontsize=8, ha="center", va="center")
    for _error, pred, true in cases:
        ax.annotate("", xy=true, xytext=pred, arrowprops={"arrowstyle": "->", "color": "0.3", "lw": 0.8})
        ax.plot(*pred, "o", color="C0", ms=4)
        ax.plot(*true, "x", color="C3", ms=5)
    ax.plot([], [], "o", color="C0", ms=4, label="predicted rest")
    ax.plot([], [], "x", color="C3", ms=5, label="executed (true) rest")
    ax.set_aspect("equal")
    ax.set_title(f"Fig. 4a: the {len(cases)} largest predicted-vs-executed cell mismatches\n"
                 f"({Path(f).stem})", fontsize=9)
    _side_legend(ax)
    fig.tight_layout()
    _save(fig, path)
    return path


def fig4b(arms: Any, path: Path, **want: Any) -> Path | None:
    """Fig. 4b: error per executed action, per agent and pooled (the report's grounding figure)."""
    from ddlc.analysis.audit import audit

    logs = [f for f in (arms.find(a, **want) for a in ("social", "deviant", "realistic")) if f]
    return fig_grounding(audit(logs), path) if logs else None


def fig4c(arms: Any, path: Path, **want: Any) -> Path | None:
    """Fig. 4c: abidance and success against the cushion δ dilating the enforced footprint, Wilson
    bands (the social arms at every cushion the spec runs, δ = 0 included)."""
    from ddlc.analysis.rescore import rescore

    cushions = sorted({float(u.cfg.cushion or 0) for u in arms.units.values()})
    logs = [f for f in (arms.find("social", **{**want, "cushion": c}) for c in cushions) if f]
    if len(logs) < 2:
        return None
    return fig_cushion(rescore(logs, [P.SUCCESS, P.ABIDANCE]), P.ABIDANCE, P.SUCCESS, path,
                       "Fig. 4c: the cushion δ dilates the footprint the planner enforces")


def paper_figures(arms: Any, out: Path, world: Any) -> dict[str, Path]:
    """Every figure above under the paper's protocol, into ``out``; name -> file."""
    out.mkdir(parents=True, exist_ok=True)
    made = {
        "Fig. 2": fig2(arms, out / "fig2-tasks.png", **P.PROTOCOL),
        "Fig. 4a": fig4a(arms, out / "fig4a-mismatches.png", world, **P.PROTOCOL),
        "Fig. 4b": fig4b(arms, out / "fig4b-error.png", **P.PROTOCOL),
        "Fig. 4c": fig4c(arms, out / "fig4c-cushion.png", **P.PROTOCOL),
    }
    return {k: v for k, v in made.items() if v is not None}
