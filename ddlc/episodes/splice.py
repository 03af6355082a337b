"""The reader's fast path: each step's ``facts`` and ``conclusions`` read once per distinct text.

Steps of many episodes log the same facts and the same ledger, and these two fields are most
of a step's bytes.  In a line as :class:`~ddlc.episodes.log.EpisodeWriter` writes it, a step
holds ``"facts":[...],"conclusions":[...]`` just before ``,"frozen":``; :func:`episode` cuts
each such span out of the line (``"facts":NaN`` in its place), reads the rest with the JSON
decoder and takes the span's values from a memo keyed by its bytes, checked when first seen.

It is a shortcut, never a judge: on anything unexpected (a line that holds ``NaN`` itself, a
span that is not exactly those two fields, a step whose facts are not its own span, a bad
record) it returns None and the reader decodes the line in full, which gives the one answer
and the one error message for it.
"""

from __future__ import annotations

import json
from typing import Any

from ddlc.episodes.schema import Episode, Known, _episode, _facts, _fconclusions

_START, _END = b'"facts":', b',"frozen":'
_HOLE = b'"facts":NaN'
#: Distinct spans remembered (then the memo starts again: memory stays flat).
MAX_SPANS = 8192


class _Cut:
    """Where a span was cut out (the decoder's value for ``NaN``)."""


_CUT = _Cut()


def _constant(name: str) -> _Cut:
    if name != "NaN":
        raise ValueError(name)
    return _CUT


_DECODER = json.JSONDecoder(parse_constant=_constant)
_spans: dict[bytes, Known] = {}


def _known(span: bytes) -> Known:
    """The facts and conclusions a span holds, checked (raises on any doubt)."""
    hit = _spans.get(span)
    if hit is None:
        d = _DECODER.decode("{" + span.decode("utf-8") + "}")  # (a line with NaN is not cut)
        if d.keys() != {"facts", "conclusions"}:
            raise ValueError("not a span of facts and conclusions")
        hit = (_facts(d["facts"], "$"), _fconclusions(d["conclusions"], "$"))
        if len(_spans) >= MAX_SPANS:
            _spans.clear()
        _spans[span] = hit
    return hit


def episode(raw: bytes) -> Episode | None:
    """The episode of one log line, or None where the full decode must decide."""
    if b"NaN" in raw:
        return None
    find = raw.find
    pieces: list[bytes] = []
    known: list[Known] = []
    pos = 0
    try:
        while (i := find(_START, pos)) >= 0 and (j := find(_END, i)) >= 0:
            known.append(_known(raw[i:j]))
            pieces += (raw[pos:i], _HOLE)
            pos = j
        if not known:
            return None
        pieces.append(raw[pos:])
        obj: Any = _DECODER.decode(b"".join(pieces).decode("utf-8"))
        steps = obj["steps"]
        # every span is one step's own facts and conclusions, in order
        if len(steps) != len(known) or not all(
                type(s) is dict and s.get("facts") is _CUT and "conclusions" not in s for s in steps):
            return None
        return _episode(obj, known)
    except Exception:  # noqa: BLE001 -- any doubt: the full decode decides
        return None


__all__ = ["MAX_SPANS", "episode"]
