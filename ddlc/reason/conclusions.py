"""What a reasoning engine returns: tagged conclusions, the rules behind them, violations.

Both engines produce a :class:`Conclusions`; everything downstream (compiler, planner,
rescorer, CLI) reads only this value.  Literal keys are the text form used in the CLI:
``cube``, ``~in_cell(4)``, ``[O]~in_cell(4)``, ``[P]in_cell(4)``.  Plain literals carry the
tags ``+D -D +d -d``; modal ones ``+d -d``.  A literal with neither ``+d`` nor ``-d`` is
undecided.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import field
from typing import Any, Protocol, runtime_checkable

from ddlc.lang.theory import GBody, GLit, GRule, Theory
from ddlc.lang.values import Value, assign, value

SCHEMA = "ddlc.conclusions/1"
PLAIN_TAGS = ("+D", "-D", "+d", "-d")
MODAL_TAGS = ("+d", "-d")
#: rows per block of the generic writer (:meth:`Conclusions.rows` of an engine without arrays)
BLOCK = 8192


@value(frozen=True)
class Semantics(Value):
    """The proof-theoretic options of section 2.1 of ddl-semantics.md."""

    ambiguity: str = "blocking"  # "blocking" | "propagation"
    team_defeat: bool = True
    well_founded: bool = False

    def __init__(self, ambiguity: str = "blocking", team_defeat: bool = True,
                 well_founded: bool = False) -> None:
        if ambiguity not in ("blocking", "propagation"):
            raise ValueError(f"ambiguity must be 'blocking' or 'propagation', not {ambiguity!r}")
        assign(self, ambiguity=ambiguity, team_defeat=team_defeat, well_founded=well_founded)

    def to_json(self) -> dict[str, Any]:
        return {
            "ambiguity": self.ambiguity,
            "team_defeat": self.team_defeat,
            "well_founded": self.well_founded,
        }


def key(lit: GLit, modal: str | None = None) -> str:
    """The text key of a plain (``modal=None``) or modal (``"O"``/``"P"``) literal."""
    return (f"[{modal}]" if modal else "") + str(lit)


@value(frozen=True)
class Violation(Value):
    """An obligation in force and violated: ``+d [O]c`` and ``+d ~c``.

    ``status`` is ``compensated`` (the next element of the chain is in force and fulfilled),
    ``pending`` (the compensation is in force, not yet fulfilled) or ``terminal`` (no
    compensation: the last element of a chain, or an obligation outside any chain).
    """

    literal: str
    rule: str | None
    index: int
    compensation: str | None
    status: str

    def __init__(self, literal: str, rule: str | None, index: int, compensation: str | None,
                 status: str) -> None:
        assign(self, literal=literal, rule=rule, index=index, compensation=compensation,
               status=status)

    def to_json(self) -> dict[str, Any]:
        return {
            "literal": self.literal,
            "rule": self.rule,
            "index": self.index,
            "compensation": self.compensation,
            "status": self.status,
        }


@value(hashable=False)
class Conclusions(Value):
    """The conclusions of one reasoning call.

    ``proved`` maps a literal key to the set of tags proved for it; ``rules`` maps
    ``(tag, key)`` to the label of the rule that established a positive conclusion (absent for
    facts and for negative tags).  Both are read-only mappings: a plain dict, or (native
    engine) a view over the engine's arrays that builds text keys only when iterated.
    """

    engine: str
    semantics: Semantics
    theory: Theory
    proved: Mapping[str, frozenset[str]]
    rules: Mapping[tuple[str, str], str] = field(default_factory=dict)
    explainer: Callable[[Conclusions, str], Any] | None = None
    _violations: tuple[Violation, ...] | None = None

    def __init__(self, engine: str, semantics: Semantics, theory: Theory,
                 proved: Mapping[str, frozenset[str]],
                 rules: Mapping[tuple[str, str], str] | None = None,
                 explainer: Callable[[Conclusions, str], Any] | None = None,
                 _violations: tuple[Violation, ...] | None = None) -> None:
        self.engine = engine
        self.semantics = semantics
        self.theory = theory
        self.proved = proved
        self.rules = {} if rules is None else rules
        self.explainer = explainer
        self._violations = _violations

    # -- queries -------------------------------------------------------------------------
    def tags(self, literal: str) -> set[str]:
        """The proved tags of a literal given in text form (``[O]~in_cell(4)``)."""
        return set(self.proved.get(normalise_key(literal), ()))

    def holds(self, literal: str, tag: str = "+d") -> bool:
        return tag in self.proved.get(normalise_key(literal), ())

    def rule_for(self, literal: str, tag: str = "+d") -> str | None:
        return self.rules.get((tag, normalise_key(literal)))

    def _modal(self, modal: str) -> list[GLit]:
        prefix = f"[{modal}]"
        return sorted(
            GLit.of(k[len(prefix):])
            for k, tags in self.proved.items()
            if k.startswith(prefix) and "+d" in tags
        )

    def obligations(self) -> list[GLit]:
        """Every q with ``+d [O]q``."""
        return self._modal("O")

    def permissions(self) -> list[GLit]:
        """Every q with ``+d [P]q`` (strong permission)."""
        return self._modal("P")

    def prohibitions(self) -> list[GLit]:
        """Every literal q that is forbidden, i.e. ``+d [O]~q`` (``[O]~in_cell(4)`` → ``in_cell(4)``)."""
        return [o.complement() for o in self.obligations()]

    def violations(self) -> tuple[Violation, ...]:
        if self._violations is None:
            self._violations = compute_violations(self.theory, self.proved)
        return self._violations

    def explain(self, literal: str) -> Any:
        if self.explainer is None:
            raise RuntimeError(f"engine {self.engine!r} has no explainer")
        return self.explainer(self, normalise_key(literal))

    # -- output --------------------------------------------------------------------------
    def lines(self, undecided: bool = False, modal: str = "all") -> list[str]:
        """SPINdle-style lines ``+d [O]~in_cell(4)`` for every atom, both polarities, each mode.

        ``modal="reachable"`` leaves out the ``[O]``/``[P]`` keys of atoms that no rule with a
        mode has in its head (a theory without such rules gets no modal lines, as SPINdle
        writes them).  The list of :meth:`text`'s lines.
        """
        return [ln for block in self.text(undecided, modal) for ln in block.split("\n")[:-1]]

    def text(self, undecided: bool = False, modal: str = "all", refuted: bool = True) -> Iterator[str]:
        """The lines of :meth:`lines`, each ending in a newline, as blocks of text (what
        ``ddlc reason`` writes, never holding every line); ``refuted=False`` leaves out the
        ``-D``/``-d`` lines.  An engine whose ``proved`` is a :class:`LineWriter` writes them
        from its own arrays (the native engine); the lines are the same."""
        only = self._reached(modal)
        if isinstance(self.proved, LineWriter):
            return self.proved.text_blocks(undecided, only, refuted)
        return ("".join(f"{t} {k}\n" for t, k, _ in rows)
                for rows in self._row_blocks(undecided, only, refuted, False))

    def rows(self, undecided: bool = False, modal: str = "all",
             refuted: bool = True) -> Iterator[list[tuple[str, str, str | None]]]:
        """``(tag, key, rule)`` for every line of :meth:`text`, in blocks: the label of the rule
        behind a ``+D``/``+d`` conclusion (``rules``), None for a fact and every other tag."""
        only = self._reached(modal)
        if isinstance(self.proved, LineWriter):
            return self.proved.row_blocks(undecided, only, refuted)
        return self._row_blocks(undecided, only, refuted, True)

    def _row_blocks(self, undecided: bool, only: frozenset[str] | None, refuted: bool,
                    rules: bool) -> Iterator[list[tuple[str, str, str | None]]]:
        """The generic key walk behind :meth:`text` and :meth:`rows` (from ``proved`` and ``rules``)."""
        out: list[tuple[str, str, str | None]] = []
        rule = self.rules.get if rules else (lambda tk: None)
        for k, tags in self._keys(only):
            out += [(t, k, rule((t, k))) for t in (MODAL_TAGS if k[:1] == "[" else PLAIN_TAGS)
                    if t in tags and (refuted or t[0] != "-")]
            if undecided and "+d" not in tags and "-d" not in tags:
                out.append(("?d", k, rule(("?d", k))))
            if len(out) >= BLOCK:
                yield out
                out = []
        if out:
            yield out

    def _reached(self, modal: str) -> frozenset[str] | None:
        """The atoms whose modal keys are written (``None``: all), for ``modal``."""
        if modal not in ("all", "reachable"):
            raise ValueError(f"modal must be 'all' or 'reachable', not {modal!r}")
        return modal_atoms(self.theory) if modal == "reachable" else None

    def _keys(self, only: frozenset[str] | None) -> Iterator[tuple[str, frozenset[str]]]:
        """Every key in print order with its tags, modal keys of atoms outside ``only`` left out."""
        for k in all_keys(self.theory):
            if only is None or k[:1] != "[" or k[3:].lstrip("~") in only:
                yield k, self.proved.get(k, frozenset())

    def to_json(self, modal: str = "all") -> dict[str, Any]:
        """The JSON document of ``ddlc reason --json`` (``modal`` as in :meth:`lines`)."""
        doc = self.json_frame()
        doc["conclusions"] = [{"tag": t, "literal": k, "rule": r}
                              for rows in self.rows(False, modal) for t, k, r in rows]
        return doc

    def json_frame(self) -> dict[str, Any]:
        """The document of :meth:`to_json` with an empty ``conclusions`` list (a writer that
        streams the conclusions fills it in)."""
        return {
            "schema": SCHEMA,
            "engine": self.engine,
            "semantics": self.semantics.to_json(),
            "conclusions": [],
            "violations": [v.to_json() for v in self.violations()],
        }

    # -- what-if ---------------------------------------------------------------------------
    def diff(self, other: Conclusions, tags: tuple[str, ...] = ("+D", "+d")) -> Any:
        """What changes from these conclusions to ``other`` (same theory): a
        :class:`~ddlc.reason.whatif.Diff` of the ``tags`` gained and lost, each with its rule."""
        from ddlc.reason.whatif import diff

        return diff(self, other, tags)


@runtime_checkable
class LineWriter(Protocol):
    """A ``proved`` mapping that writes the blocks of ``Conclusions.text()`` and
    ``Conclusions.rows()`` itself (from engine arrays)."""

    def text_blocks(self, undecided: bool, modal_atoms: frozenset[str] | None,
                    refuted: bool) -> Iterator[str]: ...

    def row_blocks(self, undecided: bool, modal_atoms: frozenset[str] | None,
                   refuted: bool) -> Iterator[list[tuple[str, str, str | None]]]: ...


def modal_atoms(theory: Theory) -> frozenset[str]:
    """The atoms some rule with a mode ([O] or [P]) has in its head."""
    return frozenset(h.atom for r in theory.rules if r.mode is not None for h in r.head)


def normalise_key(text: str) -> str:
    """Canonical key for user text: strips spaces, maps ``¬``/``-`` to ``~`` and ``[F]q`` to ``[O]~q``."""
    t = "".join(text.split())
    t = t.replace("¬", "~")
    if t.startswith("-"):
        t = "~" + t[1:]
    t = t.replace("[-", "[~")
    t = t.replace("]-", "]~")
    if t.startswith("[F]"):
        rest = t[3:]
        t = "[O]" + (rest[1:] if rest.startswith("~") else "~" + rest)
    return t


def all_keys(theory: Theory) -> list[str]:
    """Every key the CLI reports on: each atom and its complement, plain, [O] and [P]."""
    keys: list[str] = []
    for atom in theory.atoms():
        for neg in (False, True):
            lit = GLit(atom, neg)
            keys.append(key(lit))
    for modal in ("O", "P"):
        for atom in theory.atoms():
            for neg in (False, True):
                keys.append(key(GLit(atom, neg), modal))
    return keys


def unknown_fact_tags(facts: Iterable[GLit]) -> dict[str, frozenset[str]]:
    """The tags of facts over atoms the theory never mentions (both engines use this).

    Such a fact ``x`` is ``+D``/``+d``; its complement is ``-D``/``-d`` (no rule concludes it and
    ``x`` is ``+D``) unless it is a fact too; every ``[O]``/``[P]`` key of the atom is ``-d``
    (no rule has a mode for it).  So ``tags("~x")`` and ``tags("[O]x")`` are decided.
    """
    plus, minus, modal = frozenset({"+D", "+d"}), frozenset({"-D", "-d"}), frozenset({"-d"})
    given = set(facts)
    out: dict[str, frozenset[str]] = {}
    for f in given:
        for lit in (f, f.complement()):
            out[key(lit)] = plus if lit in given else minus
            out[key(lit, "O")] = modal
            out[key(lit, "P")] = modal
    return out


def body_element_holds(b: GBody, proved: dict[str, frozenset[str]]) -> bool:
    """Whether a ground body element is proved (applicable side) under the given tags."""
    if b.modal is None:
        return "+d" in proved.get(key(b.lit), ())
    tags = proved.get(key(b.lit, b.modal), ())
    return ("-d" in tags) if b.negated else ("+d" in tags)


def compute_violations(theory: Theory, proved: dict[str, frozenset[str]]) -> tuple[Violation, ...]:
    """Violations, compensations and terminal violations, from the final tags (engine-agnostic)."""

    def pd(k: str) -> bool:
        return "+d" in proved.get(k, ())

    out: list[Violation] = []
    # +d [O]c needs a rule with mode O for c: only the atoms such rules head (sorted, as atoms())
    for atom in sorted({h.atom for r in theory.rules if r.mode == "O" for h in r.head}):
        for neg in (False, True):
            c = GLit(atom, neg)
            if not (pd(key(c, "O")) and pd(key(c.complement()))):
                continue
            found = False
            for r in _chain_rules(theory.rules, c):
                i = r.head.index(c)
                if not all(body_element_holds(b, proved) for b in r.body):
                    continue
                if not all(
                    pd(key(h, "O")) and pd(key(h.complement())) for h in r.head[:i]
                ):
                    continue
                found = True
                if i + 1 < len(r.head):
                    nxt = r.head[i + 1]
                    if pd(key(nxt, "O")):
                        status = "compensated" if pd(key(nxt)) else "pending"
                    else:
                        status = "terminal"
                    out.append(Violation(str(c), r.label, i + 1, str(nxt), status))
                else:
                    out.append(Violation(str(c), r.label, i + 1, None, "terminal"))
            if not found:
                out.append(Violation(str(c), None, 1, None, "terminal"))
    # one record per (literal, rule, index)
    return tuple(dict.fromkeys(out))


def _chain_rules(rules: Iterable[GRule], c: GLit) -> list[GRule]:
    return [r for r in rules if r.mode == "O" and r.kind.value == "defeasible" and c in r.head]
