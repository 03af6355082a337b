"""The ground theory D = (F, R, >, C): the input of every reasoning engine.

Everything here is ground (no variables) and immutable.  Literals are identified by their
canonical text (``in_cell(4)``, ``~sign(red)``); the deontic sugar ``[F]`` has already been
desugared into ``[O]~``.  Engines index a :class:`Theory` once and reuse the index for every
call with a new set of facts.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import FrozenInstanceError
from enum import Enum

from ddlc.lang.values import Value, assign, value


class Kind(str, Enum):
    """The three kinds of rule of defeasible logic."""

    STRICT = "strict"
    DEFEASIBLE = "defeasible"
    DEFEATER = "defeater"

    @property
    def arrow(self) -> str:
        return {"strict": "->", "defeasible": "=>", "defeater": "~>"}[self.value]


#: Rule modes: ``None`` is factual/constitutive, ``"O"`` obligation, ``"P"`` permission.
Mode = str | None


def _frozen(self: object, name: str, value: object) -> None:
    raise FrozenInstanceError(f"cannot assign to field '{name}'")


def _no_delete(self: object, name: str) -> None:
    raise FrozenInstanceError(f"cannot delete field '{name}'")


# The ground classes below are built millions of times for a large lawset.  They are plain
# classes with ``__slots__`` rather than frozen dataclasses (whose ``__init__`` goes through
# ``object.__setattr__`` for every field, a third slower): fields are written once through
# their slot descriptors and assignment afterwards raises ``FrozenInstanceError`` as a frozen
# dataclass would.  Equality, hashing, ordering, ``repr`` and pickling are as before.


class GLit:
    """A ground literal: an atom (canonical text, e.g. ``in_cell(4)``) or its negation."""

    __slots__ = ("atom", "neg")
    atom: str
    neg: bool

    def __init__(self, atom: str, neg: bool = False) -> None:
        _set_atom(self, atom)
        _set_neg(self, neg)

    __setattr__ = _frozen
    __delattr__ = _no_delete

    def __reduce__(self) -> tuple:
        return GLit, (self.atom, self.neg)

    def __repr__(self) -> str:
        return f"GLit(atom={self.atom!r}, neg={self.neg!r})"

    def __eq__(self, other: object) -> bool:
        if other.__class__ is GLit:
            return self.atom == other.atom and self.neg == other.neg  # type: ignore[attr-defined]
        return NotImplemented

    def __hash__(self) -> int:
        # str hashes are cached in the string: no tuple is built per lookup
        return hash(self.atom) + self.neg

    def __lt__(self, other: GLit) -> bool:
        if other.__class__ is GLit:
            return (self.atom, self.neg) < (other.atom, other.neg)
        return NotImplemented

    def __le__(self, other: GLit) -> bool:
        if other.__class__ is GLit:
            return (self.atom, self.neg) <= (other.atom, other.neg)
        return NotImplemented

    def __gt__(self, other: GLit) -> bool:
        if other.__class__ is GLit:
            return (self.atom, self.neg) > (other.atom, other.neg)
        return NotImplemented

    def __ge__(self, other: GLit) -> bool:
        if other.__class__ is GLit:
            return (self.atom, self.neg) >= (other.atom, other.neg)
        return NotImplemented

    def complement(self) -> GLit:
        return GLit(self.atom, not self.neg)

    def __str__(self) -> str:
        return ("~" if self.neg else "") + self.atom

    @staticmethod
    def of(text: str) -> GLit:
        """Build from canonical text (``~a``, ``a``); no validation beyond the sign."""
        text = text.strip()
        if text[:1] in "~-¬":
            return GLit(text[1:].strip(), True)
        return GLit(text, False)


_set_atom = GLit.atom.__set__  # type: ignore[attr-defined]
_set_neg = GLit.neg.__set__  # type: ignore[attr-defined]


class GBody:
    """A ground body element: ``a``, ``~a``, ``[O]a``, ``[P]~a``, ``~[O]a``, ``~[P]a``.

    ``modal`` is ``None`` (plain literal), ``"O"`` or ``"P"``; ``negated`` is the negation in
    front of the modal operator (``~[O]a``: proved by ``-d [O]a``) and is only set when
    ``modal`` is set.
    """

    __slots__ = ("lit", "modal", "negated")
    lit: GLit
    modal: str | None
    negated: bool

    def __init__(self, lit: GLit, modal: str | None = None, negated: bool = False) -> None:
        _set_lit(self, lit)
        _set_modal(self, modal)
        _set_negated(self, negated)

    __setattr__ = _frozen
    __delattr__ = _no_delete

    def __reduce__(self) -> tuple:
        return GBody, (self.lit, self.modal, self.negated)

    def __repr__(self) -> str:
        return f"GBody(lit={self.lit!r}, modal={self.modal!r}, negated={self.negated!r})"

    def __eq__(self, other: object) -> bool:
        if other.__class__ is GBody:
            return (self.lit == other.lit and self.modal == other.modal  # type: ignore[attr-defined]
                    and self.negated == other.negated)  # type: ignore[attr-defined]
        return NotImplemented

    def __hash__(self) -> int:
        return hash((self.lit, self.modal, self.negated))

    def __str__(self) -> str:
        if self.modal is None:
            return str(self.lit)
        return ("~" if self.negated else "") + f"[{self.modal}]" + str(self.lit)


_set_lit = GBody.lit.__set__  # type: ignore[attr-defined]
_set_modal = GBody.modal.__set__  # type: ignore[attr-defined]
_set_negated = GBody.negated.__set__  # type: ignore[attr-defined]
_new = object.__new__


def _draft(cls: type) -> type:
    """A class with the slots of the frozen ``cls`` (the same layout) and plain assignment.

    The builders below fill a draft by plain assignment, which the interpreter specialises
    for slots, then make it a ``cls`` by setting its ``__class__``: a third of the cost of
    setting each slot through ``cls``'s descriptors (one method call each), for the objects
    the grounder makes per rule and per literal."""
    return type(f"{cls.__name__}Draft", (), {"__slots__": cls.__slots__, "__doc__": _draft.__doc__})


_GLitDraft, _GBodyDraft = _draft(GLit), _draft(GBody)


def new_plain_body(cache: dict[str, GBody], atom: str, neg: bool) -> GBody:
    """``cache[atom] = GBody(GLit(atom, neg))``, built without the two ``__init__`` frames (the
    grounder's literal not seen before: 2.4 M of them in a tree of 10^6 rules)."""
    lit = _new(_GLitDraft)
    lit.atom = atom
    lit.neg = neg
    lit.__class__ = GLit
    g = _new(_GBodyDraft)
    g.lit = lit
    g.modal = None
    g.negated = False
    g.__class__ = GBody
    cache[atom] = g  # type: ignore[assignment]
    return g  # type: ignore[return-value]


@value(frozen=True, slots=True)
class SourceRef(Value):
    """Where a ground rule came from: file, line, column and the rule's source text."""

    path: str
    line: int
    col: int
    text: str

    def __init__(self, path: str, line: int, col: int, text: str) -> None:
        assign(self, path=path, line=line, col=col, text=text)


class GRule:
    """A ground rule.

    ``id`` is unique in the theory (``R5b[Y=3]`` for an instance of a schema, the label itself
    for a rule without variables); ``label`` is the schema's label, the name superiority and
    reports use.  ``head`` has one element unless the rule is a ``⊗`` compensation chain,
    which only ``[O]`` defeasible rules may carry.

    ``source`` is a :class:`SourceRef`, or (from the grounder) the ``ast.Rule`` the rule was
    grounded from, turned into a :class:`SourceRef` when first read: a large lawset then keeps
    no second copy of each rule's text.  Neither ``source`` nor ``annotations`` takes part in
    equality.
    """

    __slots__ = ("id", "label", "kind", "mode", "body", "head", "_source", "annotations")
    id: str
    label: str
    kind: Kind
    mode: Mode
    body: tuple[GBody, ...]
    head: tuple[GLit, ...]
    annotations: tuple[tuple[str, str], ...]

    def __init__(self, id: str, label: str, kind: Kind, mode: Mode, body: tuple[GBody, ...],  # noqa: A002
                 head: tuple[GLit, ...], source: object = None,
                 annotations: tuple[tuple[str, str], ...] = ()) -> None:
        _set_id(self, id)
        _set_label(self, label)
        _set_kind(self, kind)
        _set_mode(self, mode)
        _set_body(self, body)
        _set_head(self, head)
        _set_source(self, source)
        _set_annotations(self, annotations)

    __setattr__ = _frozen
    __delattr__ = _no_delete

    @property
    def source(self) -> SourceRef | None:
        src = self._source
        if src is None or src.__class__ is SourceRef:
            return src
        ref = src.resolve()  # a pending source made by the grounder (ddlc.lang.ground.PendingSource)
        _set_source(self, ref)
        return ref

    def __reduce__(self) -> tuple:
        return GRule, (self.id, self.label, self.kind, self.mode, self.body, self.head,
                       self._source, self.annotations)

    def __repr__(self) -> str:
        return (f"GRule(id={self.id!r}, label={self.label!r}, kind={self.kind!r}, "
                f"mode={self.mode!r}, body={self.body!r}, head={self.head!r}, "
                f"source={self.source!r}, annotations={self.annotations!r})")

    def __eq__(self, other: object) -> bool:
        if other.__class__ is GRule:
            o: GRule = other  # type: ignore[assignment]
            return (self.id == o.id and self.label == o.label and self.kind == o.kind
                    and self.mode == o.mode and self.body == o.body and self.head == o.head)
        return NotImplemented

    def __hash__(self) -> int:
        return hash((self.id, self.label, self.kind, self.mode, self.body, self.head))

    def __str__(self) -> str:
        body = ", ".join(str(b) for b in self.body)
        mode = f"[{self.mode}] " if self.mode else ""
        head = " (x) ".join(str(h) for h in self.head)
        arrow = self.kind.arrow
        return f"{self.id}: {body} {arrow} {mode}{head}".replace(":  ", ": ")

    def annotation(self, key: str) -> str | None:
        for k, v in self.annotations:
            if k == key:
                return v
        return None


_set_id = GRule.id.__set__  # type: ignore[attr-defined]
_set_label = GRule.label.__set__  # type: ignore[attr-defined]
_set_kind = GRule.kind.__set__  # type: ignore[attr-defined]
_set_mode = GRule.mode.__set__  # type: ignore[attr-defined]
_set_body = GRule.body.__set__  # type: ignore[attr-defined]
_set_head = GRule.head.__set__  # type: ignore[attr-defined]
_set_source = GRule._source.__set__  # type: ignore[attr-defined]
_set_annotations = GRule.annotations.__set__  # type: ignore[attr-defined]


_GRuleDraft = _draft(GRule)


def plain_rule(label: str, kind: Kind, body: tuple[GBody, ...], head: GLit, source: object) -> GRule:
    """``GRule(label, label, kind, None, body, (head,), source)``, built without the ``__init__``
    frame, as a draft (:func:`_draft`; the grounder's one rule per plain line of a lawset)."""
    r = _new(_GRuleDraft)
    r.id = r.label = label
    r.kind = kind
    r.mode = None
    r.body = body
    r.head = (head,)
    r._source = source
    r.annotations = ()
    r.__class__ = GRule
    return r  # type: ignore[return-value]


@value(frozen=True)
class Theory(Value):
    """A ground defeasible deontic theory.

    ``superiority`` holds pairs ``(stronger_id, weaker_id)`` over ground rule ids;
    ``conflicts`` holds unordered pairs of literals declared incompatible besides the
    complementary pairs ``l``/``~l``; ``inputs`` the ground atoms the lawset expects from
    perception each step.
    """

    facts: tuple[GLit, ...] = ()
    rules: tuple[GRule, ...] = ()
    superiority: tuple[tuple[str, str], ...] = ()
    conflicts: tuple[tuple[GLit, GLit], ...] = ()
    inputs: tuple[str, ...] = ()

    def __init__(self, facts: tuple[GLit, ...] = (), rules: tuple[GRule, ...] = (),
                 superiority: tuple[tuple[str, str], ...] = (),
                 conflicts: tuple[tuple[GLit, GLit], ...] = (), inputs: tuple[str, ...] = ()) -> None:
        assign(self, facts=facts, rules=rules, superiority=superiority, conflicts=conflicts,
               inputs=inputs)

    def atoms(self) -> list[str]:
        """Every atom mentioned by the theory (facts, rule bodies and heads, conflicts), sorted."""
        seen: set[str] = set(self.inputs)
        seen.update(f.atom for f in self.facts)
        for r in self.rules:
            seen.update(h.atom for h in r.head)
            seen.update(b.lit.atom for b in r.body)
        for a, b in self.conflicts:
            seen.add(a.atom)
            seen.add(b.atom)
        return sorted(seen)

    def rule(self, rule_id: str) -> GRule:
        for r in self.rules:
            if r.id == rule_id:
                return r
        raise KeyError(rule_id)

    def rules_labelled(self, label: str) -> Iterator[GRule]:
        return (r for r in self.rules if r.label == label)

    def opponents(self, lit: GLit) -> list[GLit]:
        """Literals opposing ``lit``: its complement and every literal declared in conflict."""
        out = [lit.complement()]
        for a, b in self.conflicts:
            if a == lit and b not in out:
                out.append(b)
            elif b == lit and a not in out:
                out.append(a)
        return out

    def merged(self, other: Theory) -> Theory:
        """This theory amended with ``other`` (rules inserted at run time).

        Rule ids of ``other`` must not clash with ours; superiority and conflicts are unioned.
        """
        clash = {r.id for r in self.rules} & {r.id for r in other.rules}
        if clash:
            raise ValueError(f"amendment redefines rules: {', '.join(sorted(clash))}")
        return Theory(
            facts=_unique(self.facts + other.facts),
            rules=self.rules + other.rules,
            superiority=_unique(self.superiority + other.superiority),
            conflicts=_unique(self.conflicts + other.conflicts),
            inputs=_unique(self.inputs + other.inputs),
        )


def _unique(items: Iterable) -> tuple:
    return tuple(dict.fromkeys(items))
