"""The typer applications every command module registers on (``app`` and ``sim_app``)."""

from __future__ import annotations

import re
from typing import Any

import typer

# Help texts are Markdown: ``code`` shows as code (no literal backticks) and a paragraph is
# re-flowed to the terminal's width (no line breaks in mid-sentence from the docstring).
MARKUP = "markdown"

app = typer.Typer(
    name="ddlc",
    help="Rules-as-code for robots: check, reason over, compile and rescore DDL lawsets.",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=MARKUP,
)
sim_app = typer.Typer(help="The MuJoCo pusher world: collect data, run agents.", no_args_is_help=True,
                      rich_markup_mode=MARKUP)

_PLAIN = {"str": "TEXT", "int": "INTEGER", "float": "FLOAT", "Path": "PATH", "path": "PATH",
          "file": "FILE", "directory": "DIR"}
try:  # typer >= 0.25 shows annotation types (<bool>, <list[str]>); older typer shows click's
    from typer.core import _TyperParameter

    _typer_display_type = _TyperParameter.display_type
except (ImportError, AttributeError):  # pragma: no cover
    _TyperParameter = None


def _display_type(self: Any, ctx: Any) -> str | None:
    """Option types as click shows them (``INTEGER``, ``PATH``, ``[table|json|csv]``), none for
    flags: typer's ``<bool>`` and ``<list[str]>`` are Python annotations, not what to type."""
    if getattr(self, "is_flag", False) or getattr(self, "is_bool_flag", False):
        return None
    label = _typer_display_type(self, ctx) or ""
    inner = label[1:-1] if label.startswith("<") and label.endswith(">") else label
    inner = re.sub(r"^list\[(.*)\]$", r"\1", inner)
    inner = re.sub(r" range$", "", inner)
    if inner == "bool":
        return None
    if "|" in inner:
        return f"[{inner}]"
    return _PLAIN.get(inner, inner.upper())


if _TyperParameter is not None:
    _TyperParameter.display_type = _display_type  # type: ignore[method-assign,assignment]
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
