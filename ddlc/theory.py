"""The ground theory D = (F, R, >, C): the input of every reasoning engine.

Everything here is ground (no variables) and immutable.  Literals are identified by their
canonical text (``in_cell(4)``, ``~sign(red)``); the deontic sugar ``[F]`` has already been
desugared into ``[O]~``.  Engines index a :class:`Theory` once and reuse the index for every
call with a new set of facts.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from enum import Enum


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


@dataclass(frozen=True, slots=True, order=True)
class GLit:
    """A ground literal: an atom (canonical text, e.g. ``in_cell(4)``) or its negation."""

    atom: str
    neg: bool = False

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


@dataclass(frozen=True, slots=True)
class GBody:
    """A ground body element: ``a``, ``~a``, ``[O]a``, ``[P]~a``, ``~[O]a``, ``~[P]a``.

    ``modal`` is ``None`` (plain literal), ``"O"`` or ``"P"``; ``negated`` is the negation in
    front of the modal operator (``~[O]a``: proved by ``-d [O]a``) and is only set when
    ``modal`` is set.
    """

    lit: GLit
    modal: str | None = None
    negated: bool = False

    def __str__(self) -> str:
        if self.modal is None:
            return str(self.lit)
        return ("~" if self.negated else "") + f"[{self.modal}]" + str(self.lit)


@dataclass(frozen=True, slots=True)
class SourceRef:
    """Where a ground rule came from: file, line, column and the rule's source text."""

    path: str
    line: int
    col: int
    text: str


@dataclass(frozen=True, slots=True)
class GRule:
    """A ground rule.

    ``id`` is unique in the theory (``R5b[Y=3]`` for an instance of a schema, the label itself
    for a rule without variables); ``label`` is the schema's label, the name superiority and
    reports use.  ``head`` has one element unless the rule is a ``⊗`` compensation chain,
    which only ``[O]`` defeasible rules may carry.
    """

    id: str
    label: str
    kind: Kind
    mode: Mode
    body: tuple[GBody, ...]
    head: tuple[GLit, ...]
    source: SourceRef | None = field(default=None, compare=False)
    annotations: tuple[tuple[str, str], ...] = field(default=(), compare=False)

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


@dataclass(frozen=True)
class Theory:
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
