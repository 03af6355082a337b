"""What lowering reads of a theory and its conclusions: each constraint's :class:`Provenance`
(conclusion, rule, DDL text, legal text), the theory's modal keys and rule texts indexed once
(:func:`theory_index`), and the obligations and permissions in one pass (:func:`deontic`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ddlc.lang.theory import GLit, Theory
from ddlc.reason.conclusions import Conclusions, all_keys


@dataclass(frozen=True)
class Provenance:
    """Where a constraint comes from: the conclusion, the rule label, DDL text and legal text."""

    conclusion: str
    rule: str | None = None
    text: str | None = None
    legal: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {"conclusion": self.conclusion, "rule": self.rule, "text": self.text,
                "legal": self.legal}


_THEORY_CACHE: dict[int, TheoryIndex] = {}


@dataclass
class TheoryIndex:
    """What lowering needs of a theory, built once: its modal keys and its rule texts."""

    theory: Theory
    n_keys: int
    modal: dict[str, tuple[int, str, GLit]]  # key -> (rank in GLit order, "O"|"P", literal)
    texts: dict[str, tuple[str | None, str | None]]
    prov: dict[tuple[str, str | None], Provenance]


def theory_index(theory: Theory) -> TheoryIndex:
    hit = _THEORY_CACHE.get(id(theory))
    if hit is not None and hit.theory is theory:
        return hit
    keys = all_keys(theory)
    lits = sorted((GLit.of(k[3:]), k) for k in keys if k[:1] == "[")
    modal = {k: (i, k[1], lit) for i, (lit, k) in enumerate(lits)}
    texts: dict[str, tuple[str | None, str | None]] = {}
    for r in theory.rules:
        entry = (r.source.text if r.source else str(r), r.annotation("source"))
        texts.setdefault(r.label, entry)
        texts.setdefault(r.id, entry)
    idx = TheoryIndex(theory, len(keys), modal, texts, {})
    if len(_THEORY_CACHE) > 64:
        _THEORY_CACHE.clear()
    _THEORY_CACHE[id(theory)] = idx
    return idx


def provenance(c: Conclusions, conclusion: str, idx: TheoryIndex | None = None) -> Provenance:
    # ``conclusion`` is already a canonical key, so the documented ``rules`` map is read
    # directly (``rule_for`` would re-normalise the text).
    idx = idx or theory_index(c.theory)
    rule = c.rules.get(("+d", conclusion))
    p = idx.prov.get((conclusion, rule))
    if p is None:
        text, legal = idx.texts.get(rule, (None, None)) if rule is not None else (None, None)
        p = idx.prov[(conclusion, rule)] = Provenance(conclusion, rule, text, legal)
    return p


def deontic(c: Conclusions, idx: TheoryIndex | None = None) -> tuple[list[GLit], list[GLit]]:
    """``(c.obligations(), c.permissions())`` in one pass over the documented ``proved`` map,
    with the literals of the theory's modal keys parsed once (the two query methods each scan
    and parse every key; lowering must stay well under a millisecond).
    """
    idx = idx or theory_index(c.theory)
    mm = idx.modal
    obl: list[tuple[int, GLit]] = []
    per: list[tuple[int, GLit]] = []
    for k in [k for k, t in c.proved.items() if "+d" in t and k[:1] == "["]:
        hit = mm.get(k)
        if hit is None:  # not a key of all_keys(theory): parse it (never for a sound engine)
            if k[1:3] not in ("O]", "P]"):
                continue
            hit = (len(mm), k[1], GLit.of(k[3:]))
        (obl if hit[1] == "O" else per).append((hit[0], hit[2]))
    obl.sort()
    per.sort()
    return [lit for _, lit in obl], [lit for _, lit in per]
