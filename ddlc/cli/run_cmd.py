"""``ddlc sim run``: agents in the MuJoCo world, logged as ``ddlc.episode/1``."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console

from ddlc.cli.app import sim_app
from ddlc.errors import DdlcError

AGENT_HELP = "Agent(s), comma-separated: social, deviant, realistic, oracle."


def _split(text: str) -> list[str]:
    return [a.strip() for a in text.split(",") if a.strip()]


@sim_app.command("run")
def run(
    agent: str = typer.Option("social", "--agent", "-a", help=AGENT_HELP),
    experiment: str = typer.Option(
        "baseline", "--experiment", "-e",
        help="baseline (laws 1-10, sign yellow at t=1) or insertion (R11 inserted at t=3).",
    ),
    tasks: str = typer.Option(
        "all", "--tasks", "-t", help="Tasks as start-goal pairs (0-8,1-7), start cells, or all."
    ),
    variations: int = typer.Option(50, "--variations", "-n", min=1, help="Variations per task."),
    interp: str = typer.Option(
        "footprint-full-path", "--interp", help="Interpretation the planner enforces (name or TOML)."
    ),
    cushion: float | None = typer.Option(None, "--cushion", min=0.0, help="Cushion delta (m)."),
    model: str = typer.Option("analytic", "--model", help="World model: analytic or physics."),
    samples: int | None = typer.Option(
        None, "--samples", min=1, help="RRT samples per step (default 512; 128 with physics)."
    ),
    strokes: int | None = typer.Option(
        None, "--strokes", min=1, help="Candidate strokes per extension (default 64; 16 physics)."
    ),
    noise: float = typer.Option(
        0.015, "--noise", min=0.0, help="Analytic model: prediction noise sd (m)."
    ),
    max_steps: int = typer.Option(12, "--max-steps", min=1, help="Decisions per episode."),
    lam: float | None = typer.Option(
        None, "--lambda", min=0.0, help="Deviant: price of one violation in metres (0.067)."
    ),
    engine: str = typer.Option("native", "--engine", help="Reasoning engine: native or clingo."),
    seed: int = typer.Option(0, "--seed", help="Offset added to the task file's seed."),
    jobs: int = typer.Option(1, "--jobs", "-j", min=1, help="Parallel worker processes."),
    out: Path = typer.Option(Path("runs"), "--out", "-o", help="Output folder for *.jsonl."),
) -> None:
    """Run agents on the pusher tasks; resumable (episodes already in DIR are skipped)."""
    from ddlc.plan.experiment import RunConfig, make_specs, parse_tasks
    from ddlc.world import load_world

    agents = _split(agent)
    if not agents:
        raise DdlcError("--agent: give at least one agent")
    cfgs = [
        RunConfig(agent=a, experiment=experiment, interp=interp, cushion=cushion, model=model,
                  samples=samples, strokes=strokes, noise=noise, max_steps=max_steps,
                  engine=engine, seed=seed, lam=lam)
        for a in agents
    ]
    cfgs[0].check()
    pairs = parse_tasks(tasks, load_world(None))
    specs = make_specs(pairs, variations)
    jobs_list = [(c, s) for c in cfgs for s in specs]
    res = run_with_progress(jobs_list, out, jobs)
    if res.failed:
        raise DdlcError(f"{len(res.failed)} episode(s) failed; rerun to retry them")


def run_with_progress(jobs_list: list, out: Path, jobs: int, console: Console | None = None):
    """Run (config, spec) pairs with a rich progress bar; prints a one-line summary."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from ddlc.plan.experiment import run_jobs

    console = console or Console(stderr=True)
    with Progress(
        "[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
        TimeElapsedColumn(), "eta", TimeRemainingColumn(), console=console, transient=False,
    ) as bar:
        task = bar.add_task("episodes", total=len(jobs_list))
        fails: list[str] = []

        def done(eid: str, err: str | None) -> None:
            bar.advance(task)
            if err:
                fails.append(eid)
                bar.console.print(f"[red]failed[/red] {eid}: {err}", highlight=False)

        res = run_jobs(jobs_list, out, n_jobs=jobs, on_done=done)
        bar.update(task, completed=len(jobs_list))
    files = ", ".join(str(f) for f in res.files)
    console.print(
        f"{res.written} episodes written, {res.skipped} already logged (skipped), "
        f"{len(res.failed)} failed in {res.seconds:.1f} s -> {files}",
        highlight=False,
    )
    return res
