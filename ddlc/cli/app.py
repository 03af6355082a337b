"""The typer applications every command module registers on (``app`` and ``sim_app``)."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="ddlc",
    help="Rules-as-code for robots: check, reason over, compile and rescore DDL lawsets.",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
)
sim_app = typer.Typer(help="The MuJoCo pusher world: collect data, run agents.", no_args_is_help=True)
app.add_typer(sim_app, name="sim")


def _version(value: bool) -> None:
    if value:
        from ddlc import __version__

        typer.echo(f"ddlc {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Rules-as-code for robots: check, reason over, compile and rescore DDL lawsets."""
