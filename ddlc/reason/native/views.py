"""Result views of the native engine: the key space of one build and the read-only mappings
``Conclusions.proved`` / ``Conclusions.rules`` answered from the final slot arrays."""

from __future__ import annotations

from abc import abstractmethod
from array import array
from collections.abc import Iterator, Mapping
from functools import cache
from itertools import compress
from typing import Any

from ddlc.reason.native.slots import ABSENT, DF, D, Layout

PLAIN_TAGS = {
    # st[Δ] * 3 + st[∂]  (0 undecided, 1 plus, 2 minus)
    0: frozenset(),
    1: frozenset({"+d"}),
    2: frozenset({"-d"}),
    3: frozenset({"+D"}),
    4: frozenset({"+D", "+d"}),
    5: frozenset({"+D", "-d"}),
    6: frozenset({"-D"}),
    7: frozenset({"-D", "+d"}),
    8: frozenset({"-D", "-d"}),
}
MODAL_TAGS = {0: frozenset(), 1: frozenset({"+d"}), 2: frozenset({"-d"})}
#: code -> tag set (plain codes Δ*3+∂, modal codes 16+state) and whether any tag is decided
TAGS = dict(PLAIN_TAGS)
TAGS.update({16 + k: v for k, v in MODAL_TAGS.items()})
DECIDED = {c: bool(c & 15) for c in TAGS}
_TIMES3 = bytes(3 * b if b < 3 else 0 for b in range(256))  # a slot state s -> 3 * s


#: atoms per block of written output (a block is one string or one list of rows)
BLOCK = 1 << 13
#: per band (plain, [O], [P]): the text before the atom of a positive / negative key
_KEY_PREFIX = (("", "~"), ("[O]", "[O]~"), ("[P]", "[P]~"))


@cache  # (9 codes a band: the tables below ask for each up to 18 times)
def _tags(code: int, band: int, undecided: bool, refuted: bool) -> tuple[str, ...]:
    """The tags written for a literal with state code ``code`` in ``band`` (plain codes
    Δ*3+∂, modal codes the state), in ``Conclusions.lines()``'s order; ``?d`` for a key with
    neither ``+d`` nor ``-d`` when ``undecided``; no ``-`` tag unless ``refuted``."""
    tags = PLAIN_TAGS[code] if band == 0 else MODAL_TAGS.get(code, frozenset())
    order = ("+D", "-D", "+d", "-d") if band == 0 else ("+d", "-d")
    out = tuple(t for t in order if t in tags and (refuted or t[0] != "-"))
    if undecided and "+d" not in tags and "-d" not in tags:
        out += ("?d",)
    return out


@cache
def _line_table(band: int, undecided: bool, refuted: bool) -> tuple[tuple[str, ...], ...]:
    """Per atom pair code ``9 * positive + negative`` of ``band``: the parts that ``atom.join``
    makes the atom's lines of (``("+D ", "\n+d ", "\n")`` -> ``+D a\n+d a\n``; ``("",)``: none).
    (Made per band when first written: a theory without modal keys writes band 0 only.)"""
    pp, pn = _KEY_PREFIX[band]
    table = []
    for pair in range(81):
        pres = [f"{t} {pp}" for t in _tags(pair // 9, band, undecided, refuted)]
        pres += [f"{t} {pn}" for t in _tags(pair % 9, band, undecided, refuted)]
        table.append((pres[0], *("\n" + x for x in pres[1:]), "\n") if pres else ("",))
    return tuple(table)


@cache
def _row_table(band: int, undecided: bool, refuted: bool) -> tuple[tuple[tuple[int, str], ...], ...]:
    """Per atom pair code of ``band``: ``(negated, tag)`` of each row, in the order of the lines."""
    return tuple(tuple((0, t) for t in _tags(pair // 9, band, undecided, refuted))
                 + tuple((1, t) for t in _tags(pair % 9, band, undecided, refuted))
                 for pair in range(81))


class Keys:
    """How one build of the engine names its slots: atoms, layout, rule labels (read by the
    results of every call on that build; an ``amend`` makes a new one, so older results stay
    right).  The keys of a layer the layout leaves out read :data:`ABSENT` (``-d``)."""

    __slots__ = ("atoms", "layout", "L", "nl", "labels", "_aid", "_keys", "_order")

    def __init__(self, atoms: list[str], layout: Layout, nl: int, labels: list[str]) -> None:
        self.atoms, self.layout, self.L, self.nl, self.labels = atoms, layout, layout.L, nl, labels
        self._aid: dict[str, int] | None = None
        self._keys: list[str] | None = None
        self._order: dict[frozenset[str] | None, tuple[array, array]] = {}

    def order(self, modal_atoms: frozenset[str] | None) -> tuple[array, array]:
        """The atom ids in the order ``Conclusions.lines()`` writes them (``all_keys(theory)``:
        atoms sorted), for the plain keys and for the modal ones (``modal_atoms``: only those
        atoms' modal keys; None: every atom's).  Built once per choice."""
        hit = self._order.get(modal_atoms)
        if hit is None:
            atoms = self.atoms
            ids = self._order[None][0] if None in self._order else array(
                "i", sorted(range(len(atoms)), key=atoms.__getitem__))
            mids = ids if modal_atoms is None else array(
                "i", [a for a in ids if atoms[a] in modal_atoms])
            hit = self._order[modal_atoms] = (ids, mids)
        return hit

    def pairs(self, status: bytearray) -> tuple[bytes, bytes, bytes]:
        """Per band (plain, [O], [P]), one byte per atom: ``9 * code(a) + code(~a)``, where a
        plain literal's code is Δ*3+∂ and a modal one's its state (sums of integers made of
        bytes: no byte carries into the next)."""
        L, nl = self.L, self.nl
        na = nl // 2

        def num(b: bytes | bytearray) -> int:
            return int.from_bytes(b, "little")

        def pair(codes: bytes | bytearray) -> bytes:
            return (num(codes[0::2]) * 9 + num(codes[1::2])).to_bytes(na, "little")

        plain = (num(status[D::L].translate(_TIMES3)) + num(status[DF::L])).to_bytes(nl, "little")
        ly = self.layout
        if not ly.modal:
            absent = bytes([9 * ABSENT + ABSENT]) * na
            return pair(plain), absent, absent
        return pair(plain), pair(status[ly.OB::L]), pair(status[ly.PE::L])

    def aid(self) -> dict[str, int]:
        """Atom text -> atom id (built on first use)."""
        if self._aid is None:
            self._aid = {a: i for i, a in enumerate(self.atoms)}
        return self._aid

    def keys(self) -> list[str]:
        """``conclusions.all_keys(theory)``, computed once."""
        if self._keys is None:
            plain = [x for a in self.atoms for x in (a, "~" + a)]
            self._keys = plain + ["[O]" + k for k in plain] + ["[P]" + k for k in plain]
        return self._keys

    def codes(self, status: bytearray) -> bytes:
        """One code per key of :meth:`keys`: Δ*3+∂ for plain keys, 16+state for modal keys
        (bytes; sums of byte strings as integers: no byte carries into the next)."""
        L, nl = self.L, self.nl

        def num(b: bytes | bytearray) -> int:
            return int.from_bytes(b, "little")

        plain = (num(status[D::L].translate(_TIMES3)) + num(status[DF::L])).to_bytes(nl, "little")
        ly = self.layout
        if not ly.modal:
            return plain + bytes([16 + ABSENT]) * (2 * nl)
        sixteen = num(b"\x10" * nl)
        return plain + b"".join((num(status[lay::L]) + sixteen).to_bytes(nl, "little")
                                for lay in (ly.OB, ly.PE))

    def key_of(self, text: str) -> tuple[int, int, bool] | None:
        """``(literal id, layer, modal)`` of a key (``[O]~a``), or None for an unknown atom;
        the layer is -1 for a modal key of a layout without the modal layers."""
        modal = text[:1] == "["
        layer = DF
        if modal:
            head = text[:3]
            if head == "[O]":
                layer = self.layout.OB
            elif head == "[P]":
                layer = self.layout.PE
            else:
                return None
            text = text[3:]
        neg = text[:1] == "~"
        a = self.aid().get(text[1:] if neg else text)
        return None if a is None else (2 * a + neg, layer, modal)


class Final:
    """The final slot states of one call and the key space that names them (shared by the
    two lazy mappings of one :class:`Conclusions`)."""

    __slots__ = ("engine", "status", "proved_by")

    def __init__(self, keyspace: Keys, status: bytearray, proved_by: array) -> None:
        self.engine, self.status, self.proved_by = keyspace, status, proved_by


class _LazyMapping(Mapping):
    """A read-only mapping answered from the engine's arrays; whole-mapping operations
    (iteration, ``len``, ``==``, ``repr``, pickling) go through the plain dict that
    :meth:`materialise` builds once."""

    __slots__ = ()

    @abstractmethod
    def materialise(self) -> dict[Any, Any]:
        """The plain dict, built on first use and then kept."""

    def __iter__(self) -> Iterator[Any]:
        return iter(self.materialise())

    # whole-mapping views straight from the dict: Mapping's own would look every key up again
    # (a parse per key: 2 M lookups in a paper-scale reproduction's analysis)
    def items(self) -> Any:
        return self.materialise().items()

    def keys(self) -> Any:
        return self.materialise().keys()

    def values(self) -> Any:
        return self.materialise().values()

    def __len__(self) -> int:
        return len(self.materialise())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, _LazyMapping):
            other = other.materialise()
        return self.materialise() == other

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.materialise()!r})"

    def __reduce__(self) -> tuple:
        return (dict, (self.materialise(),))  # pickles (and deep-copies) as the plain dict


class LazyProved(_LazyMapping):
    """``Conclusions.proved`` of the native engine: key -> tag set, read from the slot array.

    A lookup (``proved.get(k)``, ``tags()``, ``holds()``) costs one parse of the key; only
    iteration (``items()``, ``==``, JSON output) builds the text keys of every decided literal,
    once.  The mapping is read-only and holds the same entries as the dict it replaces: every
    key with at least one tag, plus facts over atoms the theory never mentions.
    """

    __slots__ = ("_r", "_extra", "_dict")

    def __init__(self, result: Final, extra: dict[str, frozenset[str]]) -> None:
        self._r, self._extra = result, extra
        self._dict: dict[str, frozenset[str]] | None = None

    def _code(self, k: str) -> int:
        e = self._r.engine
        loc = e.key_of(k)
        if loc is None:
            return -1
        li, layer, modal = loc
        status, base = self._r.status, li * e.L
        if modal:
            return 16 + (status[base + layer] if layer >= 0 else ABSENT)
        return status[base] * 3 + status[base + DF]

    def __getitem__(self, k: str) -> frozenset[str]:
        code = self._code(k)
        if code < 0:
            return self._extra[k]
        if not code & 15:
            raise KeyError(k)
        return TAGS[code]

    def get(self, k: str, default: Any = None) -> Any:
        code = self._code(k)
        if code < 0:
            return self._extra.get(k, default)
        return TAGS[code] if code & 15 else default

    def __contains__(self, k: object) -> bool:
        return isinstance(k, str) and self.get(k) is not None

    def _bands(self, modal_atoms: frozenset[str] | None) -> Iterator[tuple[int, array, bytes]]:
        e = self._r.engine
        ids, mids = e.order(modal_atoms)
        pairs = e.pairs(self._r.status)
        yield 0, ids, pairs[0]
        if mids:
            yield 1, mids, pairs[1]
            yield 2, mids, pairs[2]

    def text_blocks(self, undecided: bool = False, modal_atoms: frozenset[str] | None = None,
                    refuted: bool = True) -> Iterator[str]:
        """The lines of ``Conclusions.lines()`` (each ending in a newline) in blocks of
        :data:`BLOCK` atoms, straight from the slot array: one ``str.join`` per atom and band,
        no key text kept (see ``Conclusions.text``)."""
        atoms = self._r.engine.atoms
        for band, ids, pairs in self._bands(modal_atoms):
            parts = _line_table(band, undecided, refuted).__getitem__
            for i in range(0, len(ids), BLOCK):
                blk = ids[i:i + BLOCK]
                names, codes = map(atoms.__getitem__, blk), map(pairs.__getitem__, blk)
                text = "".join(map(str.join, names, map(parts, codes)))
                if text:
                    yield text

    def row_blocks(self, undecided: bool = False, modal_atoms: frozenset[str] | None = None,
                   refuted: bool = True) -> Iterator[list[tuple[str, str, str | None]]]:
        """``(tag, key, rule)`` of every line of :meth:`text_blocks`, in blocks, with the label
        of the rule behind a ``+D``/``+d`` (None for a fact, a ``-`` tag, ``?d``)."""
        e = self._r.engine
        atoms, L, labels = e.atoms, e.L, e.labels
        status, byv = self._r.status, self._r.proved_by
        bands = (DF, e.layout.OB, e.layout.PE)  # a left-out layer (-1) has no + tag to look up
        for band, ids, pairs in self._bands(modal_atoms):
            rows, kp, layer = _row_table(band, undecided, refuted), _KEY_PREFIX[band], bands[band]
            for i in range(0, len(ids), BLOCK):
                out: list[tuple[str, str, str | None]] = []
                put = out.append
                for a in ids[i:i + BLOCK]:
                    todo = rows[pairs[a]]
                    if not todo:
                        continue
                    name = atoms[a]
                    for neg, t in todo:
                        rule = None
                        if t[0] == "+":
                            X = (2 * a + neg) * L + (layer if t == "+d" else D)
                            r = byv[X] if status[X] == 1 else -1
                            rule = labels[r] if r >= 0 else None
                        put((t, kp[neg] + name, rule))
                if out:
                    yield out

    def materialise(self) -> dict[str, frozenset[str]]:
        """The plain dict (built on first use, then kept)."""
        if self._dict is None:
            e = self._r.engine
            codes = e.codes(self._r.status)
            d = dict(compress(zip(e.keys(), map(TAGS.__getitem__, codes), strict=True),
                              map(DECIDED.__getitem__, codes)))
            d.update(self._extra)
            self._dict = d
        return self._dict


class LazyRules(_LazyMapping):
    """``Conclusions.rules`` of the native engine: ``(tag, key)`` -> label of the rule behind a
    positive conclusion, read from the prover array; iteration builds the dict once."""

    __slots__ = ("_r", "_dict")

    def __init__(self, result: Final) -> None:
        self._r = result
        self._dict: dict[tuple[str, str], str] | None = None

    def _label(self, tk: tuple[str, str]) -> str | None:
        tag, k = tk
        e = self._r.engine
        loc = e.key_of(k)
        if loc is None:
            return None
        li, layer, modal = loc
        if tag == "+D" and not modal:
            layer = D
        elif tag != "+d" or layer < 0:
            return None
        X = li * e.L + layer
        if self._r.status[X] != 1:
            return None
        r = self._r.proved_by[X]
        return e.labels[r] if r >= 0 else None

    def __getitem__(self, tk: tuple[str, str]) -> str:
        lab = self._label(tk)
        if lab is None:
            raise KeyError(tk)
        return lab

    def get(self, tk: tuple[str, str], default: Any = None) -> Any:
        lab = self._label(tk)
        return default if lab is None else lab

    def __contains__(self, tk: object) -> bool:
        return isinstance(tk, tuple) and len(tk) == 2 and self._label(tk) is not None

    def materialise(self) -> dict[tuple[str, str], str]:
        if self._dict is None:
            e = self._r.engine
            L, nl, ly = e.L, e.nl, e.layout
            # per layer: its tag and the band of its keys (plain, [O], [P]); support layers none
            band = {D: ("+D", 0), DF: ("+d", 0), ly.OB: ("+d", nl), ly.PE: ("+d", 2 * nl)}
            band.pop(-1, None)
            status, byv = self._r.status, self._r.proved_by
            keys, labels = e.keys(), e.labels
            d: dict[tuple[str, str], str] = {}
            for X in compress(range(len(status)), map((1).__eq__, status)):
                r = byv[X]
                li, lay = divmod(X, L)
                tb = band.get(lay)
                if r >= 0 and tb is not None:
                    d[tb[0], keys[li + tb[1]]] = labels[r]
            self._dict = d
        return self._dict
