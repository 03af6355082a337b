"""A ground ddlc theory as SPINdle's DFL text, and which benchmark rows SPINdle can run.

The DFL writer is ``ddlc.lang.dfl`` (also behind ``ddlc convert``); it refuses what DFL
cannot say the same way (conflicts, compensation chains, ``~[O]a``) rather than guess a
translation.  The benchmark families use none of these.

Semantics: SPINdle's default reasoner (version 2) is ambiguity blocking with team defeat;
``--reasoner.ambiguityPropagation`` and ``--reasoner.wellFoundedSemantics`` switch those on.
It has no option without team defeat, so that row is not comparable.
"""

from __future__ import annotations

import re

from ddlc.lang.dfl import theory_to_dfl
from ddlc.lang.theory import Theory

_PLAIN = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def theory(t: Theory) -> str:
    """``t`` as DFL text (``ddlc.lang.dfl.theory_to_dfl``, the one writer); ValueError for
    what DFL cannot say the same way.  Compared with SPINdle is plain defeasible logic only:
    modal rules and atoms with arguments are refused here (SPINdle's modal logic and predicate
    literals are not the semantics the benchmark checks)."""
    for r in t.rules:
        if r.mode is not None or any(b.modal is not None for b in r.body):
            raise ValueError(f"rule {r.id}: modal rules are not compared with SPINdle")
    atoms = {f.atom for f in t.facts} | {h.atom for r in t.rules for h in r.head} | {
        b.lit.atom for r in t.rules for b in r.body}
    bad = sorted(a for a in atoms if not _PLAIN.match(a))
    if bad:
        raise ValueError(f"atom {bad[0]!r} is not a plain DFL literal name")
    return theory_to_dfl(t)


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
