"""The abstract syntax of a lawset: dataclasses that keep their source spans.

Nodes are values: hashable, compared by content, never changed after construction (treat them
as immutable; they are not ``frozen`` because a frozen dataclass costs three times as much to
build, and the front end builds millions of them for a large lawset).

Spans are excluded from equality, so ``parse(print(ast)) == ast`` compares meaning and
layout (statements, comments, blank lines), not positions.  Nothing here is ground: rules are
schemas whose variables the grounder instantiates over declared domains.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(slots=True, unsafe_hash=True)
class Span:
    """A region of a source file; lines and columns are 1-based, ``end_col`` exclusive."""

    path: str
    line: int
    col: int
    end_col: int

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


@dataclass(slots=True, unsafe_hash=True)
class Const:
    """A constant term: an integer or a lower-case name."""

    value: int | str

    def __str__(self) -> str:
        return str(self.value)


@dataclass(slots=True, unsafe_hash=True)
class Var:
    """A variable term (capitalised name), grounded over a declared domain."""

    name: str

    def __str__(self) -> str:
        return self.name


Term = Const | Var


@dataclass(slots=True, unsafe_hash=True)
class Atom:
    pred: str
    args: tuple[Term, ...] = ()
    span: Span = _span()

    @property
    def signature(self) -> str:
        return f"{self.pred}/{len(self.args)}"

    def variables(self) -> list[str]:
        return [a.name for a in self.args if isinstance(a, Var)]

    def __str__(self) -> str:
        if not self.args:
            return self.pred
        return f"{self.pred}({', '.join(str(a) for a in self.args)})"


@dataclass(slots=True, unsafe_hash=True)
class Literal:
    atom: Atom
    negated: bool = False
    span: Span = _span()

    def __str__(self) -> str:
        return ("~" if self.negated else "") + str(self.atom)


@dataclass(slots=True, unsafe_hash=True)
class BodyElem:
    """A body element: plain ``l``, modal ``[O]l``/``[P]l``/``[F]l``, or negated modal ``~[O]l``."""

    literal: Literal
    modal: str | None = None  # "O" | "P" | "F"
    modal_negated: bool = False
    span: Span = _span()

    def __str__(self) -> str:
        if self.modal is None:
            return str(self.literal)
        return ("~" if self.modal_negated else "") + f"[{self.modal}]" + str(self.literal)


@dataclass(slots=True, unsafe_hash=True)
class Annotation:
    """``@key value`` before a rule; ``quoted`` records whether the value was a string."""

    key: str
    value: str | None = None
    quoted: bool = False
    span: Span = _span()


# -- statements ------------------------------------------------------------------------------
@dataclass(slots=True, unsafe_hash=True)
class Fact:
    literal: Literal
    comment: str | None = None
    span: Span = _span()


@dataclass(slots=True, unsafe_hash=True)
class Rule:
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

    def annotation(self, key: str) -> str | None:
        for a in self.annotations:
            if a.key == key:
                return a.value
        return None


@dataclass(slots=True, unsafe_hash=True)
class Superiority:
    """``stronger > weaker`` (``weaker < stronger`` parses to the same value)."""

    stronger: str
    weaker: str
    comment: str | None = None
    span: Span = _span()
    stronger_span: Span = _span()
    weaker_span: Span = _span()


_derived_span(Superiority, "span", lambda s: Span(
    s.stronger_span.path, s.stronger_span.line, min(s.stronger_span.col, s.weaker_span.col),
    max(s.stronger_span.end_col, s.weaker_span.end_col)))


_derived_span(Rule, "label_span",
              lambda r: Span(r.span.path, r.span.line, r.span.col, r.span.col + len(r.label)))


@dataclass(slots=True, unsafe_hash=True)
class Conflict:
    """Literals declared pairwise incompatible (besides ``l`` vs ``~l``)."""

    literals: tuple[Literal, ...]
    comment: str | None = None
    span: Span = _span()


@dataclass(slots=True, unsafe_hash=True)
class Domain:
    """``domain name = lo..hi`` (``values`` is None, ``lo``/``hi`` set) or ``= {a, b, 1}``."""

    name: str
    values: tuple[Const, ...] | None = None
    lo: int | None = None
    hi: int | None = None
    comment: str | None = None
    span: Span = _span()

    def members(self) -> tuple[Const, ...]:
        if self.values is not None:
            return self.values
        assert self.lo is not None and self.hi is not None
        return tuple(Const(i) for i in range(self.lo, self.hi + 1))


@dataclass(slots=True, unsafe_hash=True)
class Signature:
    """``pred(dom1, dom2)``: the domain of each argument position."""

    pred: str
    domains: tuple[str, ...] = ()
    span: Span = _span()

    @property
    def key(self) -> str:
        return f"{self.pred}/{len(self.domains)}"

    def __str__(self) -> str:
        return self.pred + (f"({', '.join(self.domains)})" if self.domains else "")


@dataclass(slots=True, unsafe_hash=True)
class PredDecl:
    """``pred ...`` (``is_input`` False) or ``input ...`` (atoms supplied by perception)."""

    signatures: tuple[Signature, ...]
    is_input: bool = False
    comment: str | None = None
    span: Span = _span()


@dataclass(slots=True, unsafe_hash=True)
class Include:
    path: str
    comment: str | None = None
    span: Span = _span()


@dataclass(slots=True, unsafe_hash=True)
class Comment:
    """A line holding only a comment (text includes the ``#``/``%`` marker)."""

    text: str
    span: Span = _span()


@dataclass(slots=True, unsafe_hash=True)
class Blank:
    """One or more empty lines (the printer writes one)."""

    span: Span = _span()


Statement = Fact | Rule | Superiority | Conflict | Domain | PredDecl | Include | Comment | Blank


@dataclass(slots=True, unsafe_hash=True)
class Module:
    """One parsed file: its statements in order (annotations already attached to rules)."""

    path: str
    statements: tuple[Statement, ...]

    def rules(self) -> list[Rule]:
        return [s for s in self.statements if isinstance(s, Rule)]
