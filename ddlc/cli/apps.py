"""The typer applications every command module registers on (``app`` and ``sim_app``)."""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from types import UnionType
from typing import Any, Union, get_args, get_origin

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

# typer >= 0.26 coerces every option through a pydantic TypeAdapter, and importing pydantic
# costs more than the rest of a command's start-up.  The plain annotations the commands use
# (str, int, float, Path, an Enum; optional, or a list of one) are coerced here with typer's
# own choice and path checks; anything else (ranges, parsers, files, tuples) goes to typer.
try:
    from typer._coercion import RuntimeParam as _RuntimeParam
    from typer._param_types import coerce_cli_choice, coerce_cli_path, routes_to_path

    _typer_runtime_param = _TyperParameter.get_runtime_param  # type: ignore[union-attr]
except (ImportError, AttributeError):  # pragma: no cover - older typer: no pydantic anyway
    _RuntimeParam = None

Leaf = Callable[[Any, Any, Any], Any]
_TRUE = {"1", "true", "t", "yes", "y", "on"}
_FALSE = {"", "0", "false", "f", "no", "n", "off"}
#: Number words every coercion reads alike (typer's and this module's): plain decimal literals.
_LITERAL = {int: re.compile(r"-?(0|[1-9][0-9]*)"),
            float: re.compile(r"-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][-+]?[0-9]+)?")}


def _bounded(annotation: type, info: Any, typer_coerce: Callable[[], Leaf]) -> Leaf:
    """A number with ``min``/``max``: a plain literal in range is read here; anything else
    (out of range, another spelling) goes to typer's own coercion, for its value or its error."""
    lo, hi, literal = info.min, info.max, _LITERAL[annotation]

    def number(v: Any, param: Any, ctx: Any) -> Any:
        x = v if type(v) is annotation else (
            annotation(v) if isinstance(v, str) and literal.fullmatch(v) else None)
        if x is not None and x == x and (lo is None or x >= lo) and (hi is None or x <= hi):
            return x
        return typer_coerce()(v, param, ctx)
    return number


def _leaf(annotation: Any, info: Any, typer_coerce: Callable[[], Leaf] | None) -> Leaf | None:
    """The coercion of one plain value (``value, param, ctx -> value``), or None;
    ``typer_coerce()``: typer's own coercion of it (None: an item of a list)."""
    from typer import BadParameter

    if getattr(info, "parser", None) is not None or getattr(info, "click_type", None) is not None:
        return None
    if isinstance(annotation, type) and issubclass(annotation, Enum):
        choices, case = tuple(annotation), info.case_sensitive

        def choice(v: Any, param: Any, ctx: Any) -> Any:
            try:
                return coerce_cli_choice(v, choices=choices, case_sensitive=case, ctx=ctx)
            except ValueError as e:
                raise BadParameter(str(e), ctx=ctx, param=param) from None
        return choice
    if annotation is bool:
        def flag(v: Any, param: Any, ctx: Any) -> Any:
            if isinstance(v, bool):
                return v
            word = str(v).strip().lower()
            if word in _TRUE or word in _FALSE:
                return word in _TRUE
            raise BadParameter(f"{v!r} is not a valid boolean.", ctx=ctx, param=param)
        return flag
    if annotation is str:
        return lambda v, param, ctx: os.fsdecode(v) if isinstance(v, bytes) else str(v)
    if annotation in (int, float) and info.min is None and info.max is None:
        kind = "integer" if annotation is int else "float"

        def number(v: Any, param: Any, ctx: Any) -> Any:
            if isinstance(v, annotation) and not isinstance(v, bool):
                return v
            try:
                return annotation(v)
            except (TypeError, ValueError):
                raise BadParameter(f"{v!r} is not a valid {kind}.", ctx=ctx, param=param) from None
        return number
    if annotation in (int, float) and typer_coerce is not None and not getattr(info, "clamp", False):
        return _bounded(annotation, info, typer_coerce)
    if isinstance(annotation, type) and issubclass(annotation, Path) and routes_to_path(annotation, info):
        ptype = info.path_type or annotation
        if not (isinstance(ptype, type) and issubclass(ptype, Path)):
            return None

        def path(v: Any, param: Any, ctx: Any) -> Any:
            if not isinstance(v, ptype):
                v = ptype(os.fsdecode(v) if isinstance(v, bytes) else v)
            return coerce_cli_path(v, info, path_type=ptype, param=param, ctx=ctx)
        return path
    return None


def _plain_param(desc: Any, typer_coerce: Callable[[], Leaf]) -> Any:
    """A runtime parameter without pydantic for a plain annotation, or None; ``typer_coerce()``:
    typer's coercion of one value (built, with pydantic, only when asked for)."""
    if desc.file_annotation is not None:
        return None
    ann, va = desc.annotation, desc.validation_annotation
    parts = [a for a in get_args(va) if a is not type(None)] if get_origin(va) in (Union, UnionType) else [va]
    if parts != [ann]:
        return None
    many = get_origin(ann) is list
    if many:
        args = get_args(ann)
        if len(args) != 1:
            return None
        leaf = _leaf(args[0], desc.parameter_info, None)
    else:
        leaf = None if get_origin(ann) is not None else _leaf(ann, desc.parameter_info, typer_coerce)
    return None if leaf is None else _Plain(desc.parameter_info, desc.annotation, leaf, many)


if _RuntimeParam is not None:
    @dataclass(frozen=True)
    class _Plain(_RuntimeParam):  # type: ignore[misc,valid-type]
        """Coerces a plain value (or each of a list) with :func:`_leaf`'s function."""

        leaf: Leaf
        many: bool

        def _coerce_value(self, value: Any, param: Any, ctx: Any) -> Any:
            if self.many:
                items = value if isinstance(value, list | tuple) else [value]
                return [self.leaf(v, param, ctx) for v in items]
            return self.leaf(value, param, ctx)

    def _runtime_param(self: Any) -> Any:
        if self._runtime_param is None:
            self._runtime_param = _plain_param(self.type_descriptor, lambda: _typer_leaf(self))
        return self._runtime_param or _typer_runtime_param(self)

    def _typer_leaf(self: Any) -> Leaf:
        """Typer's own coercion of a value of ``self`` (not a list)."""
        from typer._coercion import build_runtime_param

        return build_runtime_param(self.type_descriptor)._coerce_value

    _TyperParameter.get_runtime_param = _runtime_param  # type: ignore[union-attr,method-assign]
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
