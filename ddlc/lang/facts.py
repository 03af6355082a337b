"""Facts for one decision from the command line or a file (the input of ``reason``, ``explain``,
``compile``): one ground literal per line (``>>`` optional, ``#``/``%`` comments, trailing ``.``)
or a JSON list of literal strings.  Every bad entry is a :class:`DdlcError` with ``file:line``.

:func:`literal` is the one text -> :class:`GLit` step for facts everywhere, cached by text: a
literal already in canonical form (``in_cell(4)``, ``~raining``; what the planner sends every
step) is read without the Lark grammar; anything else is parsed by it once.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable
from pathlib import Path

from ddlc.errors import DdlcError
from ddlc.lang.theory import GLit

_EXPECTED = "expected a ground literal such as 'sign(red)' or '~raining'"


#: A ground literal already in the parser's canonical form: ``~``?, a lower-case predicate, and
#: optional arguments that are lower-case constants or non-negative integers without leading
#: zeros, no spaces.  Such a text is its own canonical atom text.
#: (The pattern is compiled on the first literal read: ``ddlc reason`` without facts reads none.)
_CANONICAL = (r"(~?)([a-z][A-Za-z0-9_]*(?:\((?:[a-z][A-Za-z0-9_]*|0|[1-9][0-9]{0,8})"
              r"(?:,(?:[a-z][A-Za-z0-9_]*|0|[1-9][0-9]{0,8}))*\))?)")
#: Words of the lawset grammar that the canonical shortcut leaves to the parser.
_KEYWORDS = frozenset({"conflict", "domain", "pred", "input", "include"})


@functools.lru_cache(maxsize=1 << 16)
def literal(text: str) -> GLit:
    """The ground literal of ``text`` (``sign(red)``, ``~in_cell(4)``), cached by text; a bad
    one is a :class:`DdlcError` (from the parser) saying what was expected."""
    m = re.fullmatch(_CANONICAL, text)
    if m is not None and not _KEYWORDS.intersection(re.findall(r"[a-z][A-Za-z0-9_]*", m.group(2))):
        return GLit(m.group(2), bool(m.group(1)))
    return parse_ground_literal(text)


def parse_ground_literal(text: str) -> GLit:
    """The grammar's reading of a ground literal (``ddlc.lang.syntax``: Lark, imported here on
    first use, so that importing the facts or the reasoner does not load it)."""
    from ddlc.lang.syntax import parse_ground_literal as parse

    return parse(text)


def _literal(text: str, where: str) -> GLit:
    try:
        return literal(text)
    except DdlcError as e:
        shown = text if len(text) <= 80 else text[:60] + "…"
        raise DdlcError(f"{_EXPECTED}, got {shown!r} ({e.message})", where=where) from None


#: Facts files larger than this are refused.
MAX_FACTS_BYTES = 16 * 1024 * 1024
#: JSON facts files nest at most this deep (a facts file is a flat list of strings).
MAX_JSON_DEPTH = 32


def _json_depth_error(text: str) -> tuple[int, int] | None:
    """(line, depth) where brackets outside strings first nest deeper than MAX_JSON_DEPTH."""
    depth = 0
    line = 1
    in_str = esc = False
    for ch in text:
        if ch == "\n":
            line += 1
        if in_str:
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "[{":
            depth += 1
            if depth > MAX_JSON_DEPTH:
                return line, depth
        elif ch in "]}":
            depth -= 1
    return None


def read_facts_file(path: Path) -> list[GLit]:
    """The facts in ``path`` (a regular file, or stdin for ``-``), in order."""
    from ddlc.lang.lawset import read_bytes_checked, shown_path
    from ddlc.lang.syntax import split_comment

    data = read_bytes_checked(path, MAX_FACTS_BYTES, "facts file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise DdlcError("not UTF-8 text", where=f"{shown_path(path)}:{line}") from None
    if text.lstrip().startswith("["):
        deep = _json_depth_error(text)
        if deep is not None:
            raise DdlcError(f"JSON nests deeper than {MAX_JSON_DEPTH} levels; expected a flat list "
                            "of fact strings", where=f"{path}:{deep[0]}")
        import json  # here: a facts file of lines never needs it

        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise DdlcError(f"invalid JSON: {e.msg}", where=f"{path}:{e.lineno}") from None
        except RecursionError:  # pragma: no cover - the depth check above comes first
            raise DdlcError("JSON nests too deeply", where=str(path)) from None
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
            out.append(literal(t))
        except DdlcError as e:
            raise DdlcError(f"{flag} {t!r}: {e.message}") from None
    if facts_file is not None:
        out.extend(read_facts_file(facts_file))
    return out
