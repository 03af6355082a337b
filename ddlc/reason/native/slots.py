"""Slots and the array helpers the native engine's modules share.

A literal id is ``2 * atom + negated``; slot ``lit * L + layer`` holds one proof tag family of
one literal.  Which layers a theory's slots hold, and so ``L``, is its :class:`Layout`: only
the layers it can reach (:func:`layout`, :func:`reaches_modal`).

Every structure is an ``array('i')`` or a ``bytearray`` (fast to index from Python).  The
bulk helpers below are plain Python; from :data:`BULK` elements on they hand the work to
numpy when it is installed (the same result, built in C: a 10^6-rule index), so a small
theory -- ``ddlc reason`` on a lawset -- never imports numpy.
"""

from __future__ import annotations

from array import array
from collections import Counter
from collections.abc import Callable, Sequence
from itertools import accumulate, chain, compress, repeat
from struct import pack
from typing import TYPE_CHECKING, Any

from ddlc.lang.values import Value, assign, value

if TYPE_CHECKING:
    from ddlc.lang.theory import Theory

#: the layers every layout holds, at the same place: Δ (definite) and ∂ (defeasible)
D, DF = 0, 1
#: the state of every slot of a layer a layout leaves out: ``-`` (no rule can conclude it)
ABSENT = 2


@value(frozen=True, slots=True)
class Layout(Value):
    """Where each proof tag family lives: slot ``lit * L + layer``; -1 for a layer left out.

    A theory without a rule with a mode or a modal body element reaches no ``∂O``/``∂P`` slot
    (no rule supports or attacks one, no condition reads one): its layout leaves them out, and
    every key of theirs is ``-d`` (:data:`ABSENT`), as the prefix would decide it.  Under
    ambiguity propagation each proof layer has its support twin at ``+ sup`` (``∫``, ``∫O``,
    ``∫P``); ``∂P`` follows ``∂O`` at ``+ 1`` (``∫P`` follows ``∫O``)."""

    modal: bool
    prop: bool
    L: int
    OB: int
    PE: int
    SD: int
    SO: int
    SP: int
    sup: int
    #: the layers with supporters and attackers (∂, ∂O, ∂P) and their support twins
    proof: tuple[int, ...]
    support: tuple[int, ...]
    #: a fact's own layers: Δ, ∂ (and ∫); those after Δ are re-checked by the first wave
    own: tuple[int, ...]
    #: per layer, what a new tag of it guards: 1 Δ (∂, the opponents' ∂, ∫), 2 ∂O or ∫O (the
    #: layer after it: ∂P, ∫P), 0 nothing
    then: tuple[int, ...]

    def __init__(self, modal: bool, prop: bool, L: int, OB: int, PE: int, SD: int, SO: int,  # noqa: N803
                 SP: int, sup: int, proof: tuple[int, ...], support: tuple[int, ...],  # noqa: N803
                 own: tuple[int, ...], then: tuple[int, ...]) -> None:
        assign(self, modal=modal, prop=prop, L=L, OB=OB, PE=PE, SD=SD, SO=SO, SP=SP, sup=sup,
               proof=proof, support=support, own=own, then=then)


def layout(modal: bool, prop: bool) -> Layout:
    """The layout with the modal layers (``modal``) and the support layers (``prop``)."""
    return _LAYOUTS[modal, prop]


_LAYOUTS = {
    (False, False): Layout(False, False, 2, -1, -1, -1, -1, -1, 0, (DF,), (), (D, DF), (1, 0)),
    (False, True): Layout(False, True, 3, -1, -1, 2, -1, -1, 1, (DF,), (2,), (D, DF, 2), (1, 0, 0)),
    (True, False): Layout(True, False, 4, 2, 3, -1, -1, -1, 0, (DF, 2, 3), (), (D, DF), (1, 0, 2, 0)),
    (True, True): Layout(True, True, 7, 2, 3, 4, 5, 6, 3, (DF, 2, 3), (4, 5, 6), (D, DF, 4),
                         (1, 0, 2, 0, 0, 2, 0)),
}


def reaches_modal(theory: Theory) -> bool:
    """Whether a rule of ``theory`` has a mode or a modal body element (then its layout holds
    the modal layers)."""
    for r in theory.rules:  # (a loop here reads the slots faster than map(attrgetter) in C)
        if r.mode is not None:
            return True
        for b in r.body:
            if b.modal is not None:
                return True
    return False

#: input size from which the bulk helpers use numpy (when installed).  2^18: a theory of 10^4
#: rules is indexed in plain Python, cheaper than importing numpy for it (`ddlc reason FILE --all`
#: on chain / dag / levels of 10^4 rules: median 0.55 / 0.48 / 0.53 s CPU with 2^16, 0.38 /
#: 0.38 / 0.41 s with 2^18; 5 interleaved runs each, load 4.1-4.3)
BULK = 1 << 18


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


#: below this many rules the index builds its per-rule arrays as lists, made arrays once built
#: (:func:`ints`): an ``array('i')`` parses each item it stores with ``PyArg_Parse``, ten times
#: the cost of a list's append; above it the lists' int objects would take ten times the memory
LISTS = 1 << 16


def buffers(n: int) -> Callable[[], list[int] | array]:
    """What the index collects ``n`` rules' items in: lists below :data:`LISTS`, else arrays."""
    return list if n < LISTS else _int_array


def _int_array() -> array:
    return array("i")


def ints(values: list[int] | array) -> array:
    """``values`` as an ``array('i')``: an array as it is, a list packed by one ``struct.pack``
    (which converts each int directly, at a third of the cost of ``array('i', values)``)."""
    if values.__class__ is array:
        return values  # type: ignore[return-value]
    return array("i", pack(f"{len(values)}i", *values))


def zeros(n: int) -> array:
    """``n`` zeros as ``array('i')``."""
    return array("i", bytes(4 * n))


def counts(keys: Sequence[int], n: int) -> array:
    """How often each of ``0..n-1`` occurs in ``keys`` (negative keys are ignored)."""
    np = _numpy(len(keys) + n)
    if np is not None:
        k = _i32(np, keys)
        return _arr(np, np.bincount(k[k >= 0], minlength=n))
    got = Counter(keys)
    if 4 * len(got) < n:  # sparse: a few items stored into zeros
        out = zeros(n)
        for k, c in got.items():
            if k >= 0:
                out[k] = c
        return out
    dense = [0] * n  # dense: stored into a list (no parse per item), packed at once
    for k, c in got.items():
        if k >= 0:
            dense[k] = c
    return ints(dense)


def marked(keys: Sequence[int], n: int) -> bytearray:
    """``n`` bytes, 1 at every key in ``keys`` (keys in ``0..n-1``), else 0."""
    np = _numpy(len(keys) + n)
    out = bytearray(n)
    if np is not None:
        np.frombuffer(out, dtype=np.uint8)[_i32(np, keys)] = 1
        return out
    for k in keys:
        out[k] = 1
    return out


def pair_or(b: bytearray) -> bytearray:
    """``b`` with both bytes of each pair ``2i, 2i + 1`` set to their OR (0/1 bytes)."""
    n = len(b) // 2
    m = unmask(mask(b[0::2]) | mask(b[1::2]), n)
    b[0::2] = m
    b[1::2] = m
    return b


def offsets(cnt: Sequence[int]) -> array:
    """CSR offsets of a count vector: ``0, c0, c0 + c1, ...`` (one more than ``cnt``)."""
    np = _numpy(len(cnt))
    if np is not None:
        out = zeros(len(cnt) + 1)
        np.cumsum(_i32(np, cnt), out=np.frombuffer(out, dtype=np.int32)[1:], dtype=np.int32)
        return out
    if cnt.count(1) == len(cnt):  # one entry each (one attack pair per rule, say): a range
        return identity(len(cnt) + 1)
    return ints(list(accumulate(cnt, initial=0)))


def expand(cnt: Sequence[int]) -> array:
    """Each index ``i`` repeated ``cnt[i]`` times (the owner of each CSR entry)."""
    np = _numpy(len(cnt))
    if np is not None:
        return _arr(np, np.repeat(np.arange(len(cnt), dtype=np.int64), _i32(np, cnt)))
    if cnt.count(1) == len(cnt):
        return identity(len(cnt))
    return ints(list(chain.from_iterable(map(repeat, range(len(cnt)), cnt))))


_IDENTITY = array("i")


def identity(n: int) -> array:
    """``0, 1, ..., n - 1`` as a new ``array('i')``: a copy of the first ``n`` items of one
    array kept for the process (an index asks for the same range up to five times; a copy is
    one ``memcpy``, building it makes an int object per item; it grows to powers of two, so
    ``n`` and ``n + 1`` need one build)."""
    global _IDENTITY
    if len(_IDENTITY) < n:
        _IDENTITY = ints(list(range(1 << (n - 1).bit_length())))
    return _IDENTITY[:n]


def group(keys: Sequence[int], vals: Sequence[int], n: int) -> tuple[array, array]:
    """CSR (offsets, data) of ``vals`` grouped by ``keys`` in ``0..n-1``, order kept per key."""
    np = _numpy(len(keys) + n)
    if np is not None:
        k = _i32(np, keys)
        off = zeros(n + 1)
        if len(k):
            np.cumsum(np.bincount(k, minlength=n), out=np.frombuffer(off, dtype=np.int32)[1:], dtype=np.int32)
        return off, _arr(np, _i32(np, vals)[np.argsort(k, kind="stable")])
    order = sorted(range(len(keys)), key=keys.__getitem__)  # stable
    return offsets(counts(keys, n)), ints(list(map(vals.__getitem__, order)))


# Literal masks: one byte (0 or 1) per literal (or instance), held as an integer so that
# & | ^ run in C over the whole set; ``status[lay::L]`` is one layer's slots of every literal.
_ZERO = bytes([1]) + bytes(255)  # a translate table: 1 where a byte is 0, else 0


def mask(b: bytes | bytearray) -> int:
    """A 0/1 byte string as an integer mask."""
    return int.from_bytes(b, "little")


def unmask(m: int, n: int) -> bytes:
    """The ``n`` bytes of mask ``m``."""
    return m.to_bytes(n, "little")


def zero_mask(a: bytes | bytearray | array) -> int:
    """The mask of the entries of ``a`` that are 0 (bytes, or ``array('i')``)."""
    if isinstance(a, array):
        b = a.tobytes()
        w = a.itemsize
        a = unmask(_or(mask(b[k::w]) for k in range(w)), len(a))
    return mask(a.translate(_ZERO))


def _or(ms: Any) -> int:
    out = 0
    for m in ms:
        out |= m
    return out


def minus_masked(a: array, lay: int, L: int, b: bytes) -> None:
    """``a[i * L + lay] -= b[i]`` for a 0/1 byte string ``b``, where no entry goes below 0.

    One subtraction of integers: each entry is a 4-byte word that is at least what is taken
    from it, so no word borrows from the next."""
    n = len(b)
    words = bytearray(4 * n)
    words[0::4] = b
    part = a[lay::L]
    assert part.itemsize == 4
    part = array("i", unmask(mask(part.tobytes()) - mask(words), 4 * n))
    a[lay::L] = part


def set_masked(target: bytearray, lay: int, L: int, m: int, value: int) -> None:
    """``target[lit * L + lay] |= value`` for every literal in mask ``m`` (one slice)."""
    if m:
        n = len(target) // L
        target[lay::L] = unmask(mask(target[lay::L]) | m * value, n)


def where(b: bytes | bytearray, start: int = 0, step: int = 1) -> list[int]:
    """``start + step * i`` for every ``i`` with ``b[i] == 1`` (a 0/1 byte string)."""
    k = b.count(1)
    if 16 * k < len(b):  # sparse: jump from one to the next
        out = []
        i = b.find(1)
        while i >= 0:
            out.append(start + step * i)
            i = b.find(1, i + 1)
        return out
    return list(compress(range(start, start + step * len(b), step), b))


def where_zero(values: array | bytes | bytearray, start: int = 0, step: int = 1) -> list[int]:
    """``start + step * i`` for every ``i`` with ``values[i] == 0``."""
    return where(unmask(zero_mask(values), len(values)), start, step)
