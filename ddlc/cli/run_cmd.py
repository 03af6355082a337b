"""``ddlc sim run``: agents in the MuJoCo world, logged as ``ddlc.episode/2``.

The registries (agents, models, engines) are imported only when a command runs, so that
``ddlc --version`` or ``ddlc reason`` never loads numpy through the planner's modules."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from ddlc.cli.apps import app, sim_app
from ddlc.cli.extras import MAX_EPISODES, MAX_JOBS, MAX_SAMPLES, MAX_SEED, MAX_STEPS, require
from ddlc.cli.output import FORMAT, JSON, Format, pick, print_json, print_table, write_csv
from ddlc.errors import DdlcError

AGENT_HELP = "Agent(s), comma-separated (the names: `ddlc sim agents`)."


def _split(text: str) -> list[str]:
    """Comma-separated names, each once, in the order given."""
    return list(dict.fromkeys(a.strip() for a in text.split(",") if a.strip()))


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
        None, "--variations", "-n", min=1, max=MAX_EPISODES,
        help="Variations per task (default: the scenario's).",
    ),
    interp: str = typer.Option(
        "footprint-full-path", "--interp", help="Interpretation the planner enforces (name or TOML)."
    ),
    cushion: float | None = typer.Option(None, "--cushion", min=0.0, help="Cushion delta (m)."),
    margin: float | None = typer.Option(
        None, "--margin", min=0.0,
        help="Pruning agents: also prune strokes whose predicted rest pose lies within this (m, "
             "Euclidean) of a rejected one (docs/whatif.md).",
    ),
    model: str = typer.Option("analytic", "--model", help="World model (the names: `ddlc sim models`)."),
    samples: int | None = typer.Option(
        None, "--samples", min=1, max=MAX_SAMPLES,
        help="RRT samples per step (default 512; 128 with physics).",
    ),
    strokes: int | None = typer.Option(
        None, "--strokes", min=1, max=MAX_SAMPLES,
        help="Candidate strokes per extension (default 64; 16 physics).",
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
        None, "--wm",
        help="--model wm/wm-state: checkpoint file or shipped name (sup, ae, paper-error, franka; "
             "default sup).",
    ),
    max_steps: int | None = typer.Option(
        None, "--max-steps", min=1, max=MAX_STEPS, help="Decisions per episode (default: the scenario's)."
    ),
    lam: float | None = typer.Option(
        None, "--lambda", min=0.0, help="Deviant: price of one violation in metres (0.067)."
    ),
    engine: str = typer.Option("native", "--engine", help="Reasoning engine (the names: `ddlc engines`)."),
    seed: int = typer.Option(0, "--seed", min=0, max=MAX_SEED, help="Offset added to the task file's seed."),
    jobs: int = typer.Option(1, "--jobs", "-j", min=1, max=MAX_JOBS, help="Parallel worker processes."),
    out: Path = typer.Option(Path("runs"), "--out", "-o", help="Output folder for *.jsonl."),
) -> None:
    """Run agents on the pusher tasks; resumable (episodes already in DIR are skipped)."""
    require("sim", "ddlc sim run", ("mujoco",))
    from ddlc.cli.paths import out_dir
    from ddlc.harness.plan.agents import AGENTS
    from ddlc.harness.plan.experiment import RunConfig, make_specs, parse_tasks
    from ddlc.harness.scenario import EXPERIMENT_ALIASES
    from ddlc.lower.world_file import load_world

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
        RunConfig(agent=a, interp=interp, cushion=cushion, margin=margin, model=model,
                  samples=samples, strokes=strokes, noise=noise, noise_model=noise_model, wm=wm,
                  perception_noise=perception_noise,
                  max_steps=max_steps, engine=engine, seed=seed, lam=lam, world=world, lawset=lawset,
                  embodiment=embodiment, **kw)
        for a in agents
    ]
    cfgs[0].check()
    from ddlc.harness.plan.models import MODELS

    if getattr(MODELS.get(cfgs[0].model_used), "needs_frames", False):
        require("sim", f"ddlc sim run --model {model}", ("torch",))
    if wm is not None:
        require("sim", "ddlc sim run --wm", ("torch",))
        from ddlc.files import input_file
        from ddlc.harness.wm.checkpoint import resolve_checkpoint

        input_file(resolve_checkpoint(wm), "world-model checkpoint (--wm)")
    sc = cfgs[0].spec()
    w = load_world(sc.world)
    from ddlc.cli.compile_cmd import world_warnings
    from ddlc.cli.output import warn
    from ddlc.lang.lawset import load_lawset

    for msg in world_warnings(load_lawset(sc.lawset), w):
        warn(msg)
    pairs = parse_tasks(tasks, w, sc)
    n_var = variations or sc.tasks.variations
    if len(pairs) * n_var * len(cfgs) > MAX_EPISODES:
        raise DdlcError(f"{len(cfgs)} agent(s) x {len(pairs)} task(s) x {n_var} variation(s) is more than "
                        f"{MAX_EPISODES:,} episodes, the limit of one run; split it (or use `ddlc sweep`)")
    specs = make_specs(pairs, n_var)
    out = out_dir(out, "--out")
    jobs_list = [(c, s) for c in cfgs for s in specs]
    res = run_with_progress(jobs_list, out, jobs)
    if res.failed:
        raise DdlcError(f"{len(res.failed)} episode(s) failed; rerun to retry them")


def run_with_progress(jobs_list: list, out: Path, jobs: int, console: Any = None) -> Any:
    """Run (config, spec) pairs as a sweep (``ddlc.experiments.sweep.run_pairs``: one unit per log,
    batches of one; ``jobs`` spawned workers, or this process for one) with a rich progress bar;
    prints a one-line summary.  Ctrl-C (or SIGTERM) stops it at once and exits 130, the logs intact."""
    import os
    import sys

    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from ddlc.experiments.sweep import run_pairs

    console = console or Console(stderr=True)
    written = [0]
    with Progress(
        "[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
        TimeElapsedColumn(), "eta", TimeRemainingColumn(), console=console, transient=False,
    ) as bar:
        task = bar.add_task("episodes", total=None)

        def progress(ok: int, bad: int) -> None:
            written[0] += ok
            bar.advance(task, ok + bad)

        def failed(eid: str, err: str) -> None:
            bar.console.print(f"[red]failed[/red] {eid}: {err}", highlight=False)

        try:
            res = run_pairs(jobs_list, out, jobs, on_progress=progress, on_failed=failed,
                            on_start=lambda todo, skipped: bar.update(task, total=todo + skipped,
                                                                       completed=skipped))
        except KeyboardInterrupt:
            bar.stop()
            console.print(
                f"interrupted: {written[0]} episodes written this run, the logs in"
                f" {out} are intact; rerun the same command to resume", highlight=False,
                soft_wrap=True)
            if jobs > 1:  # as `ddlc sweep`: the pool is terminated; skip joining its thread
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(130)
            raise typer.Exit(130) from None
        bar.update(task, completed=res.written + res.skipped + len(res.failed))
    files = ", ".join(str(f) for f in res.files)
    console.print(
        f"{res.written} episodes written, {res.skipped} already logged (skipped), "
        f"{len(res.failed)} failed in {res.seconds:.1f} s -> {files}",
        highlight=False,
    )
    return res


def _registry_table(reg: Any, fmt: Format | None, as_json: bool) -> None:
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
    from ddlc.harness.plan.models import MODELS

    _registry_table(MODELS, fmt, as_json)


@sim_app.command("scenarios")
def scenarios_(fmt: Format | None = FORMAT, as_json: bool = JSON) -> None:
    """List the scenarios known by name (shipped and entry points ``ddlc.scenarios``)."""
    from ddlc.harness.scenario import SCENARIOS

    _registry_table(SCENARIOS, fmt, as_json)


@sim_app.command("agents")
def agents_(fmt: Format | None = FORMAT, as_json: bool = JSON) -> None:
    """List the agent types."""
    from ddlc.harness.plan.agents import AGENTS

    _registry_table(AGENTS, fmt, as_json)


@app.command("engines")
def engines_(fmt: Format | None = FORMAT, as_json: bool = JSON) -> None:
    """List the reasoning engines."""
    from ddlc.reason import ENGINES

    _registry_table(ENGINES, fmt, as_json)
