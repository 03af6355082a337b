"""The abstract syntax of a lawset: dataclasses that keep their source spans.

Nodes are values: hashable, compared by content, never changed after construction (treat them
as immutable; they are not ``frozen`` because a frozen dataclass costs three times as much to
build, and the front end builds millions of them for a large lawset).  They are dataclasses made
by :func:`ddlc.lang.values.value`: each writes its ``__init__``, none is compiled at import.

Spans are excluded from equality, so ``parse(print(ast)) == ast`` compares meaning and
layout (statements, comments, blank lines), not positions.  Nothing here is ground: rules are
schemas whose variables the grounder instantiates over declared domains.
"""

from __future__ import annotations

from dataclasses import field
from operator import itemgetter

from ddlc.lang.values import Value, value

#: the node classes' decorator: slotted dataclasses, hashable, their ``repr`` the one
#: ``dataclass`` would generate (``Atom(pred='p', args=(), ...)``, fields with ``repr=False``
#: left out), from :class:`~ddlc.lang.values.Value` like ``==`` and ``hash``
node = value(slots=True)
_Node = Value


@node
class Span(_Node):
    """A region of a source file; lines and columns are 1-based, ``end_col`` exclusive."""

    path: str
    line: int
    col: int
    end_col: int

    def __init__(self, path: str, line: int, col: int, end_col: int) -> None:
        self.path = path
        self.line = line
        self.col = col
        self.end_col = end_col

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.col}"


NO_SPAN = Span("<memory>", 0, 0, 0)


def _span() -> Span:
    return field(default=NO_SPAN, compare=False, repr=False)  # type: ignore[return-value]


def _derived_span(cls: type, name: str, derive) -> None:
    """Let field ``name`` of ``cls`` be given as None and be derived from the node when read.

    The parser's fast path stores None where a span follows from the node's other fields (a
    rule's label span from its span and label; a superiority's span from its two names): one
    object fewer per statement in a large lawset.  Reading the field always gives a Span.
    """
    slot = cls.__dict__[name]  # the slot's member descriptor, kept as the storage
    get, put = slot.__get__, slot.__set__

    def read(self) -> Span:
        v = get(self, cls)
        return derive(self) if v is None else v

    setattr(cls, name, property(read, put, doc=f"the span of the {name.replace('_span', '')}"))


@node
class Const(_Node):
    """A constant term: an integer or a lower-case name."""

    value: int | str

    def __init__(self, value: int | str) -> None:
        self.value = value

    # (the terms of grounding, hashed and compared there most: written out, no key tuple built
    # by a call; the same results as Value's)
    def __eq__(self, other: object) -> bool:
        if other.__class__ is Const:
            return self.value == other.value  # type: ignore[attr-defined, no-any-return]
        return NotImplemented

    def __hash__(self) -> int:
        return hash((self.value,))

    def __str__(self) -> str:
        return str(self.value)


@node
class Var(_Node):
    """A variable term (capitalised name), grounded over a declared domain."""

    name: str

    def __init__(self, name: str) -> None:
        self.name = name

    def __eq__(self, other: object) -> bool:
        if other.__class__ is Var:
            return self.name == other.name  # type: ignore[attr-defined, no-any-return]
        return NotImplemented

    def __hash__(self) -> int:
        return hash((self.name,))

    def __str__(self) -> str:
        return self.name


Term = Const | Var


@node
class Atom(_Node):
    """A predicate applied to its argument terms (none for a propositional atom)."""

    pred: str
    args: tuple[Term, ...] = ()
    span: Span = _span()

    def __init__(self, pred: str, args: tuple[Term, ...] = (), span: Span = NO_SPAN) -> None:
        self.pred = pred
        self.args = args
        self.span = span

    @property
    def signature(self) -> str:
        return f"{self.pred}/{len(self.args)}"

    def variables(self) -> list[str]:
        return [a.name for a in self.args if isinstance(a, Var)]

    def __str__(self) -> str:
        if not self.args:
            return self.pred
        return f"{self.pred}({', '.join(str(a) for a in self.args)})"


@node
class Literal(_Node):
    """An atom or its negation (``~``)."""

    atom: Atom
    negated: bool = False
    span: Span = _span()

    def __init__(self, atom: Atom, negated: bool = False, span: Span = NO_SPAN) -> None:
        self.atom = atom
        self.negated = negated
        self.span = span

    def __str__(self) -> str:
        return ("~" if self.negated else "") + str(self.atom)


@node
class BodyElem(_Node):
    """A body element: plain ``l``, modal ``[O]l``/``[P]l``/``[F]l``, or negated modal ``~[O]l``."""

    literal: Literal
    modal: str | None = None  # "O" | "P" | "F"
    modal_negated: bool = False
    span: Span = _span()

    def __init__(self, literal: Literal, modal: str | None = None, modal_negated: bool = False,
                 span: Span = NO_SPAN) -> None:
        self.literal = literal
        self.modal = modal
        self.modal_negated = modal_negated
        self.span = span

    def __str__(self) -> str:
        if self.modal is None:
            return str(self.literal)
        return ("~" if self.modal_negated else "") + f"[{self.modal}]" + str(self.literal)


@node
class Annotation(_Node):
    """``@key value`` before a rule; ``quoted`` records whether the value was a string."""

    key: str
    value: str | None = None
    quoted: bool = False
    span: Span = _span()

    def __init__(self, key: str, value: str | None = None, quoted: bool = False,
                 span: Span = NO_SPAN) -> None:
        self.key = key
        self.value = value
        self.quoted = quoted
        self.span = span


# -- statements ------------------------------------------------------------------------------
@node
class Fact(_Node):
    """``>> literal``."""

    literal: Literal
    comment: str | None = None
    span: Span = _span()

    def __init__(self, literal: Literal, comment: str | None = None, span: Span = NO_SPAN) -> None:
        self.literal = literal
        self.comment = comment
        self.span = span


@node
class Rule(_Node):
    """``label: body ARROW [mode] head``; ``kind`` is strict | defeasible | defeater;
    ``mode`` is None | "O" | "P" | "F"; ``head`` has several literals for a ⊗ chain."""

    label: str
    kind: str
    body: tuple[BodyElem, ...]
    mode: str | None
    head: tuple[Literal, ...]
    annotations: tuple[Annotation, ...] = ()
    comment: str | None = None
    span: Span = _span()
    label_span: Span = _span()

    def __init__(self, label: str, kind: str, body: tuple[BodyElem, ...], mode: str | None,
                 head: tuple[Literal, ...], annotations: tuple[Annotation, ...] = (),
                 comment: str | None = None, span: Span = NO_SPAN,
                 label_span: Span | None = NO_SPAN) -> None:
        self.label = label
        self.kind = kind
        self.body = body
        self.mode = mode
        self.head = head
        self.annotations = annotations
        self.comment = comment
        self.span = span
        self.label_span = label_span  # type: ignore[assignment]

    def annotation(self, key: str) -> str | None:
        for a in self.annotations:
            if a.key == key:
                return a.value
        return None


@node
class Superiority(_Node):
    """``stronger > weaker`` (``weaker < stronger`` parses to the same value)."""

    stronger: str
    weaker: str
    comment: str | None = None
    span: Span = _span()
    stronger_span: Span = _span()
    weaker_span: Span = _span()

    def __init__(self, stronger: str, weaker: str, comment: str | None = None,
                 span: Span | None = NO_SPAN, stronger_span: Span = NO_SPAN,
                 weaker_span: Span = NO_SPAN) -> None:
        self.stronger = stronger
        self.weaker = weaker
        self.comment = comment
        self.span = span  # type: ignore[assignment]
        self.stronger_span = stronger_span
        self.weaker_span = weaker_span


_derived_span(Superiority, "span", lambda s: Span(
    s.stronger_span.path, s.stronger_span.line, min(s.stronger_span.col, s.weaker_span.col),
    max(s.stronger_span.end_col, s.weaker_span.end_col)))


_derived_span(Rule, "label_span",
              lambda r: Span(r.span.path, r.span.line, r.span.col, r.span.col + len(r.label)))


@node
class Conflict(_Node):
    """Literals declared pairwise incompatible (besides ``l`` vs ``~l``)."""

    literals: tuple[Literal, ...]
    comment: str | None = None
    span: Span = _span()

    def __init__(self, literals: tuple[Literal, ...], comment: str | None = None,
                 span: Span = NO_SPAN) -> None:
        self.literals = literals
        self.comment = comment
        self.span = span


@node
class Domain(_Node):
    """``domain name = lo..hi`` (``values`` is None, ``lo``/``hi`` set) or ``= {a, b, 1}``."""

    name: str
    values: tuple[Const, ...] | None = None
    lo: int | None = None
    hi: int | None = None
    comment: str | None = None
    span: Span = _span()

    def __init__(self, name: str, values: tuple[Const, ...] | None = None, lo: int | None = None,
                 hi: int | None = None, comment: str | None = None, span: Span = NO_SPAN) -> None:
        self.name = name
        self.values = values
        self.lo = lo
        self.hi = hi
        self.comment = comment
        self.span = span

    def members(self) -> tuple[Const, ...]:
        if self.values is not None:
            return self.values
        assert self.lo is not None and self.hi is not None
        return tuple(Const(i) for i in range(self.lo, self.hi + 1))


@node
class Signature(_Node):
    """``pred(dom1, dom2)``: the domain of each argument position."""

    pred: str
    domains: tuple[str, ...] = ()
    span: Span = _span()

    def __init__(self, pred: str, domains: tuple[str, ...] = (), span: Span = NO_SPAN) -> None:
        self.pred = pred
        self.domains = domains
        self.span = span

    @property
    def key(self) -> str:
        return f"{self.pred}/{len(self.domains)}"

    def __str__(self) -> str:
        return self.pred + (f"({', '.join(self.domains)})" if self.domains else "")


@node
class PredDecl(_Node):
    """``pred ...`` (``is_input`` False) or ``input ...`` (atoms supplied by perception)."""

    signatures: tuple[Signature, ...]
    is_input: bool = False
    comment: str | None = None
    span: Span = _span()

    def __init__(self, signatures: tuple[Signature, ...], is_input: bool = False,
                 comment: str | None = None, span: Span = NO_SPAN) -> None:
        self.signatures = signatures
        self.is_input = is_input
        self.comment = comment
        self.span = span


@node
class Include(_Node):
    """``include "other.ddl"``."""

    path: str
    comment: str | None = None
    span: Span = _span()

    def __init__(self, path: str, comment: str | None = None, span: Span = NO_SPAN) -> None:
        self.path = path
        self.comment = comment
        self.span = span


@node
class Comment(_Node):
    """A line holding only a comment (text includes the ``#``/``%`` marker)."""

    text: str
    span: Span = _span()

    def __init__(self, text: str, span: Span = NO_SPAN) -> None:
        self.text = text
        self.span = span


@node
class Blank(_Node):
    """One or more empty lines (the printer writes one)."""

    span: Span = _span()

    def __init__(self, span: Span = NO_SPAN) -> None:
        self.span = span


Statement = Fact | Rule | Superiority | Conflict | Domain | PredDecl | Include | Comment | Blank


# -- compact lines ----------------------------------------------------------------------------
# Most lines of a large lawset are rules, facts and superiorities in the printer's own layout
# ("r1: a, b => c", ">> a", "r1 > r2"): no arguments, no modal operator, single spaces.  The
# parser keeps such a line as one small record instead of its nodes (a rule, its spans, an
# atom, a literal and a body element per literal: about 800 bytes a rule); the grounder reads
# the record directly, and the nodes, spans included, are built from it only when someone reads
# ``Module.statements``.
_ARROW = {"strict": "->", "defeasible": "=>", "defeater": "~>"}


class PlainRule(tuple):  # type: ignore[type-arg]
    """The record of ``label: p1, p2 => [~]h``: the tuple ``(path, line, label, kind, neg, p1, p2,
    h)`` (one object per rule; ``preds`` are the body's predicates, then the head's; a rule
    without a body, ``label: => h``, has the head's only)."""

    __slots__ = ()

    path: str = property(itemgetter(0))  # type: ignore[assignment]
    line: int = property(itemgetter(1))  # type: ignore[assignment]
    label: str = property(itemgetter(2))  # type: ignore[assignment]
    kind: str = property(itemgetter(3))  # type: ignore[assignment]
    neg: bool = property(itemgetter(4))  # type: ignore[assignment]

    @property
    def preds(self) -> tuple[str, ...]:
        return self[5:]

    def __reduce__(self) -> tuple:  # type: ignore[type-arg]
        return PlainRule, (tuple(self),)

    def __repr__(self) -> str:
        return repr(self.full())

    def text(self) -> str:
        """The line itself (the printer's layout: ``printer.rule`` of :meth:`full`)."""
        preds = self.preds
        body = ", ".join(preds[:-1]) + " " if len(preds) > 1 else ""
        return f"{self.label}: {body}{_ARROW[self.kind]} {'~' if self.neg else ''}{preds[-1]}"

    @property
    def span(self) -> Span:
        return Span(self.path, self.line, 1, len(self.text()) + 1)

    @property
    def label_span(self) -> Span:
        return Span(self.path, self.line, 1, 1 + len(self.label))

    def resolve(self) -> object:
        """The rule's :class:`~ddlc.lang.theory.SourceRef` (``GRule.source`` of its ground rule)."""
        from ddlc.lang.theory import SourceRef

        return SourceRef(self.path, self.line, 1, self.text())

    def full(self) -> Rule:
        """The rule's nodes, spans as the parser gives them."""
        path, line = self.path, self.line
        body = []
        col = len(self.label) + 3
        for pred in self.preds[:-1]:
            span = Span(path, line, col, col + len(pred))
            body.append(BodyElem(Literal(Atom(pred, (), span), False, span), None, False, span))
            col += len(pred) + 2
        end = len(self.text()) + 1
        head = self.preds[-1]
        aspan = Span(path, line, end - len(head), end)
        lspan = Span(path, line, end - len(head) - 1, end) if self.neg else aspan
        lit = Literal(Atom(head, (), aspan), self.neg, lspan)
        span = Span(path, line, 1, end)
        return Rule(self.label, self.kind, tuple(body), None, (lit,), (), None, span, None)


class PlainFact(tuple):  # type: ignore[type-arg]
    """The record of ``>> [~]p``: the tuple ``(path, line, pred, neg)``."""

    __slots__ = ()

    path: str = property(itemgetter(0))  # type: ignore[assignment]
    line: int = property(itemgetter(1))  # type: ignore[assignment]
    pred: str = property(itemgetter(2))  # type: ignore[assignment]
    neg: bool = property(itemgetter(3))  # type: ignore[assignment]

    def __reduce__(self) -> tuple:  # type: ignore[type-arg]
        return PlainFact, (tuple(self),)

    def __repr__(self) -> str:
        return repr(self.full())

    def full(self) -> Fact:
        end = 4 + self.neg + len(self.pred)
        aspan = Span(self.path, self.line, 4 + self.neg, end)
        lspan = Span(self.path, self.line, 4, end) if self.neg else aspan
        return Fact(Literal(Atom(self.pred, (), aspan), self.neg, lspan), None,
                    Span(self.path, self.line, 1, end))


class PlainFacts(tuple):  # type: ignore[type-arg]
    """The record of a run of lines ``>> [~]p``, one after another: the tuple ``(path, line,
    preds, negs)``, ``line`` the first line's number, ``preds`` the predicates in order and
    ``negs`` one byte (1: ``~``) per predicate, or None when no line has ``~``.  One record per
    run, not one per line: most lines of a large lawset are facts."""

    __slots__ = ()

    path: str = property(itemgetter(0))  # type: ignore[assignment]
    line: int = property(itemgetter(1))  # type: ignore[assignment]
    preds: tuple[str, ...] = property(itemgetter(2))  # type: ignore[assignment]
    negs: bytes | None = property(itemgetter(3))  # type: ignore[assignment]

    def __reduce__(self) -> tuple:  # type: ignore[type-arg]
        return PlainFacts, (tuple(self),)

    def __repr__(self) -> str:
        return repr(self.full())

    def records(self) -> list[PlainFact]:
        """One :class:`PlainFact` per line."""
        path, line, preds, negs = self
        if negs is None:
            return [PlainFact((path, line + i, p, False)) for i, p in enumerate(preds)]
        return [PlainFact((path, line + i, p, n == 1))
                for i, (p, n) in enumerate(zip(preds, negs, strict=True))]

    def full(self) -> list[Fact]:
        """The facts' nodes, spans as the parser gives them."""
        return [f.full() for f in self.records()]


class PlainSup(tuple):  # type: ignore[type-arg]
    """The record of ``a > b``: the tuple ``(path, line, stronger, weaker)``; it reads as the
    :class:`Superiority` it stands for (names, spans), which :meth:`full` builds."""

    __slots__ = ()

    path: str = property(itemgetter(0))  # type: ignore[assignment]
    line: int = property(itemgetter(1))  # type: ignore[assignment]
    stronger: str = property(itemgetter(2))  # type: ignore[assignment]
    weaker: str = property(itemgetter(3))  # type: ignore[assignment]
    comment = None

    @property
    def stronger_span(self) -> Span:
        return Span(self[0], self[1], 1, 1 + len(self[2]))

    @property
    def weaker_span(self) -> Span:
        n = len(self[2]) + 4
        return Span(self[0], self[1], n, n + len(self[3]))

    @property
    def span(self) -> Span:
        return Span(self[0], self[1], 1, len(self[2]) + 4 + len(self[3]))

    def __reduce__(self) -> tuple:  # type: ignore[type-arg]
        return PlainSup, (tuple(self),)

    def __repr__(self) -> str:
        return repr(self.full())

    def full(self) -> Superiority:
        return Superiority(self[2], self[3], None, None, self.stronger_span, self.weaker_span)


class Compact(tuple):  # type: ignore[type-arg]
    """A module's statements while some are still records (:class:`PlainRule`, :class:`PlainFact`,
    :class:`PlainFacts`, :class:`PlainSup`)."""

    __slots__ = ()


_PLAIN = (PlainRule, PlainFact, PlainSup, PlainFacts)


@node
class Module(_Node):
    """One parsed file: its statements in order (annotations already attached to rules).

    The parser may store them as :class:`Compact` (records for plain lines); reading
    ``statements`` builds every node once and keeps them.  :func:`raw_statements` reads them
    without building (the grounder and the checker).
    """

    path: str
    statements: tuple[Statement, ...]

    def __init__(self, path: str, statements: tuple[Statement, ...]) -> None:
        self.path = path
        self.statements = statements

    def rules(self) -> list[Rule]:
        return [s for s in self.statements if isinstance(s, Rule)]


def _expanded(m: Module) -> tuple[Statement, ...]:
    v = _module_get(m, Module)
    if v.__class__ is Compact:
        out: list[Statement] = []
        for s in v:
            cls = s.__class__
            if cls is PlainFacts:
                out.extend(s.full())  # type: ignore[union-attr]
            else:
                out.append(s.full() if cls in _PLAIN else s)  # type: ignore[union-attr]
        v = tuple(out)
        _module_put(m, v)
    return v  # type: ignore[no-any-return]


_module_slot = Module.__dict__["statements"]
_module_get, _module_put = _module_slot.__get__, _module_slot.__set__
Module.statements = property(_expanded, _module_put, doc="the statements, every node built")  # type: ignore[assignment]


def raw_statements(m: Module) -> tuple[Statement | PlainRule | PlainFact | PlainFacts | PlainSup, ...]:
    """``m``'s statements as stored: plain lines may be :class:`PlainRule`, :class:`PlainFact`,
    :class:`PlainFacts` (a run of fact lines) or :class:`PlainSup` records."""
    return _module_get(m, Module)  # type: ignore[no-any-return]
