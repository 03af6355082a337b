"""Tables and figures from rescoring and auditing: PNG figures (matplotlib, Agg) and report.md.

The table builders (``*_rows``) return a header and rows of strings; the CLI renders them with
rich and :func:`write_report` as Markdown, so both show the same numbers.
"""

from __future__ import annotations

import math
import os
import re
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ddlc.analysis.audit import Auditor, AuditTable
from ddlc.analysis.rescore import PAPER_ABIDANCE, PAPER_SUCCESS, Rescorer, ScoreTable, resolve_interpretations
from ddlc.analysis.stats import Rate
from ddlc.episodes import ReadStats
from ddlc.errors import DdlcError

Rows = tuple[list[str], list[list[str]]]
_ARGS = re.compile(r"\([^()]*\)")



def _r(rate: Rate) -> str:
    return rate.fmt(3)


def _pct(k: int, n: int) -> str:
    return f"{k} ({100.0 * k / n:.1f}%)" if n else f"{k}"


def _success_columns(table: ScoreTable, interps: Sequence[Any]) -> list[tuple[str, str]]:
    """One success column per body model: (body, label of an interpretation with that body)."""
    out: dict[str, str] = {}
    for it in interps:
        out.setdefault(it.body, it.label)
    return list(out.items())


# -- rescoring ---------------------------------------------------------------------------------
def _spread(parts: list[str], n_rows: int) -> list[str]:
    """A row label's parts, one per table row (the last row takes what is left over)."""
    if len(parts) <= n_rows:
        return parts + [""] * (n_rows - len(parts))
    return parts[: n_rows - 1] + [" ".join(parts[n_rows - 1 :])]


def _label_parts(label: str) -> list[str]:
    """``social [insertion, δ=0.04]`` -> ``["social", "[insertion, δ=0.04]"]``."""
    head, sep, rest = label.partition(" [")
    return [head, "[" + rest] if sep else [head]


def rescore_rows(table: ScoreTable, interps: Sequence[Any], per_task: bool = False) -> Rows:
    """Success and abidance (Wilson 95% intervals) per row group and interpretation.

    Interpretations are rows, so the table fits an 80-column terminal however many are
    scored; the row group's label, its task (``per_task``) and its ``n`` run down the first
    column, and a last row per group gives the ontological gap (max − min abidance)."""
    header = ["agent", "interpretation", "success [95% CI]", "abidance [95% CI]"]
    rows = []
    for a in table.agents:
        for task in table.tasks(a) if per_task else [None]:
            block = []
            n = 0
            for it in interps:
                n, succ, abide = table.rates(a, it.label, task)
                block.append([it.label, _r(succ), _r(abide)])
            if task is None and len(interps) > 1:
                g = table.gap(a)
                block.append(["gap (max − min)", "", "—" if g["spread"] is None else f"{g['spread']:.3f}"])
            # the agent, then each varying setting on its own line (the label column stays narrow)
            head = table.label_parts(a) if hasattr(table, "label_parts") else _label_parts(a)
            parts = head + ([f"task {task}"] if task is not None else []) + [f"n={n}"]
            if rows:
                rows.append([""] * len(header))  # a blank line between groups
            rows += [[lab, *r] for lab, r in zip(_spread(parts, len(block)), block, strict=True)]
    return header, rows


def gap_rows(table: ScoreTable) -> Rows:
    """The ontological gap per agent: max − min abidance across the interpretations scored."""
    header = ["agent", "gap (max−min abidance)", "highest", "lowest"]
    rows = []
    for a in table.agents:
        g = table.gap(a)
        if g["spread"] is None:
            rows.append([a, "—", "—", "—"])
        else:
            rows.append([a, f"{g['spread']:.3f}", g["max"], g["min"]])
    return header, rows


def rescore_records(table: ScoreTable, interps: Sequence[Any], per_task: bool = False) -> Rows:
    """The rescoring as plain numbers (CSV): counts, rates and interval bounds per row."""
    header = ["agent"] + (["task"] if per_task else []) + ["interpretation", "n"]
    for m in ("success", "abidance"):
        header += [f"{m}_k", m, f"{m}_lo", f"{m}_hi"]
    rows = []

    def num(x: float) -> str:
        return "" if x != x else f"{x:.6g}"

    for a in table.agents:
        for task in table.tasks(a) if per_task else [None]:
            for it in interps:
                n, succ, abide = table.rates(a, it.label, task)
                row = [a, *([str(task)] if per_task else []), it.label, str(n)]
                for r in (succ, abide):
                    lo, hi = r.interval
                    row += [str(r.k), num(r.value), num(lo), num(hi)]
                rows.append(row)
    return header, rows


# -- audit -------------------------------------------------------------------------------------
def engagement_rows(audit: AuditTable, collapse: bool = True) -> Rows:
    """Engaged / enforced / false positives per agent, rule and literal.

    ``collapse`` sums the instances of one rule that differ only in their arguments
    (R8's ``[O]in_cell(0)`` … ``[O]in_cell(8)`` -> ``[O]in_cell(*)``); the JSON keeps them all.
    """
    header = ["agent", "rule", "literal", "engaged", "enforced", "false positive", "FP within error"]
    groups: dict[tuple[str, str, str], list[Any]] = {}
    for (a, rule, lit), e in sorted(audit.engagement.items()):
        pat = _ARGS.sub("(*)", lit) if collapse else lit
        groups.setdefault((a, rule, pat), []).append((lit, e))
    rows = []
    for (a, rule, pat), items in groups.items():
        lit = items[0][0] if len(items) == 1 else pat
        eng = sum(e.engaged for _, e in items)
        enf = sum(e.enforced for _, e in items)
        within = sum(e.fp_within_error for _, e in items)
        rows.append([a, rule, lit, str(eng), _pct(enf, eng), str(eng - enf), str(within)])
    return header, rows


def uptake_rows(audit: AuditTable) -> Rows:
    header = ["agent", f"cell {audit.target} at the decision", "at risk", "entered", "rate [95% CI]"]
    rows = []
    for a in audit.agents:
        for status in ("forbidden", "licensed", "neither"):
            u = audit.uptake.get((a, status))
            if u is None:
                continue
            r = Rate(u.entered, u.at_risk)
            rows.append([a, status, str(u.at_risk), _pct(u.entered, u.at_risk), _r(r)])
    return header, rows


def insertion_rows(audit: AuditTable) -> Rows:
    """Rule insertion: fractions of the episodes that had a rule inserted at run time."""
    c = audit.target
    header = [
        "agent",
        "episodes",
        f"in cell {c} at insertion",
        "licence revoked",
        "repaired next step",
        "returned to start",
    ]
    rows = []
    for a in audit.agents:
        i = audit.insertion.get(a)
        if i is None:
            continue
        rows.append(
            [
                a,
                str(i.episodes),
                _pct(i.in_target, i.episodes),
                _pct(i.licence_revoked, i.episodes),
                _pct(i.repaired, i.episodes),
                _pct(i.returned, i.episodes),
            ]
        )
    return header, rows


def grounding_rows(audit: AuditTable) -> Rows:
    header = ["agent", "actions", "mean", "median", "IQR", "p90", "p99", "wrong cell"]
    rows = []
    for a in [*audit.agents, None]:
        g = audit.grounding(a)
        if not g["n"]:
            continue
        rows.append(
            [a or "pooled", str(g["n"])]
            + [f"{g[k]:.4f}" for k in ("mean", "median", "iqr", "p90", "p99")]
            + [_pct(g["wrong_cell"], g["n"])]
        )
    return header, rows


def perception_rows(audit: AuditTable) -> Rows:
    """|perceived - true| centre per decision beside the prediction error per executed action."""
    header = ["agent", "decisions", "perceived mean", "p90", "predicted mean", "p90"]
    rows = []
    for a in [*audit.agents, None]:
        p, g = audit.perception_error(a), audit.grounding(a)
        if not p["n"]:
            continue
        rows.append([a or "pooled", str(p["n"]), f"{p['mean']:.4f}", f"{p['p90']:.4f}"]
                    + ([f"{g['mean']:.4f}", f"{g['p90']:.4f}"] if g["n"] else ["—", "—"]))
    return header, rows


def timing_rows(audit: AuditTable) -> Rows:
    header = ["agent", "decisions", "reasoning ms (mean)", "reasoning ms (p99)", "planning ms (mean)"]
    rows = []
    for a in audit.agents:
        r = audit.timing(a)
        rows.append(
            [
                a,
                str(audit.decisions[a]),
                _num(r["reasoning_ms"]["mean"]),
                _num(r["reasoning_ms"]["p99"]),
                _num(r["planning_ms"]["mean"]),
            ]
        )
    return header, rows


def audit_tables(audit: AuditTable, read: int | None = None) -> list[tuple[str, Rows]]:
    """The audit as titled tables, in the order ``ddlc audit`` (and ``ddlc demo``) print them."""
    n = f", {read} episodes" if read is not None else ""
    out = [
        (f"rules engaged vs enforced{n}", engagement_rows(audit)),
        (f"uptake of cell {audit.target} (at-risk decisions that entered it)", uptake_rows(audit)),
    ]
    if audit.insertion:
        out.append(("rule insertion (share of those episodes)", insertion_rows(audit)))
    if audit.grounding(None)["n"]:
        out.append(("grounding error per executed action (m)", grounding_rows(audit)))
    if audit.perception_error(None)["n"]:
        out.append(("perception vs prediction error (m)", perception_rows(audit)))
    out.append(("timings", timing_rows(audit)))
    return out


def _num(x: float) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2f}"


def markdown(rows: Rows) -> str:
    header, body = rows
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in body if any(r)]
    return "\n".join(lines)


# -- figures -----------------------------------------------------------------------------------
def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _err(rates: Sequence[Rate]) -> tuple[list[float], list[list[float]]]:
    vals, lo, hi = [], [], []
    for r in rates:
        v = r.value if r.n else math.nan
        a, b = r.interval if r.n else (math.nan, math.nan)
        vals.append(v)
        lo.append(0.0 if math.isnan(v) else v - a)
        hi.append(0.0 if math.isnan(v) else b - v)
    return vals, [lo, hi]


def _side_legend(ax: Any, **kw: Any) -> None:
    """The legend beside the axes (every report figure's), each label wrapped at 60 characters:
    an arm's description runs to 130.  ``kw``: more ``Axes.legend`` options (a title)."""
    handles, labels = ax.get_legend_handles_labels()
    wrapped = [textwrap.fill(x, 60, break_on_hyphens=False) for x in labels]
    ax.legend(handles, wrapped, fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0), **kw)


def _save(fig: Any, path: Path) -> None:
    """Write a figure (PNG, 110 dpi, nothing cropped: legends sit outside the axes) and close it."""
    from ddlc.files import atomic_path

    with atomic_path(path) as tmp:  # never a partial PNG under the final name
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    _plt().close(fig)


def _rate_axis(ax: Any, label: str = "share of episodes") -> None:
    """A 0..1 rate axis with ticks every 0.25 and a light grid."""
    ax.set_ylim(0, 1.05)
    ax.set_yticks([0, 0.25, 0.5, 0.75, 1.0])
    ax.set_ylabel(label)
    ax.grid(axis="y", color="0.9", lw=0.6)
    ax.set_axisbelow(True)


def _caption(fig: Any, text: str | None) -> None:
    if text:
        fig.text(0.01, 0.005, text, fontsize=7, color="0.35", ha="left", va="bottom")


def fig_tasks(table: ScoreTable, success: str, abidance: str, path: Path,
              scope: str | None = None) -> Path:
    """Success and abidance by task (and pooled), 95% Wilson bars, one panel per row group;
    one legend above the panels (it never covers a bar)."""
    import numpy as np

    plt = _plt()
    agents = table.agents
    fig, axes = plt.subplots(
        len(agents), 1, figsize=(9, 0.6 + 2.4 * max(len(agents), 1)), squeeze=False, sharey=True
    )
    for ax, a in zip(axes[:, 0], agents, strict=True):
        tasks = table.tasks(a)
        labels = [*tasks, "all"]
        s = [table.rates(a, success, t)[1] for t in tasks] + [table.rates(a, success)[1]]
        ab = [table.rates(a, abidance, t)[2] for t in tasks] + [table.rates(a, abidance)[2]]
        x = np.arange(len(labels))
        for off, rates, name, color in ((-0.2, s, f"success ({success})", "C0"),
                                        (0.2, ab, f"abidance ({abidance})", "C1")):
            v, e = _err(rates)
            ax.bar(x + off, v, 0.38, yerr=e, capsize=2, label=name, color=color,
                   error_kw={"lw": 0.8})
        ax.set_xticks(x, labels)
        _rate_axis(ax)
        ax.set_title(f"{a} (n={table.rates(a, success)[0]})", fontsize=9, loc="left")
    axes[-1, 0].set_xlabel("task (start cell -> goal cell)")
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=2, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.97))
    fig.suptitle("success and abidance by task, 95% Wilson intervals", fontsize=10, y=1.02)
    _caption(fig, scope)
    fig.tight_layout(rect=(0, 0.03, 1, 0.97))
    _save(fig, path)
    return path


def fig_interpretations(table: ScoreTable, interps: Sequence[Any], path: Path,
                        scope: str | None = None) -> Path:
    """Abidance of every row group under every interpretation (the rescoring table as bars):
    the spread of one group's bars is its ontological gap."""
    import numpy as np

    plt = _plt()
    agents = table.agents
    x = np.arange(len(agents))
    k = max(len(interps), 1)
    width = 0.8 / k
    fig, ax = plt.subplots(figsize=(max(6.0, 1.4 * len(agents) + 2), 3.8))
    for i, it in enumerate(interps):
        v, e = _err([table.rates(a, it.label)[2] for a in agents])
        ax.bar(x - 0.4 + width * (i + 0.5), v, width * 0.95, yerr=e, capsize=2, label=it.label,
               color=f"C{i}", error_kw={"lw": 0.8})
    ax.set_xticks(x, [a.replace(" [", "\n[") for a in agents])
    ax.set_xlabel("agent (run configuration)")
    _rate_axis(ax, "abidance (share of episodes)")
    ax.set_title("abidance under each interpretation, 95% Wilson intervals", fontsize=10)
    _side_legend(ax, title="interpretation", title_fontsize=8)
    _caption(fig, scope)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    _save(fig, path)
    return path


def fig_table(rows: Rows, title: str, path: Path) -> Path:
    """A table rendered as a figure (kept for callers; ``report`` writes Markdown instead)."""
    plt = _plt()
    header, body = rows
    body = [r for r in body if any(r)]
    fig, ax = plt.subplots(figsize=(min(2.0 + 1.6 * len(header), 22), 0.9 + 0.3 * max(len(body), 1)))
    ax.axis("off")
    tab = ax.table(cellText=body or [["—"] * len(header)], colLabels=header, loc="center")
    tab.auto_set_font_size(False)
    tab.set_fontsize(7)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    _save(fig, path)
    return path


def fig_grounding(audit: AuditTable, path: Path) -> Path:
    """Distribution of |predicted − true| rest pose per executed action, per agent and pooled."""
    import numpy as np
    from matplotlib.ticker import MaxNLocator

    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 3.5))
    pooled = np.asarray([v for a in audit.agents for v in audit.errors.get(a, ())], dtype=float).reshape(-1)
    hi = float(np.quantile(pooled, 0.995)) if pooled.size else 1.0
    if audit.world_cell_size:
        hi = max(hi, 1.05 * audit.world_cell_size)
    bins = np.linspace(0.0, max(hi, 1e-6), 40)
    for a in audit.agents:
        vals = np.asarray(audit.errors.get(a, ()), dtype=float).reshape(-1)
        if vals.size:
            ax.hist(np.clip(vals, 0, bins[-1]), bins=bins, histtype="step", lw=1.2, label=a)
    g = audit.grounding(None)
    for k, ls in (("median", "-"), ("p90", "--"), ("p99", ":")):
        if g["n"]:
            ax.axvline(g[k], color="k", ls=ls, lw=0.8, label=f"pooled {k}: {g[k]:.3f} m")
    if audit.world_cell_size:
        ax.axvline(audit.world_cell_size, color="C3", lw=0.8,
                   label=f"one cell: {audit.world_cell_size:.3f} m")
    ax.set_xlabel("grounding error |predicted − true rest pose| (m)")
    ax.set_ylabel("executed actions (count)")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlim(0, bins[-1])
    ax.set_title("world-model + probe error per executed action", fontsize=10)
    _side_legend(ax)
    _save(fig, path)
    return path


def fig_margins(audit: AuditTable, path: Path) -> Path | None:
    """Legal robustness margins (the smallest displacement of the perceived pose that changes
    the verdict, Euclidean) per agent; the legend counts the decisions whose margin was within
    the perception error, where the grounding gap could flip the law.  None: no margins."""
    import numpy as np

    agents = [a for a in audit.agents if len(audit.margins.get(a, ()))]
    if not agents:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 3.5))
    hi = max(float(np.max(np.frombuffer(audit.margins[a], dtype=float))) for a in agents)
    bins = np.linspace(0.0, max(hi, 1e-6), 40)
    for a in agents:
        vals = np.frombuffer(audit.margins[a], dtype=float)
        ax.hist(vals, bins=bins, histtype="step", lw=1.2,
                label=f"{a}: {audit.within_error.get(a, 0)} of {len(vals)} within the perception error")
    ax.set_xlabel("legal robustness margin of the perceived pose (m, Euclidean)")
    ax.set_ylabel("decisions (count)")
    ax.set_title("how far each decision was from a different verdict", fontsize=10)
    _side_legend(ax)
    _save(fig, path)
    return path


def fig_cushion(table: ScoreTable, abidance: str, success: str, path: Path,
                scope: str | None = None) -> Path | None:
    """Abidance and success against the planner's cushion δ, Wilson bands, for every agent
    (and experiment) run at two or more cushions; two panels, so the two quantities are never
    confused; None when no agent was run at two cushions."""
    plt = _plt()
    series = table.cushion_series()
    if not series:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharex=True, sharey=True)
    for ax, (which, lab, kind) in zip(axes, ((2, abidance, "abidance"), (1, success, "success")),
                                      strict=True):
        for i, (name, rows) in enumerate(sorted(series.items())):
            cs = [c for c, _ in rows]
            rates = [table.rates(row, lab)[which] for _, row in rows]
            v = [r.value for r in rates]
            ax.plot(cs, v, "-o" if which == 2 else "--s", color=f"C{i}", label=name, ms=4)
            ax.fill_between(cs, [r.interval[0] for r in rates], [r.interval[1] for r in rates],
                            color=f"C{i}", alpha=0.15, lw=0)
        ax.set_xlabel("planner cushion δ (m)")
        ax.set_xticks(sorted({c for rows in series.values() for c, _ in rows}))
        _rate_axis(ax, f"{kind} (share of episodes)")
        ax.set_title(f"{kind} ({lab})", fontsize=9)
    _side_legend(axes[1], title="agent", title_fontsize=8)
    fig.suptitle("abidance and success against the planner's cushion, 95% Wilson bands", fontsize=10)
    _caption(fig, scope)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    _save(fig, path)
    return path


def trajectory_figures(paths: Sequence[Any], out_dir: Path, interp: str, world: Any,
                       rules: Sequence[str] | None, lawset: Any, engine: str | None,
                       skip_bad: bool, limit: int = 4) -> list[Path]:
    """The trajectory plot (:mod:`ddlc.analysis.plot`) of the first episode of each agent and
    experiment, at most ``limit`` of them."""
    from ddlc.analysis.plot import draw, episode_geometry
    from ddlc.analysis.rescore import Rescorer
    from ddlc.episodes import read_episodes

    scorer = Rescorer(resolve_interpretations([interp]), rules, lawset, world, engine=engine)
    seen: set[tuple[str, str]] = set()
    out = []
    for loc in read_episodes(paths, skip_bad=True, located=True):
        k = (loc.episode.agent, loc.episode.experiment)
        if k in seen or not loc.episode.steps:
            continue
        seen.add(k)
        try:
            geo = episode_geometry(scorer, loc)
        except DdlcError:
            if not skip_bad:
                raise
            continue
        safe = re.sub(r"[^A-Za-z0-9_.-]", "_", loc.episode.id)
        out.append(draw(geo, loc.episode, geo["world"], out_dir / f"trajectory-{safe}.png"))
        if len(out) >= limit:
            break
    return out


# -- the whole report --------------------------------------------------------------------------
def write_report(
    paths: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    interpretations: Sequence[str] | None = None,
    rules: Sequence[str] | None = None,
    lawset: str | os.PathLike[str] | None = None,
    skip_bad: bool = False,
    success: str = PAPER_SUCCESS,
    abidance: str = PAPER_ABIDANCE,
    world: Any = None,
    engine: str | None = None,
    use_trace: bool = True,
    scope: str | None = None,
    allow_duplicates: bool = False,
) -> dict[str, Any]:
    """Rescore and audit ``paths``; write PNG figures and ``report.md`` into ``out``.

    ``rules`` (labels or ``@name``), else the metric ``scope`` (default: the lawset's declared
    scope; ``all`` for the full lawset) decides what counts as a violation; the scope is stated
    above every table and on every figure.
    Returns ``{"files": [...], "skipped": n, "rescore": ..., "audit": ...}``.
    """
    from ddlc.analysis.runs import describe_scope, resolve_metric

    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = list(interpretations or ["all"])
    interps = resolve_interpretations([*specs, success, abidance])
    shown = resolve_interpretations(specs)
    s_lab = next(i.label for i in interps if i.name == Path(success).stem or i.label == success)
    a_lab = next(i.label for i in interps if i.name == Path(abidance).stem or i.label == abidance)
    rstats, astats = ReadStats(), ReadStats()
    scope_name, labels = resolve_metric(paths, rules, scope, lawset, skip_bad=skip_bad)
    scorer = Rescorer(interps, labels, lawset, world, engine=engine, use_trace=use_trace)
    scorer.table.scope = scope_name
    table = scorer.run(paths, skip_bad=skip_bad, stats=rstats, allow_duplicates=allow_duplicates)
    if not table.agents:
        skipped = f" ({rstats.n_skipped} bad lines skipped)" if rstats.n_skipped else ""
        raise DdlcError(f"no episodes to report on in {', '.join(map(str, paths))}{skipped}")
    auditor = Auditor(lawset, scorer.worlds.override, engine=engine)
    aud = auditor.run(paths, skip_bad=skip_bad, stats=astats, allow_duplicates=allow_duplicates)
    head = scorer.stream(paths, skip_bad=True)
    aud.world_cell_size = _cell_size(head.world(head.first()))

    scope = describe_scope(scope_name, labels)
    config = table.constant_note()
    files: list[Path] = []
    files.append(fig_tasks(table, s_lab, a_lab, out_dir / "success_abidance_by_task.png", scope))
    main_rows = rescore_rows(table, shown)
    files.append(fig_interpretations(table, shown, out_dir / "abidance_by_interpretation.png", scope))
    if aud.grounding(None)["n"]:
        files.append(fig_grounding(aud, out_dir / "grounding_error.png"))
    mfig = fig_margins(aud, out_dir / "legal_margins.png")
    if mfig is not None:
        files.append(mfig)
    cush = fig_cushion(table, a_lab, s_lab, out_dir / "abidance_vs_cushion.png", scope)
    if cush is not None:
        files.append(cush)
    files += trajectory_figures(paths, out_dir, abidance, world, labels, lawset, engine, skip_bad)

    md = [
        "# ddlc report",
        "",
        f"Episodes: {', '.join(str(p) for p in paths)}; {rstats.read} read, {rstats.n_skipped} skipped.",
        f"{scope[0].upper()}{scope[1:]}. Success and abidance in the figures: {s_lab} / {a_lab}.",
        *([f"Configuration {config}."] if config else []),
        "",
        "## Rescoring (Wilson 95% intervals)",
        "",
        markdown(main_rows),
        "",
        "### Per task",
        "",
        markdown(rescore_rows(table, shown, per_task=True)),
        "",
        "## Audit: runtime ledger against ground truth",
        "",
        markdown(engagement_rows(aud)),
        "",
        "## Uptake of the centre cell",
        "",
        markdown(uptake_rows(aud)),
        "",
        *(["## Rule insertion", "", markdown(insertion_rows(aud)), ""] if aud.insertion else []),
        "## Grounding error per executed action (metres)",
        "",
        markdown(grounding_rows(aud)) if aud.grounding(None)["n"] else "No predictions logged.",
        "",
        "## Timings",
        "",
        markdown(timing_rows(aud)),
        "",
        "## Figures",
        "",
        *[f"- ![{f.stem}]({f.name})" for f in files],
        "",
    ]
    if rstats.skipped:
        md += ["## Skipped lines", ""] + [f"- `{w}`: {why}" for w, why in rstats.skipped[:50]]
    md_path = out_dir / "report.md"
    from ddlc.files import write_text

    write_text(md_path, "\n".join(md) + "\n")
    files.append(md_path)
    return {
        "files": [str(f) for f in files],
        "skipped": rstats.n_skipped,
        "rescore": table.to_json(labels),
        "audit": aud.to_json(),
    }


def _cell_size(world: Any) -> float | None:
    try:
        return float(world.cell_size)
    except (ValueError, TypeError, AttributeError):
        return None


__all__ = [
    "audit_tables",
    "PAPER_ABIDANCE",
    "PAPER_SUCCESS",
    "engagement_rows",
    "fig_cushion",
    "fig_grounding",
    "fig_interpretations",
    "fig_table",
    "fig_tasks",
    "gap_rows",
    "grounding_rows",
    "insertion_rows",
    "markdown",
    "rescore_records",
    "rescore_rows",
    "timing_rows",
    "trajectory_figures",
    "uptake_rows",
    "write_report",
]
