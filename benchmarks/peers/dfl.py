"""A ground ddlc theory as SPINdle's DFL text, and which benchmark rows SPINdle can run.

DFL (SPINdle 2.2.x, ``DflTheoryParser2``) is one statement a line: ``>> a`` a fact,
``r1: a, b -> c`` strict, ``=>`` defeasible, ``~>`` defeater, ``r1 > r2`` superiority,
``-a`` negation, ``#`` a comment.  The benchmark families use only these (no modes, no
compensation chains, no extra conflicts), so the writer refuses anything else rather than
guess a translation.

Semantics: SPINdle's default reasoner (version 2) is ambiguity blocking with team defeat;
``--reasoner.ambiguityPropagation`` and ``--reasoner.wellFoundedSemantics`` switch those on.
It has no option without team defeat, so that row is not comparable.
"""

from __future__ import annotations

import re

from ddlc.lang.theory import GLit, Theory

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def _lit(x: GLit) -> str:
    if not _NAME.match(x.atom):
        raise ValueError(f"atom {x.atom!r} is not a plain DFL literal name")
    return ("-" if x.neg else "") + x.atom


def _label(rid: str) -> str:
    if not _NAME.match(rid):
        raise ValueError(f"rule id {rid!r} is not a plain DFL rule label")
    return rid


def theory(t: Theory) -> str:
    """``t`` as DFL text; ValueError for what DFL cannot say the same way (modes, chains)."""
    if t.conflicts:
        raise ValueError("conflict declarations have no DFL counterpart here")
    out = [f">> {_lit(f)}" for f in t.facts]
    for r in t.rules:
        if r.mode is not None or len(r.head) != 1:
            raise ValueError(f"rule {r.id}: modal rules and chains are not written as DFL")
        if any(b.modal is not None for b in r.body):
            raise ValueError(f"rule {r.id}: modal body literals are not written as DFL")
        body = ", ".join(_lit(b.lit) for b in r.body)
        out.append(f"{_label(r.id)}: {body} {r.kind.arrow} {_lit(r.head[0])}".replace(":  ", ": "))
    out += [f"{_label(a)} > {_label(b)}" for a, b in t.superiority]
    return "\n".join(out) + "\n"


def options(sem: dict) -> dict[str, str] | None:
    """SPINdle's configuration for a benchmark row's semantics, or None if it has none."""
    if not sem.get("team_defeat", True):
        return None
    opts = {}
    if sem.get("ambiguity", "blocking") == "propagation":
        opts["reasoner.ambiguityPropagation"] = "true"
    if sem.get("well_founded"):
        opts["reasoner.wellFoundedSemantics"] = "true"
    return opts


def to_ddlc_key(literal: str) -> str:
    """SPINdle's printed literal (``-a0``) as ddlc's conclusion key (``~a0``)."""
    return "~" + literal[1:] if literal.startswith("-") else literal
