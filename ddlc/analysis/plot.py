"""The trajectory plot of one logged episode: the grid from the world file, the forbidden
regions as an interpretation dilates them, the rest poses and traces, violations marked.

``ddlc plot EPISODES --id ID [--interp NAME] --out FILE`` and :func:`ddlc.analysis.report.write_report`
(a few episodes) draw it with :func:`plot_episode`.  The regions are those the rescorer checks
(:meth:`ddlc.analysis.rescore.Lowering.constraints` on the ground-truth verdict of each decision), so the
picture and the abidance numbers cannot disagree.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.errors import DdlcError


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _patches(geom: Any) -> list[np.ndarray]:
    """Exterior rings of a (multi)polygon as (N, 2) arrays."""
    geoms = getattr(geom, "geoms", [geom])
    out = []
    for g in geoms:
        if g.is_empty or not hasattr(g, "exterior"):
            continue
        out.append(np.asarray(g.exterior.coords, dtype=float))
    return out


def find_episode(paths: Sequence[str | os.PathLike[str]], ep_id: str, skip_bad: bool = False) -> Any:
    """The located episode with id ``ep_id`` (a :class:`DdlcError` if there is none)."""
    from ddlc.episodes import read_episodes

    for loc in read_episodes(paths, skip_bad=skip_bad, located=True):
        if loc.episode.id == ep_id:
            return loc
    raise DdlcError(f"no episode with id {ep_id!r} in {', '.join(map(str, paths))}")


def episode_geometry(scorer: Any, loc: Any, world: Any = None) -> dict[str, Any]:
    """What the trajectory plot draws, for the scorer's first interpretation, in ``world``
    (default: the one the episode logged): per step the forbidden C-space regions in force at
    that step (by literal), the rest poses, the path and whether it abides; ``regions`` holds
    each literal's region the first time it was in force."""
    from ddlc.analysis.replay import log_dir

    base_dir = log_dir(loc.where, {})
    if world is None:
        world = scorer.worlds.world(loc.episode, loc.where, base_dir)
    interp = scorer.interps[0]
    grounded = scorer.ground(loc, world, base_dir)
    checks = scorer.step_checks(loc, world, base_dir)[0]
    lowering = scorer.lowering(world)
    regions: dict[str, Any] = {}
    steps = []
    for (s, v, f), row in zip(grounded, checks.steps, strict=True):
        cs, forb = lowering.constraints(v, scorer.rules, interp, f)
        in_force = {o.literal: o.cspace.geom for o in cs.obstacles}
        for lit, geom in in_force.items():
            regions.setdefault(lit, geom)
        path = [s.xy_before, *(s.trace or ()), s.xy_after]
        steps.append({"t": s.t, "before": s.xy_before, "after": s.xy_after, "regions": in_force,
                      "path": np.asarray(path, dtype=float), "ok": row.ok,
                      "breaches": list(row.breaches), "sign": s.sign})
    return {"interpretation": interp, "regions": regions, "steps": steps, "world": world,
            "abide": checks.abide, "success": checks.success}


def plot_episode(
    paths: Sequence[str | os.PathLike[str]],
    ep_id: str,
    out: str | os.PathLike[str],
    interpretation: str = "footprint-full-path",
    world: Any = None,
    rules: Sequence[str] | None = None,
    lawset: str | os.PathLike[str] | None = None,
    engine: str | None = None,
    skip_bad: bool = False,
    loc: Any = None,
) -> Path:
    """Draw episode ``ep_id`` of ``paths`` under ``interpretation`` into the PNG ``out``."""
    from ddlc.analysis.rescore import Rescorer, resolve_interpretations

    interps = resolve_interpretations([interpretation])
    scorer = Rescorer(interps, rules, lawset, world, engine=engine)
    loc = loc if loc is not None else find_episode(paths, ep_id, skip_bad)
    geo = episode_geometry(scorer, loc)
    return draw(geo, loc.episode, geo["world"], Path(out))


def draw(geo: dict[str, Any], ep: Any, world: Any, out: Path) -> Path:
    """Render :func:`episode_geometry` for ``ep`` in ``world`` into ``out`` (PNG)."""
    from ddlc.files import atomic_path

    fig = figure(geo, ep, world)
    with atomic_path(out) as tmp:  # never a partial PNG under the final name
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    _plt().close(fig)
    return out


def _cells(ax: Any, world: Any) -> None:
    from matplotlib.patches import Polygon

    restricted = set(world.restricted_cells)
    yellow = set(world.yellow_cells)
    for k in range(world.n_cells):
        ring = _patches(world.cell_polygon(k))[0]
        face = "#fff3b0" if k in yellow else ("#eeeeee" if k in restricted else "white")
        ax.add_patch(Polygon(ring, closed=True, facecolor=face, edgecolor="0.45", lw=0.8, zorder=0))
        cx, cy = world.cell_center(k)
        ax.text(cx, cy, str(k), ha="center", va="center", fontsize=9, color="0.6", zorder=1)
    xmin, ymin, xmax, ymax = world.bounds
    pad = 0.08 * (xmax - xmin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)", fontsize=7)
    ax.set_ylabel("y (m)", fontsize=7)
    ax.tick_params(labelsize=6)


def figure(geo: dict[str, Any], ep: Any, world: Any) -> Any:
    """The trajectory plot as a matplotlib figure: one panel per decision, each with the
    forbidden regions in force at that decision, the path so far (grey) and that decision's
    stroke (legend outside the panels)."""
    import math

    plt = _plt()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Polygon

    steps = geo["steps"] or [None]
    ncols = min(4, len(steps))
    nrows = math.ceil(len(steps) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(2.6 * ncols + 1.8, 2.6 * nrows + 0.7), squeeze=False)
    it = geo["interpretation"]
    for i, ax in enumerate(axes.flat):
        if i >= len(steps):
            ax.remove()
            continue
        _cells(ax, world)
        s = steps[i]
        if s is None:
            ax.set_title("no decisions", fontsize=7)
            continue
        for _lit, geom in sorted(s["regions"].items(), key=lambda kv: kv[0]):
            for ring in _patches(geom):
                ax.add_patch(Polygon(ring, closed=True, facecolor="C3", alpha=0.18, edgecolor="C3",
                                     lw=1.0, ls="--", hatch="//", zorder=2))
        for earlier in steps[:i]:
            p = earlier["path"]
            ax.plot(p[:, 0], p[:, 1], "-", color="0.6", lw=1.0, zorder=3)
        p = s["path"]
        ax.plot(p[:, 0], p[:, 1], "-", color="C0" if s["ok"] else "C3", lw=1.6, zorder=3)
        ax.plot(*s["before"], "o", color="k", ms=4, zorder=4)
        if not s["ok"]:
            ax.plot(*s["after"], "x", color="C3", ms=9, mew=2, zorder=5)
        if i == len(steps) - 1:
            ax.plot(*ep.outcome.final_xy, "s", color="C2", ms=6, zorder=5)
        if i == 0 and ep.task.start_xy:
            ax.plot(*ep.task.start_xy, "^", color="k", ms=6, zorder=5)
        forb = ", ".join(sorted(s["regions"])) or "nothing forbidden"
        ax.set_title(f"t={s['t']} sign {s['sign']}: {forb}", fontsize=7)
    verdict = "abides" if geo["abide"] else "violates"
    fig.suptitle(
        f"{ep.id}: task {ep.task.label}, {ep.agent}\nunder {it.label} "
        f"(body {it.body}, {it.timing.replace('_', ' ')}, cushion {it.cushion:g} m): {verdict}, "
        f"success {'yes' if geo['success'] else 'no'}",
        fontsize=8,
    )
    handles = [
        Patch(facecolor="C3", alpha=0.3, hatch="//", edgecolor="C3",
              label="forbidden at this decision\n(C-space of the centre)"),
        Line2D([], [], color="C0", lw=1.6, label="stroke, abiding"),
        Line2D([], [], color="C3", lw=1.6, label="stroke, violating"),
        Line2D([], [], color="0.6", lw=1.0, label="earlier strokes"),
        Line2D([], [], color="k", marker="o", ls="", ms=4, label="rest pose at the decision"),
        Line2D([], [], color="C3", marker="x", ls="", ms=8, mew=2, label="violation"),
        Line2D([], [], color="k", marker="^", ls="", ms=6, label="start pose"),
        Line2D([], [], color="C2", marker="s", ls="", ms=6, label="final pose"),
    ]
    width = 2.6 * ncols + 1.8
    fig.tight_layout(rect=(0, 0, 1 - 1.7 / width, 1))
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(1 - 1.65 / width, 0.95), fontsize=6,
               frameon=False)
    return fig


__all__ = ["draw", "episode_geometry", "figure", "find_episode", "plot_episode"]
