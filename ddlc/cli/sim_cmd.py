"""``ddlc sim collect``: random- and aimed-stroke datasets from the pusher world."""

from __future__ import annotations

from pathlib import Path

import typer

from ddlc.cli.apps import sim_app
from ddlc.cli.extras import MAX_EPISODES, MAX_JOBS, MAX_SEED, MAX_STEPS

AIMED_HELP = "Share of strokes aimed through the cube centre (the rest start near it at random)."
WORLD_HELP = "World file or shipped world name (default: the paper's)."


@sim_app.command("collect")
def collect_cmd(
    episodes: int = typer.Option(
        ..., "--episodes", "-n", min=1, max=MAX_EPISODES, help="Number of episodes."
    ),
    out: Path = typer.Option(..., "--out", "-o", help="Dataset folder (created; resumed if it exists)."),
    steps: int = typer.Option(12, "--steps", "-T", min=1, max=MAX_STEPS, help="Strokes per episode."),
    workers: int = typer.Option(1, "--workers", "-j", min=1, max=MAX_JOBS, help="Worker processes."),
    image_size: int = typer.Option(64, "--image-size", help="Frame side in px (32..224)."),
    seed: int = typer.Option(
        0, "--seed", min=0, max=MAX_SEED, help="Dataset seed: episode i depends only on (seed, i)."
    ),
    aimed: float = typer.Option(0.5, "--aimed", min=0.0, max=1.0, help=AIMED_HELP),
    world: str = typer.Option(None, "--world", help=WORLD_HELP),
    embodiment: str = typer.Option("paddle", "--embodiment", help="What pushes the cube: paddle or franka."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Collect strokes (images, paddle pose, actions, cube poses, sign colours) as one .npz per
    episode plus manifest.json.  Interrupted runs resume: finished episodes are not redone."""
    from ddlc.cli.extras import require
    from ddlc.cli.paths import out_dir

    require("sim", "ddlc sim collect", ("mujoco",))
    from ddlc.harness.sim.collect import CollectConfig, collect

    out_dir(out)
    cfg = CollectConfig(steps=steps, image_size=image_size, seed=seed, p_aimed=aimed, world=world,
                        embodiment=embodiment)
    rep = collect(out, episodes, cfg, workers=workers, progress=not quiet)
    from rich.console import Console

    console = Console(highlight=False, soft_wrap=True)
    if rep.broken:
        console.print(
            f"{out}: {len(rep.broken)} broken episode file(s) found and collected again: "
            + ", ".join(rep.broken[:5])
            + (" ..." if len(rep.broken) > 5 else "")
        )
    console.print(
        f"{out}: {rep.written} episode(s) written, {rep.skipped} already there; "
        f"{rep.strokes} strokes in {rep.seconds:.1f} s ({rep.strokes_per_s:.0f} strokes/s)"
    )
