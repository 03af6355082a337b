"""``ddlc demo``: a small end-to-end batch, then rescoring, the audit tables and figures.

Three agents (social, deviant, realistic) run the baseline experiment on every task with a
couple of variations, the social agent also runs the rule-insertion experiment; the logs are
then rescored under the four built-in interpretations, audited against ground truth, and
written up as figures and ``report.md`` by :func:`ddlc.report.write_report`.  It is sized to
finish in a few minutes on two cores.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

DEMO_AGENTS = ("social", "deviant", "realistic")
DEMO_VARIATIONS = 4


def demo_jobs(variations: int = DEMO_VARIATIONS, samples: int | None = None) -> list[tuple[Any, Any]]:
    """The (config, episode) pairs of the demo batch."""
    from ddlc.plan.experiment import RunConfig, make_specs, parse_tasks
    from ddlc.world import load_world

    specs = make_specs(parse_tasks("all", load_world()), variations)
    cfgs = [RunConfig(agent=a, samples=samples) for a in DEMO_AGENTS]
    cfgs.append(RunConfig(agent="social", experiment="insertion", samples=samples))
    return [(c, s) for c in cfgs for s in specs]


def print_rows(console: Console, rows: tuple[list[str], list[list[str]]], title: str) -> None:
    """Render a (header, rows) table of :mod:`ddlc.report` with rich (wide enough to read)."""
    header, body = rows
    t = Table(title=title, title_justify="left")
    for i, h in enumerate(header):
        t.add_column(h, justify="left" if i < 2 else "right")
    for r in body:
        t.add_row(*r)
    wide = Console(file=console.file, highlight=False, soft_wrap=False,
                   width=max(console.width, 120, 22 * len(header)))
    wide.print(t)


def insertion_rows(summary: dict[str, dict[str, int]]) -> tuple[list[str], list[list[str]]]:
    header = ["agent", "episodes", "in centre at t=3", "CTD duty in force", "left by t=4",
              "returned to start"]
    rows = []
    for a, r in sorted(summary.items()):
        rows.append([a, str(r["episodes"]), str(r["in_centre"]), str(r["duty"]),
                     str(r["repaired"]), str(r["returned"])])
    return header, rows


def run_demo(
    out: str | Path = "ddlc-demo",
    jobs: int = 2,
    variations: int = DEMO_VARIATIONS,
    samples: int | None = None,
    console: Console | None = None,
) -> dict[str, Any]:
    """Run the demo batch into ``out/episodes``, report into ``out/report``; returns a summary."""
    from ddlc.audit import audit
    from ddlc.cli.run_cmd import run_with_progress
    from ddlc.report import (
        engagement_rows,
        grounding_rows,
        rescore_rows,
        timing_rows,
        uptake_rows,
        write_report,
    )
    from ddlc.rescore import rescore, resolve_interpretations

    con = console or Console(highlight=False)
    t0 = time.perf_counter()
    out = Path(out)
    ep_dir, rep_dir = out / "episodes", out / "report"
    jl = demo_jobs(variations, samples)
    con.print(f"ddlc demo: {len(jl)} episodes ({', '.join(DEMO_AGENTS)} on the baseline; social "
              f"on rule insertion), {jobs} worker(s) -> {ep_dir}")
    res = run_with_progress(jl, ep_dir, jobs, console=con)
    files = [str(f) for f in res.files if f.exists()]
    baseline = [f for f in files if "-baseline" in Path(f).name]
    rep = write_report(baseline, rep_dir)
    interps = resolve_interpretations(["all"])
    print_rows(con, rescore_rows(rescore(baseline, ["all"]), interps),
               f"rescoring, baseline, {len(baseline)} logs (full lawset)")
    r2 = rescore(baseline, ["all"], rules=["R2"])
    print_rows(con, rescore_rows(r2, interps), "rescoring R2 alone (the paper's Table 2)")
    aud = audit(files)
    print_rows(con, engagement_rows(aud), "audit: rules engaged vs enforced")
    print_rows(con, uptake_rows(aud), "uptake of the centre cell (at-risk decisions that entered)")
    print_rows(con, grounding_rows(aud), "grounding error per executed action (m)")
    print_rows(con, timing_rows(aud), "timings")
    from ddlc.plan.experiment import insertion_summary

    print_rows(con, insertion_rows(insertion_summary(files)), "rule insertion (R11 at t=3)")
    con.print(f"demo finished in {time.perf_counter() - t0:.0f} s. Episodes: {ep_dir}/ ; "
              f"figures and report.md: {rep_dir}/", markup=False, soft_wrap=True)
    return {"episodes": files, "report": rep["files"], "failed": res.failed}
