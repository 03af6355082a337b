"""A command's parameters, written once.

A :class:`Param` names one argument or option of a command: its Python name, type, default,
flags and help.  typer's command is built from a table of them (:func:`signature`, the
signature typer reads), and :func:`parse` reads the same table to run a command without
importing typer at all (``ddlc reason``: typer's import is a third of its start-up).

:func:`parse` takes only the plain command lines it can read exactly as click does: long
options (``--fact X``, ``--fact=X``), the short ``-f X``, flags, the positional arguments and
``--``.  Anything else (``--help``, an unknown option, a missing or doubtful value, a value
outside an Enum's choices, a missing argument) is ``None``: the caller hands the command line
to typer, which runs it or says what is wrong.  tests/test_cli_quick.py checks every command
line :func:`parse` takes against what typer parses from it.
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from types import UnionType
from typing import TYPE_CHECKING, Any, NamedTuple, Union, get_args, get_origin

if TYPE_CHECKING:  # imported where typer's signature is built: a plain command line never needs it
    import inspect

#: a required argument's default
REQUIRED: Any = ...


class Param(NamedTuple):
    """One argument (``flags == ()``) or option of a command.

    ``annotation`` is one of the plain forms :func:`parse` reads: ``str``, ``bool`` (a flag),
    ``Path``, an ``Enum``, ``X | None``, or ``list[X]`` (a repeatable option)."""

    name: str
    annotation: Any
    default: Any = REQUIRED
    flags: tuple[str, ...] = ()
    help: str = ""

    def typer_info(self) -> Any:
        """typer's ``Argument``/``Option`` for this parameter (imports typer)."""
        import typer

        if not self.flags:
            return typer.Argument(self.default, help=self.help)
        return typer.Option(self.default, *self.flags, help=self.help)


def signature(params: tuple[Param, ...]) -> inspect.Signature:
    """The signature typer reads for a command of ``params`` (set it as ``__signature__``)."""
    import inspect

    return inspect.Signature([
        inspect.Parameter(p.name, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=p.typer_info(),
                          annotation=p.annotation) for p in params])


def _leaf(annotation: Any) -> tuple[Any, bool]:
    """The type of one value and whether the option repeats."""
    if get_origin(annotation) is list:
        return get_args(annotation)[0], True
    if get_origin(annotation) in (Union, UnionType):
        (inner,) = [a for a in get_args(annotation) if a is not type(None)]
        return inner, False
    return annotation, False


def _value(kind: Any, text: str) -> Any:
    """``text`` as a value of ``kind``, or ``None`` where typer must judge it."""
    if kind is str:
        return text
    if kind is Path or (isinstance(kind, type) and issubclass(kind, Path)):
        return kind(text) if text else None  # typer's path check on an empty path: its call
    if isinstance(kind, type) and issubclass(kind, Enum):
        for member in kind:
            if member.value == text:
                return member
        return None
    return None


def parse(argv: list[str], params: tuple[Param, ...]) -> dict[str, Any] | None:
    """The values of ``params`` on the command line ``argv`` (the words after the command's),
    or ``None`` where typer must read it (see the module's docstring)."""
    options: dict[str, Param] = {f: p for p in params for f in p.flags}
    positional = [p for p in params if not p.flags]
    values: dict[str, Any] = {}
    for p in params:
        kind, many = _leaf(p.annotation)
        values[p.name] = list(p.default) if many else p.default
    taken: list[str] = []
    i, n, rest = 0, len(argv), False
    while i < n:
        word = argv[i]
        i += 1
        if rest or word == "-" or not word.startswith("-"):
            taken.append(word)
            continue
        if word == "--":
            rest = True
            continue
        name, eq, attached = word.partition("=")
        if not name.startswith("--") and eq:  # ``-f=x``: click reads the value ``=x``
            return None
        p = options.get(name)
        if p is None:
            return None
        kind, many = _leaf(p.annotation)
        if kind is bool:
            if eq or p.default is not False:
                return None
            values[p.name] = True
            continue
        if eq:
            text = attached
        else:
            if i >= n or (argv[i].startswith("-") and argv[i] != "-"):  # looks like an option
                return None
            text = argv[i]
            i += 1
        value = _value(kind, text)
        if value is None:
            return None
        if many:
            values[p.name].append(value)
        else:
            values[p.name] = value
    if len(taken) != len(positional):
        return None
    for p, word in zip(positional, taken, strict=True):
        value = _value(_leaf(p.annotation)[0], word)
        if value is None:
            return None
        values[p.name] = value
    return values


__all__ = ["REQUIRED", "Param", "parse", "signature"]
