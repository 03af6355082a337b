"""``ddlc calibrate-noise``: the analytic model's noise fitted to the error of executed actions."""

from __future__ import annotations

import typer

from ddlc.cli.apps import app
from ddlc.cli.output import JSON, print_json, print_table


@app.command("calibrate-noise")
def calibrate_noise(
    target: str = typer.Option(
        "paper", "--target",
        help="Executed-error quantiles to match, NAME=METRES comma-separated (mean, median, p90, "
             "p99); 'paper' = Fig. 4b: mean=0.031,median=0.019,p99=0.19.",
    ),
    noise_models: str = typer.Option(
        "gauss,t,mixture", "--noise-models", help="Noise shapes to fit (each gets its own sd)."
    ),
    agent: str = typer.Option(
        "social,realistic,deviant", "--agent", "-a", help="Agents whose executed actions count."
    ),
    scenario: str = typer.Option("paper-baseline", "--scenario", "-s", help="Scenario name or file."),
    tasks: str = typer.Option("all", "--tasks", "-t", help="Tasks (0-8,3-5; all = the scenario's)."),
    variations: int = typer.Option(2, "--variations", "-n", min=1, help="Variations per task and trial."),
    iterations: int = typer.Option(5, "--iterations", min=1, help="Trials (episode batches) per shape."),
    interp: str = typer.Option("footprint-full-path", "--interp", help="Interpretation the planner obeys."),
    seed: int = typer.Option(0, "--seed", help="Offset added to the task file's seed."),
    max_steps: int | None = typer.Option(None, "--max-steps", min=1, help="Decisions per episode."),
    as_json: bool = JSON,
) -> None:
    """Fit the analytic noise so the executed error (predicted vs true rest pose of every executed
    action) has the target's quantiles; one sd per noise shape, best shape first.

    Each trial runs the same episodes; sd is rescaled by the mean log ratio target/achieved.
    """
    from ddlc.errors import DdlcError
    from ddlc.experiments.noise import QUANTILES, FitSettings, Trial, fit_noise, parse_target

    goal = parse_target(target)
    agents = tuple(a.strip() for a in agent.split(",") if a.strip())
    models = [m.strip() for m in noise_models.split(",") if m.strip()]
    if not agents or not models:
        raise DdlcError("give at least one agent (--agent) and one noise model (--noise-models)")
    settings = FitSettings(agents=agents, scenario=scenario, tasks=tasks, variations=variations, seed=seed,
                           interp=interp, max_steps=max_steps)

    def progress(model: str, t: Trial) -> None:
        if not as_json:
            got = ", ".join(f"{k} {t.achieved[k]:.3f}" for k in QUANTILES)
            typer.echo(f"  {model}: noise {t.sigma:.4g} -> {got}  (loss {t.loss:.3f})", err=True)

    fits = fit_noise(goal, models, settings, iterations, on_trial=progress)
    if as_json:
        print_json({"target": goal, "settings": settings.__dict__, "fits": [f.to_json() for f in fits]},
                   "ddlc.noise-fit/1")
        return
    header = ["noise model", "noise sd (m)", "actions", *QUANTILES, "loss"]
    rows = [["target", "", "", *(f"{goal[k]:.3f}" if k in goal else "" for k in QUANTILES), ""]]
    for f in fits:
        b = f.best
        rows.append([f.noise_model, f"{b.sigma:.4g}", str(int(b.achieved["n"])),
                     *(f"{b.achieved[k]:.3f}" for k in QUANTILES), f"{b.loss:.3f}"])
    print_table((header, rows), title="Executed error (m) of the fitted analytic noise, best first")
    best = fits[0].best
    typer.echo(f"use: ddlc sim run --noise-model {fits[0].noise_model} --noise {best.sigma:.4g}")
