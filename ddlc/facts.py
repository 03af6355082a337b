"""Facts for one decision from the command line or a file (the input of ``reason``, ``explain``,
``compile``): one ground literal per line (``>>`` optional, ``#``/``%`` comments, trailing ``.``)
or a JSON list of literal strings.  Every bad entry is a :class:`DdlcError` with ``file:line``."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterable
from pathlib import Path

from ddlc.errors import DdlcError
from ddlc.syntax import parse_ground_literal, split_comment
from ddlc.theory import GLit

_EXPECTED = "expected a ground literal such as 'sign(red)' or '~raining'"


def _literal(text: str, where: str) -> GLit:
    try:
        return parse_ground_literal(text)
    except DdlcError as e:
        raise DdlcError(f"{_EXPECTED}, got {text!r} ({e.message})", where=where) from None


def read_facts_file(path: Path) -> list[GLit]:
    """The facts in ``path``, in order."""
    try:
        text = sys.stdin.read() if str(path) == "-" else path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise DdlcError("not UTF-8 text", where=str(path)) from None
    except OSError as e:
        raise DdlcError(f"cannot read facts file: {e.strerror or e}", where=str(path)) from None
    if text.lstrip().startswith("["):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise DdlcError(f"invalid JSON: {e.msg}", where=f"{path}:{e.lineno}") from None
        if not isinstance(data, list) or not all(isinstance(x, str) for x in data):
            raise DdlcError("expected a JSON list of fact strings", where=str(path))
        return [_literal(x, f"{path}: item {i + 1}") for i, x in enumerate(data)]
    out: list[GLit] = []
    for n, raw in enumerate(text.splitlines(), start=1):
        line = split_comment(raw)[0].strip()
        if line.startswith(">>"):
            line = line[2:].strip()
        if line.endswith("."):
            line = line[:-1].rstrip()
        if line:
            out.append(_literal(line, f"{path}:{n}"))
    return out


def gather_facts(texts: Iterable[str], facts_file: Path | None = None, flag: str = "--fact") -> list[GLit]:
    """``--fact`` arguments, then the facts of ``--facts FILE`` if given."""
    out: list[GLit] = []
    for t in texts:
        try:
            out.append(parse_ground_literal(t))
        except DdlcError as e:
            raise DdlcError(f"{flag} {t!r}: {e.message}") from None
    if facts_file is not None:
        out.extend(read_facts_file(facts_file))
    return out
