"""Checks of decoded JSON values for the episode decoder (:mod:`ddlc.episodes.schema`): each
returns the value as the record types hold it or raises :class:`SchemaError` with its JSON path."""

from __future__ import annotations

from itertools import chain
from typing import Any

from ddlc.episodes.errors import SchemaError
from ddlc.lower.world import MAX_CELLS, MAX_COORD

XY = tuple[float, float]


def _obj(v: Any, p: str) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise SchemaError(f"expected an object, got {_kind(v)}", p)
    return v


def _kind(v: Any) -> str:
    if v is None:
        return "null"
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean"}.get(
        type(v), "a number" if isinstance(v, int | float) else type(v).__name__
    )


def _req(d: dict[str, Any], k: str, p: str) -> Any:
    if k not in d:
        raise SchemaError(f"missing required field {k!r}", p)
    return d[k]


def _str(v: Any, p: str) -> str:
    if not isinstance(v, str):
        raise SchemaError(f"expected a string, got {_kind(v)}", p)
    return v


def _opt_str(v: Any, p: str) -> str | None:
    return None if v is None else _str(v, p)


def _int(v: Any, p: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise SchemaError(f"expected an integer, got {_kind(v)}", p)
    return v


def _cell(v: Any, p: str, minimum: int = 0) -> int:
    """A cell id: an integer in ``minimum..MAX_CELLS-1`` (no world has more cells)."""
    k = _int(v, p)
    if not minimum <= k < MAX_CELLS:
        raise SchemaError(f"expected a cell id in {minimum}..{MAX_CELLS - 1}, got {str(k)[:20]}", p)
    return k


def _num(v: Any, p: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise SchemaError(f"expected a number, got {_kind(v)}", p)
    if not -1e300 < v < 1e300:  # 1e400 decodes as infinity (and a 400-digit integer has no float)
        raise SchemaError(f"expected a finite number, got {str(v)[:24]}", p)
    return float(v)


def _coord(v: Any, p: str) -> float:
    """A coordinate or length in metres: at most :data:`MAX_COORD` in magnitude (a world's own
    bound; 1e308 would overflow the geometry)."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise SchemaError(f"expected a number, got {_kind(v)}", p)
    if not -MAX_COORD <= v <= MAX_COORD:
        raise SchemaError(f"coordinate {str(v)[:24]} is outside -{MAX_COORD:g}..{MAX_COORD:g} m (the "
                          "bound of a world's coordinates)", p)
    return float(v)


def _bool(v: Any, p: str) -> bool:
    if not isinstance(v, bool):
        raise SchemaError(f"expected true or false, got {_kind(v)}", p)
    return v


def _vec(v: Any, n: int, p: str) -> tuple[float, ...]:
    if not isinstance(v, list) or len(v) != n:
        raise SchemaError(f"expected an array of {n} numbers, got {_kind(v)}", p)
    return tuple(_coord(x, f"{p}[{i}]") for i, x in enumerate(v))


def _xy(v: Any, p: str) -> XY:
    return _vec(v, 2, p)  # type: ignore[return-value]


def _opt_xy(v: Any, p: str) -> XY | None:
    return None if v is None else _xy(v, p)


def _list(v: Any, p: str) -> list[Any]:
    if not isinstance(v, list):
        raise SchemaError(f"expected an array, got {_kind(v)}", p)
    return v


def _sha(v: Any, p: str) -> str:
    s = _str(v, p)
    if len(s) != 64 or s.strip("0123456789abcdef"):  # what is left is not lower-case hex
        raise SchemaError("expected a sha256 as 64 lower-case hex digits", p)
    return s


# Decoding is on the hot path of rescoring (10^5 episodes): the helpers below take a fast path
# for well-formed values and fall back to the checked helpers above only to build the error.
_NUMS = (float, int)
_NUMSET = {float, int}
_STR = {str}


def _fxy(v: Any, p: str, key: str) -> XY:
    if type(v) is list and len(v) == 2:
        a, b = v
        if type(a) in _NUMS and type(b) in _NUMS and -_M <= a <= _M and -_M <= b <= _M:  # (NaN: no)
            return (float(a), float(b))
    return _xy(v, f"{p}.{key}")


_M = MAX_COORD


def _fpoints(v: Any, p: str, key: str) -> tuple[XY, ...]:
    """A list of points (``trace``), checked in bulk: one pass over the types, the lengths and
    the extremes (C loops, not one Python call per point); any doubt takes the checked path."""
    if type(v) is list and v and set(map(type, v)) == _LIST and set(map(len, v)) == _TWO:
        flat = list(chain.from_iterable(v))
        kinds = set(map(type, flat))
        if kinds <= _NUMSET and -_M <= min(flat) and max(flat) <= _M and (s := sum(flat)) == s:  # NaN
            return tuple(map(tuple, v)) if kinds == _FLOAT else tuple((float(a), float(b)) for a, b in v)
    return tuple(_fxy(q, p, f"{key}[{i}]") for i, q in enumerate(_list(v, f"{p}.{key}")))


_LIST = {list}
_TWO = {2}
_FLOAT = {float}
