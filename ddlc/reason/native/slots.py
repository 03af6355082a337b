"""Slots and the array helpers the native engine's modules share.

A literal id is ``2 * atom + negated``; slot ``lit * L + layer`` holds one proof tag family of
one literal, with ``L = 7`` layers under ambiguity propagation and 4 otherwise.

Every structure is an ``array('i')`` or a ``bytearray`` (fast to index from Python).  The
bulk helpers below are plain Python; from :data:`BULK` elements on they hand the work to
numpy when it is installed (the same result, built in C: a 10^6-rule index), so a small
theory -- ``ddlc reason`` on a lawset -- never imports numpy.
"""

from __future__ import annotations

from array import array
from collections import Counter
from collections.abc import Sequence
from itertools import accumulate, chain, compress, repeat
from operator import not_
from typing import Any

# layers (slot = lit * L + layer): Δ, ∂, ∂O, ∂P, and the support tags ∫, ∫O, ∫P
D, DF, OB, PE, SD, SO, SP = range(7)

#: input size from which the bulk helpers use numpy (when installed)
BULK = 1 << 16


def _numpy(n: int) -> Any:
    """numpy for an input of ``n`` elements, or None (small input, or numpy not installed)."""
    if n < BULK:
        return None
    try:
        import numpy as np
    except ImportError:  # pragma: no cover - numpy is a dependency; the helpers do not need it
        return None
    return np


def _i32(np: Any, x: Sequence[int]) -> Any:
    return np.frombuffer(x, dtype=np.int32) if isinstance(x, array) else np.asarray(x, dtype=np.int64)


def _arr(np: Any, x: Any) -> array:
    return array("i", np.ascontiguousarray(x, dtype=np.int32).tobytes())


def zeros(n: int) -> array:
    """``n`` zeros as ``array('i')``."""
    return array("i", bytes(4 * n))


def counts(keys: Sequence[int], n: int) -> array:
    """How often each of ``0..n-1`` occurs in ``keys`` (negative keys are ignored)."""
    np = _numpy(len(keys) + n)
    if np is not None:
        k = _i32(np, keys)
        return _arr(np, np.bincount(k[k >= 0], minlength=n))
    out = zeros(n)
    for k, c in Counter(keys).items():
        if k >= 0:
            out[k] = c
    return out


def offsets(cnt: Sequence[int]) -> array:
    """CSR offsets of a count vector: ``0, c0, c0 + c1, ...`` (one more than ``cnt``)."""
    np = _numpy(len(cnt))
    if np is not None:
        out = np.zeros(len(cnt) + 1, dtype=np.int64)
        np.cumsum(_i32(np, cnt), out=out[1:])
        return _arr(np, out)
    return array("i", accumulate(cnt, initial=0))


def expand(cnt: Sequence[int]) -> array:
    """Each index ``i`` repeated ``cnt[i]`` times (the owner of each CSR entry)."""
    np = _numpy(len(cnt))
    if np is not None:
        return _arr(np, np.repeat(np.arange(len(cnt), dtype=np.int64), _i32(np, cnt)))
    return array("i", chain.from_iterable(map(repeat, range(len(cnt)), cnt)))


def group(keys: Sequence[int], vals: Sequence[int], n: int) -> tuple[array, array]:
    """CSR (offsets, data) of ``vals`` grouped by ``keys`` in ``0..n-1``, order kept per key."""
    np = _numpy(len(keys) + n)
    if np is not None:
        k = _i32(np, keys)
        order = np.argsort(k, kind="stable")
        return offsets(counts(keys, n)), _arr(np, _i32(np, vals)[order])
    order = sorted(range(len(keys)), key=keys.__getitem__)  # stable
    return offsets(counts(keys, n)), array("i", map(vals.__getitem__, order))


def where_zero(values: Sequence[int], start: int = 0, step: int = 1) -> list[int]:
    """``start + step * i`` for every ``i`` with ``values[i] == 0``."""
    return list(compress(range(start, start + step * len(values), step), map(not_, values)))


def where(mask: Sequence[int], start: int = 0, step: int = 1) -> list[int]:
    """``start + step * i`` for every ``i`` with ``mask[i]`` true."""
    return list(compress(range(start, start + step * len(mask), step), mask))
