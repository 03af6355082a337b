"""``ddlc demo``: a small end-to-end batch, then rescoring, the audit tables and figures.

Three agents (social, deviant, realistic) run the baseline experiment on every task with a
couple of variations, the social agent also runs the rule-insertion experiment and, on one
variation per task, the baseline on the learned world model (``--model wm``); the logs are
then rescored under the four built-in interpretations, audited against ground truth, and
written up as figures and ``report.md`` by :func:`ddlc.analysis.report.write_report`.  It is sized to
finish in a few minutes on two cores.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import typer

from ddlc.cli.apps import app
from ddlc.cli.extras import MAX_JOBS, require
from ddlc.cli.output import print_table
from ddlc.cli.paths import out_dir

DEMO_AGENTS = ("social", "deviant", "realistic")
DEMO_VARIATIONS = 4


def demo_jobs(variations: int = DEMO_VARIATIONS, samples: int | None = None) -> list[tuple[Any, Any]]:
    """The (config, episode) pairs of the demo batch."""
    from ddlc.harness.plan.experiment import RunConfig, make_specs, parse_tasks
    from ddlc.lower.world_file import load_world

    pairs = parse_tasks("all", load_world())
    specs = make_specs(pairs, variations)
    cfgs = [RunConfig(agent=a, samples=samples) for a in DEMO_AGENTS]
    cfgs.append(RunConfig(agent="social", experiment="insertion", samples=samples))
    # The learned-model arm: social on the shipped `sup` world model, one variation per task
    # (it plans in latent space and perceives through the probes; ~1 s per action here).
    learned = RunConfig(agent="social", model="wm", samples=samples)
    return [(c, s) for c in cfgs for s in specs] + [(learned, s) for s in make_specs(pairs, 1)]


def run_demo(
    out: str | Path = "ddlc-demo",
    jobs: int = 2,
    variations: int = DEMO_VARIATIONS,
    samples: int | None = None,
    console: Any = None,
) -> dict[str, Any]:
    """Run the demo batch into ``out/episodes``, report into ``out/report``; returns a summary.

    The tables are those of ``ddlc rescore`` and ``ddlc audit`` (same builders, same row labels:
    ``social [baseline]`` and ``social [insertion]`` are two rows)."""
    from rich.console import Console

    from ddlc.analysis.audit import audit
    from ddlc.analysis.report import audit_tables, rescore_rows, write_report
    from ddlc.analysis.rescore import rescore, resolve_interpretations
    from ddlc.cli.run_cmd import run_with_progress

    con = console or Console(highlight=False)
    t0 = time.perf_counter()
    out = out_dir(Path(out), "--out")
    ep_dir, rep_dir = out / "episodes", out / "report"
    jl = demo_jobs(variations, samples)
    con.print(f"ddlc demo: {len(jl)} episodes ({', '.join(DEMO_AGENTS)} on the baseline; social "
              f"on rule insertion and on the learned model), {jobs} worker(s) -> {ep_dir}",
              markup=False, soft_wrap=True)
    res = run_with_progress(jl, ep_dir, jobs, console=con)
    files = [str(f) for f in res.files if f.exists()]
    baseline = [f for f in files if "-baseline" in Path(f).name]
    rep = write_report(baseline, rep_dir)
    from ddlc.analysis.runs import describe_scope

    interps = resolve_interpretations(["all"])
    for title, kw in ((f"rescoring, baseline, {len(baseline)} logs", {}),
                      ("rescoring, the full lawset", {"scope": "all"}),
                      ("rescoring R2 alone (the paper's Table 2)", {"rules": ["R2"]})):
        table = rescore(baseline, ["all"], **kw)
        rules = sorted(kw["rules"]) if "rules" in kw else None
        note = describe_scope(table.scope, rules if rules else _scope_rules(baseline, table.scope))
        print_table(rescore_rows(table, interps), title, con, note=note)
    aud = audit(files)
    for title, rows in audit_tables(aud, sum(aud.episodes.values())):
        print_table(rows, f"audit: {title}", con)
    con.print(f"demo finished in {time.perf_counter() - t0:.0f} s. Episodes: {ep_dir}/ ; "
              f"figures and report.md: {rep_dir}/", markup=False, soft_wrap=True)
    return {"episodes": files, "report": rep["files"], "failed": res.failed}


def _scope_rules(paths: list[str], scope: str) -> frozenset[str] | None:
    from ddlc.analysis.runs import first_lawsets, scope_rules

    return scope_rules(scope, first_lawsets(paths)[1])[1]


@app.command("demo")
def demo(
    out: Path = typer.Option(Path("ddlc-demo"), "--out", "-o", help="Output folder."),
    jobs: int = typer.Option(2, "--jobs", "-j", min=1, max=MAX_JOBS, help="Parallel worker processes."),
) -> None:
    """A small end-to-end batch (social, deviant, realistic), then rescoring, audit, figures."""
    require("sim", "ddlc demo")
    run_demo(out, jobs=jobs)
