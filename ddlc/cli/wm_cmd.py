"""``ddlc wm train`` and ``ddlc wm eval``: the learned world model and its probes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer

from ddlc.cli.apps import app
from ddlc.cli.extras import MAX_SEED, MAX_TRAIN_STEPS, require
from ddlc.cli.output import FORMAT, JSON, Format, pick, print_json, write_csv
from ddlc.cli.paths import out_file

KEYS = ("mean", "median", "iqr", "p90", "p99")

wm_app = typer.Typer(help="The learned world model: train it on simulator data, evaluate it.",
                     no_args_is_help=True, rich_markup_mode="markdown")
app.add_typer(wm_app, name="wm")


def _mm(v: float) -> str:
    return "-" if v != v else f"{v * 1000:.1f}"


@wm_app.command("train")
def train_cmd(
    data: Path = typer.Option(..., "--data", "-d", help="Dataset folder (`ddlc sim collect`)."),
    out: Path = typer.Option(..., "--out", "-o", help="Checkpoint file to write (ddlc.wm/1)."),
    objective: str = typer.Option("sup", "--objective", help="Encoder objective: ae (label-free) or sup."),
    seed: int = typer.Option(0, "--seed", min=0, max=MAX_SEED, help="Initialisation and batch seed."),
    steps: int = typer.Option(
        0, "--steps", min=0, max=MAX_TRAIN_STEPS, help="Encoder steps (0: the objective's default)."
    ),
    probe_steps: int = typer.Option(
        1500, "--probe-steps", min=1, max=MAX_TRAIN_STEPS, help="Probe steps (frozen latents)."
    ),
    transition_steps: int = typer.Option(
        2000, "--transition-steps", min=1, max=MAX_TRAIN_STEPS, help="Transition steps."
    ),
    state_steps: int = typer.Option(
        1500, "--state-steps", min=1, max=MAX_TRAIN_STEPS, help="wm-state MLP steps."
    ),
    rollout: int = typer.Option(3, "--rollout", min=1, max=64, help="Steps of the multi-step rollout loss."),
    threads: int = typer.Option(1, "--threads", min=1, max=256, help="torch threads (1: fastest when busy)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Train the encoder, the probes and the latent transition; write a ddlc.wm/1 checkpoint.

    Interrupted runs resume from OUT.partial; a checkpoint already trained with the same
    arguments, data and scene is kept.
    """
    require("sim", "ddlc wm train", ("torch",))
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from ddlc.harness.wm.train import STAGES, TrainArgs, train

    out_file(out)
    args = TrainArgs(objective=objective, seed=seed, steps=steps, probe_steps=probe_steps,
                     transition_steps=transition_steps, state_steps=state_steps, rollout=rollout)
    console = Console(highlight=False, soft_wrap=True)
    cols = (TextColumn("{task.description:<10}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
            TextColumn("loss {task.fields[loss]}"), TimeElapsedColumn(), TextColumn("ETA"),
            TimeRemainingColumn())
    with Progress(*cols, console=console, disable=quiet, transient=False) as bar:
        tasks: dict[str, Any] = {}

        def progress(stage: str, step: int, total: int, loss: float) -> None:
            if stage not in tasks:
                tasks[stage] = bar.add_task(stage, total=total, completed=step - 1, loss="-")
            bar.update(tasks[stage], completed=step, loss=f"{loss:.4g}")

        for s in STAGES:  # the args are checked before any bar shows
            args.total(s)
        header = train(data, out, args, progress=progress, threads=threads)
    if not header:
        return
    m = header["metrics"]
    console.print(
        f"{out}: {args.objective}, held-out 1-step error mean {_mm(m['step1']['mean'])} mm, "
        f"median {_mm(m['step1']['median'])} mm (no motion {_mm(m['step1_no_motion']['mean'])} mm); "
        f"cell {m['cell_accuracy']:.3f}, sign {m['sign_accuracy']:.3f}; "
        f"trained in {header['timings_s'].get('total_this_run', 0):.0f} s (this run)"
    )


@wm_app.command("eval")
def eval_cmd(
    checkpoint: str = typer.Argument(
        ..., help="Checkpoint file, or a shipped one: sup, ae, paper-error, franka."),
    data: Path = typer.Option(..., "--data", "-d", help="Dataset folder (`ddlc sim collect`)."),
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
    threads: int = typer.Option(1, "--threads", min=1, max=256, help="torch threads."),
) -> None:
    """Probe errors of the encoded frame and of 1- and 3-step predictions, beside no motion.

    Also the wm-state ablation, cell and sign accuracy.  On the training data only the held-out
    episodes count.
    """
    shown = pick(fmt, as_json)
    require("sim", "ddlc wm eval", ("torch",))
    import torch
    from rich.console import Console
    from rich.table import Table

    from ddlc.harness.wm.checkpoint import load_checkpoint, resolve_checkpoint
    from ddlc.harness.wm.data import load_data
    from ddlc.harness.wm.evaluate import PAPER, evaluate, rows
    from ddlc.harness.wm.train import held_out_arrays

    torch.set_num_threads(threads)
    wd = load_data(data)
    path = resolve_checkpoint(checkpoint)
    header, nets = load_checkpoint(path, wd.world, embodiment=wd.embodiment)
    arrays = held_out_arrays(wd, header)
    m = evaluate(nets, arrays, wd.manifest)
    m["checkpoint"] = str(path)
    m["objective"] = header.get("args", {}).get("objective")
    m["data"] = str(data)
    m["held_out_only"] = len(arrays) != len(wd.arrays)
    console = Console(highlight=False, soft_wrap=True)
    if shown is Format.json:
        print_json(json.loads(json.dumps(m, sort_keys=True, default=float)), "ddlc.wm-eval/1")
        return
    if shown is Format.csv:
        write_csv([("errors", (["error", "n", *KEYS], [[label, str(q["n"]), *(str(q[k]) for k in KEYS)]
                                                         for label, q in rows(m)]))])
        return
    t = Table(title=f"{path.name} ({m['objective']}) on {m['episodes']} episodes of {data}"
              + (" (held out)" if m["held_out_only"] else ""))
    for c in ("error (mm)", "n", "mean", "median", "IQR", "p90", "p99"):
        t.add_column(c, justify="left" if c.startswith("error") else "right")
    for label, q in rows(m):
        t.add_row(label, str(q["n"]), *(_mm(q[k]) for k in KEYS))
    t.add_row("paper, per executed action", "", *(_mm(PAPER[k]) for k in KEYS))
    console.print(t)
    console.print(f"cell accuracy: encoded {m['cell_accuracy']:.3f}, 1-step {m['step1_cell_accuracy']:.3f}; "
                  f"sign accuracy {m['sign_accuracy']:.3f}")
