"""What-if at the logic level: which conclusions change when the facts of a decision change.

:func:`diff` compares two :class:`~ddlc.reason.conclusions.Conclusions` of one theory (it is
``Conclusions.diff``): every ``(tag, literal)`` gained or lost, each with the rule behind it (the
rule of the side that proves it; none for facts and refuted tags).  :func:`whatif` reasons once
on the base facts and once on the changed ones.

Incremental.  The native engine propagates everything that holds whatever the facts are once,
when the reasoner is built; a call starts from that baseline and patches in only its own facts
(``NativeEngine._make_facts``), so a changed fact set costs one patched call, not a re-reasoning
of the theory.  :func:`whatif` keeps the base conclusions of the last base fact set on the
reasoner, so a series of changes to one situation reasons the base once.
``benchmarks/bench_whatif.py`` measures this against a full re-reason (a fresh engine per call).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ddlc.errors import DdlcError
from ddlc.lang.theory import GLit

SCHEMA = "ddlc.whatif/1"
#: Tags a diff reports by default (what ``ddlc reason`` prints); ``ALL_TAGS`` adds the refuted ones.
POSITIVE_TAGS = ("+D", "+d")
ALL_TAGS = ("+D", "-D", "+d", "-d")


@dataclass(frozen=True, slots=True)
class Change:
    """One conclusion gained or lost: ``+d [O]~in_cell(4)`` by ``R2``."""

    tag: str
    literal: str
    rule: str | None

    def to_json(self) -> dict[str, Any]:
        return {"tag": self.tag, "literal": self.literal, "rule": self.rule}

    def __str__(self) -> str:
        return f"{self.tag} {self.literal}" + (f" ({self.rule})" if self.rule else "")


@dataclass(frozen=True, slots=True)
class Diff:
    """What changes from one set of conclusions to another (each list in the key order of
    ``Conclusions.lines``: plain, then ``[O]``, then ``[P]``)."""

    gained: tuple[Change, ...]
    lost: tuple[Change, ...]

    def __bool__(self) -> bool:
        return bool(self.gained or self.lost)

    def rows(self) -> list[list[str]]:
        """``[change, tag, literal, rule]`` rows, gained first."""
        return ([["gained", c.tag, c.literal, c.rule or ""] for c in self.gained]
                + [["lost", c.tag, c.literal, c.rule or ""] for c in self.lost])

    def to_json(self) -> dict[str, Any]:
        return {"gained": [c.to_json() for c in self.gained], "lost": [c.to_json() for c in self.lost]}


def _rank(k: str) -> tuple[int, str, bool]:
    """The place of a key in ``conclusions.all_keys`` order: plain, ``[O]``, ``[P]``; by atom;
    the positive literal first."""
    mode = 1 if k.startswith("[O]") else 2 if k.startswith("[P]") else 0
    lit = k[3:] if mode else k
    return (mode, lit.lstrip("~"), lit.startswith("~"))


def diff(before: Any, after: Any, tags: Sequence[str] = POSITIVE_TAGS) -> Diff:
    """The conclusions of ``after`` not in ``before`` (gained) and those of ``before`` not in
    ``after`` (lost), restricted to ``tags``; each with the rule of the side that proves it."""
    bad = set(tags) - set(ALL_TAGS)
    if bad:
        raise DdlcError(f"unknown tags {sorted(bad)}: expected some of {', '.join(ALL_TAGS)}")
    want = frozenset(tags)
    changed = _native_changed(before.proved, after.proved)
    if changed is not None:  # the native engine: compare slot codes, decode only what differs
        a = {k: ta for k, ta, _ in changed}
        b = {k: tb for k, _, tb in changed}
    else:
        a, b = _plain(before.proved), _plain(after.proved)
    gained = _one_side(b, a, want, after.rules)
    lost = _one_side(a, b, want, before.rules)
    return Diff(tuple(gained), tuple(lost))


_SIGN = {0: (), 1: ("+",), 2: ("-",)}


def _tags_of(code: int) -> frozenset[str]:
    """The tags of one code of ``_Keys.codes`` (documented there: Δ*3+∂ for a plain key,
    16+state for a modal one)."""
    if code >= 16:
        return frozenset(s + "d" for s in _SIGN[code - 16])
    return frozenset([s + "D" for s in _SIGN[code // 3]] + [s + "d" for s in _SIGN[code % 3]])


_TAGS_OF = {c: _tags_of(c) for c in (*range(9), 16, 17, 18)}


def _codes(proved: Any) -> Any:
    """The per-key codes of a native result (cached on the mapping object's result)."""
    r = proved._r  # noqa: SLF001  (the native result: its key space and final slot states)
    hit = _CODES.get(id(r))
    if hit is None or hit[0] is not r:
        if len(_CODES) > 8:
            _CODES.clear()
        hit = _CODES[id(r)] = (r, np.frombuffer(r.engine.codes(r.status), dtype=np.uint8))
    return hit[1]


_CODES: dict[int, tuple[Any, Any]] = {}


def _native_changed(pa: Any, pb: Any) -> list[tuple[str, frozenset[str], frozenset[str]]] | None:
    """``(key, tags before, tags after)`` for each key whose tags differ between two results of
    one native engine build (``ddlc.reason.native.LazyProved``, known by its result ``_r``:
    the build's key space and the final slot states), found by comparing per-key codes
    (vectorised); None for any other pair of mappings."""
    ra, rb = getattr(pa, "_r", None), getattr(pb, "_r", None)
    if ra is None or rb is None or not hasattr(ra, "status") or ra.engine is not rb.engine:
        return None
    if getattr(pa, "_extra", True) or getattr(pb, "_extra", True):  # facts on unknown atoms
        return None
    ca, cb = _codes(pa), _codes(pb)
    keys = ra.engine.keys()
    idx = np.flatnonzero(ca != cb)
    return [(keys[i], _TAGS_OF[x], _TAGS_OF[y])
            for i, x, y in zip(idx.tolist(), ca[idx].tolist(), cb[idx].tolist(), strict=True)]


def _plain(m: Mapping[str, frozenset[str]]) -> Mapping[str, frozenset[str]]:
    """A mapping with cheap lookups: the native engine's lazy mapping parses a key per lookup,
    its ``materialise`` (public on :class:`~ddlc.reason.native.LazyProved`) is the dict."""
    mat = getattr(m, "materialise", None)
    return mat() if callable(mat) else m


def _one_side(x: Mapping[str, frozenset[str]], y: Mapping[str, frozenset[str]], want: frozenset[str],
              rules: Mapping[tuple[str, str], str]) -> list[Change]:
    out: list[tuple[tuple[int, str, bool], int, Change]] = []
    empty: frozenset[str] = frozenset()
    for k, tx in x.items() - y.items():  # a set operation in C: only the changed keys remain
        ty = y.get(k, empty)
        for t in (tx - ty) & want:
            out.append((_rank(k), ALL_TAGS.index(t), Change(t, k, rules.get((t, k)))))
    out.sort(key=lambda e: (e[0], e[1]))
    return [c for _, _, c in out]


def apply_changes(facts: Iterable[GLit], add: Iterable[GLit] = (), remove: Iterable[GLit] = ()) -> list[GLit]:
    """``facts`` without ``remove`` and with ``add`` (order kept; an added fact's complement is
    dropped, so ``--add ~x`` replaces ``x``).  Removing a fact that is not there is an error."""
    base = list(dict.fromkeys(facts))
    rm = list(dict.fromkeys(remove))
    missing = [str(f) for f in rm if f not in base]
    if missing:
        have = ", ".join(str(f) for f in base) or "none"
        raise DdlcError(f"cannot remove {', '.join(missing)}: not among the facts ({have})")
    ad = list(dict.fromkeys(add))
    clash = set(rm) & set(ad)
    if clash:
        raise DdlcError(f"{', '.join(sorted(str(f) for f in clash))} is both added and removed")
    drop = set(rm) | {f.complement() for f in ad}
    out = [f for f in base if f not in drop]
    out += [f for f in ad if f not in out]
    return out


@dataclass(frozen=True)
class WhatIf:
    """The result of one what-if: the facts before and after, both conclusions, their diff."""

    facts_before: tuple[GLit, ...]
    facts_after: tuple[GLit, ...]
    before: Any
    after: Any
    diff: Diff

    def to_json(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "engine": self.after.engine,
            "facts_before": [str(f) for f in self.facts_before],
            "facts_after": [str(f) for f in self.facts_after],
            **self.diff.to_json(),
        }


def whatif(reasoner: Any, facts: Iterable[GLit], add: Iterable[GLit] = (), remove: Iterable[GLit] = (),
           tags: Sequence[str] = POSITIVE_TAGS) -> WhatIf:
    """Reason on ``facts`` and on ``facts`` with ``add``/``remove`` applied; the change
    (``Reasoner.whatif`` parses text facts first).

    The base conclusions of the last base fact set are kept on ``reasoner`` (dropped when the
    reasoner is amended), so that a series of what-ifs on one situation reasons the base once."""
    base = tuple(dict.fromkeys(facts))
    new = tuple(apply_changes(base, add, remove))
    memo = reasoner.__dict__.get("_whatif_base")
    if memo is not None and memo[0] == base and memo[1] is reasoner.theory:
        before = memo[2]
    else:
        before = reasoner.reason(base)
        reasoner.__dict__["_whatif_base"] = (base, reasoner.theory, before)
    after = reasoner.reason(new)
    return WhatIf(base, new, before, after, diff(before, after, tags))


__all__ = ["ALL_TAGS", "POSITIVE_TAGS", "SCHEMA", "Change", "Diff", "WhatIf", "apply_changes", "diff",
           "whatif"]
