"""Tables and figures from rescoring and auditing: PNG figures (matplotlib, Agg) and report.md.

The table builders (``*_rows``) return a header and rows of strings; the CLI renders them with
rich and :func:`write_report` as Markdown, so both show the same numbers.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ddlc.audit import Auditor, AuditTable
from ddlc.episodes import ReadStats
from ddlc.errors import DdlcError
from ddlc.rescore import Rescorer, ScoreTable, resolve_interpretations
from ddlc.stats import Rate

Rows = tuple[list[str], list[list[str]]]
_ARGS = re.compile(r"\([^()]*\)")

#: The paper's implemented metrics (bold in its Table 2): success on the centre, abidance on the
#: footprint along the full path.
PAPER_SUCCESS = "center-full-path"
PAPER_ABIDANCE = "footprint-full-path"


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
            parts = _label_parts(a) + ([f"task {task}"] if task is not None else []) + [f"n={n}"]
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
    header = ["agent", "rule", "literal", "engaged", "enforced", "false positive"]
    groups: dict[tuple[str, str, str], list[Any]] = {}
    for (a, rule, lit), e in sorted(audit.engagement.items()):
        pat = _ARGS.sub("(*)", lit) if collapse else lit
        groups.setdefault((a, rule, pat), []).append((lit, e))
    rows = []
    for (a, rule, pat), items in groups.items():
        lit = items[0][0] if len(items) == 1 else pat
        eng = sum(e.engaged for _, e in items)
        enf = sum(e.enforced for _, e in items)
        rows.append([a, rule, lit, str(eng), _pct(enf, eng), str(eng - enf)])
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


def fig_tasks(table: ScoreTable, success: str, abidance: str, path: Path) -> Path:
    """Success and abidance by task (and pooled), 95% Wilson bars, one panel per agent."""
    import numpy as np

    plt = _plt()
    agents = table.agents
    fig, axes = plt.subplots(
        len(agents), 1, figsize=(9, 2.6 * max(len(agents), 1)), squeeze=False, sharey=True
    )
    for ax, a in zip(axes[:, 0], agents, strict=True):
        tasks = table.tasks(a)
        labels = [*tasks, "All"]
        s = [table.rates(a, success, t)[1] for t in tasks] + [table.rates(a, success)[1]]
        ab = [table.rates(a, abidance, t)[2] for t in tasks] + [table.rates(a, abidance)[2]]
        x = np.arange(len(labels))
        for off, rates, name, alpha in ((-0.2, s, "success", 1.0), (0.2, ab, "abidance", 0.5)):
            v, e = _err(rates)
            ax.bar(x + off, v, 0.38, yerr=e, capsize=2, label=name, alpha=alpha, color="C0")
        ax.set_xticks(x, labels)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel(a)
        ax.legend(loc="lower right", fontsize=7)
    axes[0, 0].set_title(f"success ({success}) and abidance ({abidance}) by task, 95% Wilson CI")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_table(rows: Rows, title: str, path: Path) -> Path:
    """A table rendered as a figure."""
    plt = _plt()
    header, body = rows
    fig, ax = plt.subplots(figsize=(min(2.0 + 1.6 * len(header), 22), 0.9 + 0.4 * max(len(body), 1)))
    ax.axis("off")
    cells = [[c.replace(" [", "\n[") for c in r] for r in body] or [["—"] * len(header)]
    tab = ax.table(cellText=cells, colLabels=[h.replace(" ", "\n", 1) for h in header], loc="center")
    tab.auto_set_font_size(False)
    tab.set_fontsize(7)
    tab.scale(1.0, 2.2)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_grounding(audit: AuditTable, path: Path) -> Path:
    """Distribution of |predicted − true| rest pose per executed action, per agent and pooled."""
    import numpy as np

    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    pooled = np.asarray([v for a in audit.agents for v in audit.errors.get(a, ())], dtype=float).reshape(-1)
    hi = float(np.quantile(pooled, 0.995)) if pooled.size else 1.0
    bins = np.linspace(0.0, max(hi, 1e-6), 40)
    for a in audit.agents:
        vals = np.asarray(audit.errors.get(a, ()), dtype=float).reshape(-1)
        if vals.size:
            ax.hist(np.clip(vals, 0, bins[-1]), bins=bins, histtype="step", label=a)
    g = audit.grounding(None)
    for k, ls in (("median", "-"), ("p90", "--"), ("p99", ":")):
        if g["n"]:
            ax.axvline(g[k], color="k", ls=ls, lw=0.8, label=f"pooled {k} {g[k]:.3f} m")
    if audit.world_cell_size:
        ax.axvline(audit.world_cell_size, color="r", lw=0.8, label="one cell")
    ax.set_xlabel("WM + probe error |predicted − true| (m)")
    ax.set_ylabel("executed actions")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_cushion(table: ScoreTable, abidance: str, success: str, path: Path) -> Path | None:
    """Abidance (and success) against the planner's cushion δ, Wilson bands, for every agent
    (and experiment) run at two or more cushions; None when there is none."""
    plt = _plt()
    series = table.cushion_series()
    if not series:
        return None
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for i, (name, rows) in enumerate(sorted(series.items())):
        cs = [c for c, _ in rows]
        for which, lab, ls in ((2, abidance, "-"), (1, success, "--")):
            rates = [table.rates(row, lab)[which] for _, row in rows]
            v = [r.value for r in rates]
            lo = [r.interval[0] for r in rates]
            hi = [r.interval[1] for r in rates]
            kind = "abidance" if which == 2 else "success"
            ax.plot(cs, v, ls, marker="o", color=f"C{i}", label=f"{name} {kind}")
            ax.fill_between(cs, lo, hi, color=f"C{i}", alpha=0.15)
    ax.set_xlabel("planner cushion δ (m)")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"abidance ({abidance}) against cushion, 95% Wilson bands", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
) -> dict[str, Any]:
    """Rescore and audit ``paths``; write PNG figures and ``report.md`` into ``out``.

    Returns ``{"files": [...], "skipped": n, "rescore": ..., "audit": ...}``.
    """
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = list(interpretations or ["all"])
    interps = resolve_interpretations([*specs, success, abidance])
    shown = resolve_interpretations(specs)
    s_lab = next(i.label for i in interps if i.name == Path(success).stem or i.label == success)
    a_lab = next(i.label for i in interps if i.name == Path(abidance).stem or i.label == abidance)
    rstats, astats = ReadStats(), ReadStats()
    scorer = Rescorer(interps, rules, lawset, world, engine=engine, use_trace=use_trace)
    table = scorer.run(paths, skip_bad=skip_bad, stats=rstats)
    if not table.agents:
        skipped = f" ({rstats.n_skipped} bad lines skipped)" if rstats.n_skipped else ""
        raise DdlcError(f"no episodes to report on in {', '.join(map(str, paths))}{skipped}")
    auditor = Auditor(lawset, scorer.worlds.override, engine=engine)
    aud = auditor.run(paths, skip_bad=skip_bad, stats=astats)
    aud.world_cell_size = _cell_size(scorer.world)

    files: list[Path] = []
    files.append(fig_tasks(table, s_lab, a_lab, out_dir / "success_abidance_by_task.png"))
    main_rows = rescore_rows(table, shown)
    title = "rescoring" + (f" ({', '.join(rules)} only)" if rules else " (full lawset)")
    files.append(fig_table(main_rows, title, out_dir / "rescore_table.png"))
    if aud.grounding(None)["n"]:
        files.append(fig_grounding(aud, out_dir / "grounding_error.png"))
    cush = fig_cushion(table, a_lab, s_lab, out_dir / "abidance_vs_cushion.png")
    if cush is not None:
        files.append(cush)

    md = [
        "# ddlc report",
        "",
        f"Episodes: {', '.join(str(p) for p in paths)}; {rstats.read} read, {rstats.n_skipped} skipped.",
        f"Rules scored: {', '.join(rules) if rules else 'all (full lawset)'}. "
        f"Success and abidance in the figures: {s_lab} / {a_lab}.",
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
    md_path.write_text("\n".join(md) + "\n", encoding="utf-8")
    files.append(md_path)
    return {
        "files": [str(f) for f in files],
        "skipped": rstats.n_skipped,
        "rescore": table.to_json(rules),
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
    "fig_table",
    "fig_tasks",
    "gap_rows",
    "grounding_rows",
    "insertion_rows",
    "markdown",
    "rescore_records",
    "rescore_rows",
    "timing_rows",
    "uptake_rows",
    "write_report",
]
