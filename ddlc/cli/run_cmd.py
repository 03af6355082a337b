"""``ddlc sim run``: agents in the MuJoCo world, logged as ``ddlc.episode/2``."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console

from ddlc.cli.app import app, sim_app
from ddlc.cli.output import FORMAT, JSON, Format, pick, print_json, print_table, write_csv
from ddlc.errors import DdlcError
from ddlc.harness.plan.agents import AGENTS
from ddlc.harness.plan.models import MODELS
from ddlc.reason import ENGINES
from ddlc.registry import Registry


def _known(reg: Registry) -> str:
    """The registered names for a help text (a broken plug-in must not break ``--help``)."""
    try:
        return ", ".join(reg.names())
    except DdlcError:
        return ", ".join(sorted(reg._entries))


AGENT_HELP = f"Agent(s), comma-separated: {_known(AGENTS)}."


def _split(text: str) -> list[str]:
    return [a.strip() for a in text.split(",") if a.strip()]


@sim_app.command("run")
def run(
    agent: str = typer.Option("social", "--agent", "-a", help=AGENT_HELP),
    scenario: str | None = typer.Option(
        None, "--scenario", "-s",
        help="Scenario name (see `ddlc sim scenarios`) or TOML file (default: paper-baseline).",
    ),
    experiment: str | None = typer.Option(
        None, "--experiment", "-e",
        help="Alias: baseline = --scenario paper-baseline, insertion = paper-insertion.",
    ),
    world: str | None = typer.Option(None, "--world", help="World file replacing the scenario's."),
    embodiment: str | None = typer.Option(
        None, "--embodiment", help="What pushes the cube: paddle or franka (default: the scenario's)."
    ),
    lawset: str | None = typer.Option(
        None, "--lawset", help="Lawset file replacing the scenario's."
    ),
    tasks: str = typer.Option(
        "all", "--tasks", "-t",
        help="Tasks as start-goal pairs (0-8,1-7), start cells, or all (the scenario's).",
    ),
    variations: int | None = typer.Option(
        None, "--variations", "-n", min=1, help="Variations per task (default: the scenario's)."
    ),
    interp: str = typer.Option(
        "footprint-full-path", "--interp", help="Interpretation the planner enforces (name or TOML)."
    ),
    cushion: float | None = typer.Option(None, "--cushion", min=0.0, help="Cushion delta (m)."),
    model: str = typer.Option("analytic", "--model", help=f"World model: {_known(MODELS)}."),
    samples: int | None = typer.Option(
        None, "--samples", min=1, help="RRT samples per step (default 512; 128 with physics)."
    ),
    strokes: int | None = typer.Option(
        None, "--strokes", min=1, help="Candidate strokes per extension (default 64; 16 physics)."
    ),
    noise: float = typer.Option(
        0.015, "--noise", min=0.0, help="Analytic model: prediction noise sd (m)."
    ),
    noise_model: str = typer.Option(
        "gauss", "--noise-model", help="Analytic model: noise shape gauss, t or mixture (heavier tails)."
    ),
    perception_noise: float | None = typer.Option(
        None, "--perception-noise", min=0.0,
        help="Analytic model: perceive the true pose plus Gaussian error of this sd (m), drawn apart "
             "from the prediction noise (default: it perceives its own last prediction).",
    ),
    wm: str | None = typer.Option(
        None, "--wm", help="--model wm/wm-state: checkpoint file or shipped name (sup, ae; default sup)."
    ),
    max_steps: int | None = typer.Option(
        None, "--max-steps", min=1, help="Decisions per episode (default: the scenario's)."
    ),
    lam: float | None = typer.Option(
        None, "--lambda", min=0.0, help="Deviant: price of one violation in metres (0.067)."
    ),
    engine: str = typer.Option("native", "--engine", help=f"Reasoning engine: {_known(ENGINES)}."),
    seed: int = typer.Option(0, "--seed", help="Offset added to the task file's seed."),
    jobs: int = typer.Option(1, "--jobs", "-j", min=1, help="Parallel worker processes."),
    out: Path = typer.Option(Path("runs"), "--out", "-o", help="Output folder for *.jsonl."),
) -> None:
    """Run agents on the pusher tasks; resumable (episodes already in DIR are skipped)."""
    from ddlc.cli.paths import out_dir
    from ddlc.harness.plan.experiment import RunConfig, make_specs, parse_tasks
    from ddlc.harness.scenario import EXPERIMENT_ALIASES
    from ddlc.lower.world import load_world

    agents = _split(agent)
    if not agents:
        raise DdlcError("--agent: give at least one agent")
    for a in agents:
        AGENTS.get(a)
    if scenario is not None and experiment is not None:
        raise DdlcError("give --scenario or --experiment, not both")
    if experiment is not None and experiment not in EXPERIMENT_ALIASES:
        raise DdlcError(f"unknown experiment {experiment!r}; expected one of: "
                        f"{', '.join(EXPERIMENT_ALIASES)} (or --scenario NAME|FILE)")
    if scenario is None and (world is not None or lawset is not None):
        scenario = EXPERIMENT_ALIASES[experiment or "baseline"]
    kw = {"scenario": scenario} if scenario is not None else {
        "experiment": experiment or "baseline"}
    cfgs = [
        RunConfig(agent=a, interp=interp, cushion=cushion, model=model,
                  samples=samples, strokes=strokes, noise=noise, noise_model=noise_model, wm=wm,
                  perception_noise=perception_noise,
                  max_steps=max_steps, engine=engine, seed=seed, lam=lam, world=world, lawset=lawset,
                  embodiment=embodiment, **kw)
        for a in agents
    ]
    cfgs[0].check()
    sc = cfgs[0].spec()
    pairs = parse_tasks(tasks, load_world(sc.world), sc)
    specs = make_specs(pairs, variations or sc.tasks.variations)
    out = out_dir(out, "--out")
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

    from ddlc.harness.plan.experiment import run_jobs

    console = console or Console(stderr=True)
    with Progress(
        "[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
        TimeElapsedColumn(), "eta", TimeRemainingColumn(), console=console, transient=False,
    ) as bar:
        task = bar.add_task("episodes", total=len(jobs_list))
        fails: list[str] = []
        finished = [0]

        def done(eid: str, err: str | None) -> None:
            bar.advance(task)
            finished[0] += 1
            if err:
                fails.append(eid)
                bar.console.print(f"[red]failed[/red] {eid}: {err}", highlight=False)

        try:
            res = run_jobs(jobs_list, out, n_jobs=jobs, on_done=done)
        except KeyboardInterrupt:
            bar.stop()
            console.print(
                f"interrupted: {finished[0] - len(fails)} episodes written this run, the logs in"
                f" {out} are intact; rerun the same command to resume", highlight=False,
                soft_wrap=True)
            raise typer.Exit(130) from None
        bar.update(task, completed=len(jobs_list))
    files = ", ".join(str(f) for f in res.files)
    console.print(
        f"{res.written} episodes written, {res.skipped} already logged (skipped), "
        f"{len(res.failed)} failed in {res.seconds:.1f} s -> {files}",
        highlight=False,
    )
    return res


def _registry_table(reg: Registry, fmt: Format | None, as_json: bool) -> None:
    out = pick(fmt, as_json)
    entries = list(reg)
    if out is Format.json:
        items = [{"name": e.name, "help": e.help, "origin": e.origin} for e in entries]
        print_json({"entries": items}, f"ddlc.{reg.kind.replace(' ', '-')}s/1")
        return
    rows = ["name", "description", "origin"], [[e.name, e.help, e.origin] for e in entries]
    if out is Format.csv:
        write_csv([(reg.kind, rows)])
    else:
        print_table(rows)


@sim_app.command("models")
def models_(fmt: Format | None = FORMAT, as_json: bool = JSON) -> None:
    """List the world models known by name (built-in and entry points ``ddlc.models``)."""
    _registry_table(MODELS, fmt, as_json)


@sim_app.command("scenarios")
def scenarios_(fmt: Format | None = FORMAT, as_json: bool = JSON) -> None:
    """List the scenarios known by name (shipped and entry points ``ddlc.scenarios``)."""
    from ddlc.harness.scenario import SCENARIOS

    _registry_table(SCENARIOS, fmt, as_json)


@sim_app.command("agents")
def agents_(fmt: Format | None = FORMAT, as_json: bool = JSON) -> None:
    """List the agent types."""
    _registry_table(AGENTS, fmt, as_json)


@app.command("engines")
def engines_(fmt: Format | None = FORMAT, as_json: bool = JSON) -> None:
    """List the reasoning engines."""
    _registry_table(ENGINES, fmt, as_json)
