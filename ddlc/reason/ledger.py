"""The runtime ledger: which rules support each conclusion in force (for logging and audit).

An engine records one prover per conclusion (``Conclusions.rule_for``); when several rules
support the same conclusion (R2 and R10 both give ``[O]~in_cell(4)``) the choice is the
engine's.  :func:`supporters` lists every rule that is applicable for a ``+d`` conclusion, so a
planner can log one ledger entry per supporting rule (:func:`ledger_entries`) and the audit can
credit each rule.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any


def supporters(conclusions: Any) -> dict[str, frozenset[str]]:
    """Every ``+d`` key (``[O]~in_cell(4)``, ``sign(green)``) -> labels of the rules for it that
    are applicable (body proved; for a ``⊗`` chain element, every earlier element in force and
    violated), plus the engine's recorded prover.  Facts have no supporters."""
    from ddlc.reason.conclusions import body_element_holds, key

    proved = conclusions.proved
    support: dict[str, set[str]] = defaultdict(set)
    for (tag, k), label in conclusions.rules.items():
        if tag in ("+d", "+D") and label:
            support[k].add(label)
    for r in conclusions.theory.rules:
        if r.kind.value == "defeater":
            continue
        if not all(body_element_holds(b, proved) for b in r.body):
            continue
        for h in r.head:
            k = key(h, r.mode)
            if "+d" in proved.get(k, ()):
                support[k].add(r.label)
            # a chain element is reached only when every earlier one is in force and violated
            if not ("+d" in proved.get(key(h, "O"), ()) and "+d" in proved.get(key(h.complement()), ())):
                break
    return {k: frozenset(support.get(k, ())) for k, tags in proved.items() if "+d" in tags}


def ledger_entries(conclusions: Any, plain: bool = True) -> list[tuple[str, str | None]]:
    """``(literal, rule)`` for every ``+d`` modal conclusion and each rule supporting it, sorted;
    with ``plain`` also derived plain literals that a rule proved (``sign(green)``, R7).

    A strong permission ``[P]q`` that only follows from ``[O]q`` in force is left out.
    """
    proved = conclusions.proved
    out: list[tuple[str, str | None]] = []
    for k, labels in sorted(supporters(conclusions).items()):
        if k.startswith("[P]") and "+d" in proved.get("[O]" + k[3:], ()):
            continue
        if k.startswith("[") and not labels:
            out.append((k, None))
        elif k.startswith("[") or (plain and labels):
            out.extend((k, r) for r in sorted(labels))
    return out


__all__ = ["ledger_entries", "supporters"]
