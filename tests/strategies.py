"""Hypothesis strategies for random ground DDL theories (engine agreement and property tests).

A theory draws a small pool of atoms (so rules collide, attack each other and loop), then
strict / defeasible / defeater rules with modes O and P, compensation chains on O rules,
plain, modal and negated modal body literals, an acyclic superiority relation, declared
conflicts and facts.  :func:`cases` pairs a theory with a few fact sets for multi-shot use.

A case is decoded from one drawn byte string (cheap to generate; it shrinks towards fewer
rules and plain positive literals, defeasible rules without a mode, no superiority).
"""

from __future__ import annotations

from dataclasses import dataclass

from hypothesis import strategies as st

from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory

ATOMS = ("a", "b", "c", "d", "e", "f")
INPUTS = ("i", "j", "k")
_KINDS = (Kind.DEFEASIBLE, Kind.STRICT, Kind.DEFEATER)
_MODES = (None, "O", "P")
# body element types: plain, [O], [P], ~[O], ~[P]
_ELEMS = ((None, False), ("O", False), ("P", False), ("O", True), ("P", True))


@dataclass(frozen=True)
class Profile:
    """What the generator may produce (switch constructs off to isolate a divergence)."""

    max_atoms: int = 5
    max_rules: int = 8
    max_body: int = 3
    modes: bool = True  # O and P rules
    modal_body: bool = True  # [O]a, [P]a in bodies
    negated_modal: bool = True  # ~[O]a, ~[P]a in bodies
    chains: bool = True  # a (x) b (x) c on O rules
    conflicts: bool = True
    strict: bool = True
    defeaters: bool = True
    # bodies only over input atoms that head no rule: every body element then has the same
    # status under every semantics option (isolates one proof condition from the rest)
    flat: bool = False


DEFAULT = Profile()


def _lit(pool: tuple[str, ...], n: int) -> GLit:
    return GLit(pool[(n >> 1) % len(pool)], bool(n & 1))


class _Bytes:
    """Small integer choices read from a byte string (0 when it runs out).

    Drawing one ``st.binary`` per case and decoding it here is much cheaper than one
    Hypothesis draw per choice, and still shrinks: shorter strings and smaller bytes give
    fewer rules, shorter bodies and the first alternative of every choice."""

    def __init__(self, data: bytes) -> None:
        self.data, self.pos = data, 0

    def int(self, lo: int, hi: int) -> int:
        if self.pos >= len(self.data):
            return lo
        b = self.data[self.pos]
        self.pos += 1
        return lo + b % (hi - lo + 1)


def _rule(r: _Bytes, rid: str, atoms: tuple[str, ...], p: Profile) -> GRule:
    kinds = [k for k in _KINDS if (k is not Kind.STRICT or p.strict)
             and (k is not Kind.DEFEATER or p.defeaters)]
    kind = kinds[r.int(0, len(kinds) - 1)]
    mode = _MODES[r.int(0, 2)] if p.modes and kind is not Kind.STRICT else None
    n_types = 1 + (2 if p.modal_body else 0) + (2 if p.modal_body and p.negated_modal else 0)
    pool = INPUTS if p.flat else atoms
    body = []
    for _ in range(r.int(0, p.max_body)):
        code = r.int(0, 2 * len(pool) * 5 - 1)
        modal, negated = _ELEMS[(code // (2 * len(pool))) % n_types]
        body.append(GBody(_lit(pool, code), modal, negated))
    head_len = 1
    if p.chains and mode == "O" and kind is Kind.DEFEASIBLE:
        head_len = min(r.int(1, 3), len(atoms))
    first = r.int(0, 2 * len(atoms) - 1)
    head = [_lit(atoms, first)]
    for step in range(1, head_len):  # distinct atoms along a chain
        head.append(GLit(atoms[((first >> 1) + step) % len(atoms)], bool(r.int(0, 1))))
    return GRule(rid, rid, kind, mode, tuple(body), tuple(head))


def _theory(r: _Bytes, p: Profile) -> Theory:
    atoms = ATOMS[: r.int(2, p.max_atoms)]
    n_rules = r.int(1, p.max_rules)
    rs = [_rule(r, f"r{i}", atoms, p) for i in range(n_rules)]
    # acyclic superiority: a lower index beats a higher one (rule order is random anyway)
    sup: list[tuple[str, str]] = []
    for _ in range(r.int(0, 4)):
        i, j = r.int(0, n_rules - 1), r.int(0, n_rules - 1)
        if i != j:
            pair = (rs[min(i, j)].id, rs[max(i, j)].id)
            if pair not in sup:
                sup.append(pair)
    conflicts: list[tuple[GLit, GLit]] = []
    if p.conflicts:
        for _ in range(r.int(0, 2)):
            a = _lit(atoms, r.int(0, 2 * len(atoms) - 1))
            b = _lit(atoms, r.int(0, 2 * len(atoms) - 1))
            if a.atom != b.atom and (a, b) not in conflicts:
                conflicts.append((a, b))
    fpool = atoms + INPUTS if p.flat else atoms
    facts = {_lit(fpool, r.int(0, 2 * len(fpool) - 1)) for _ in range(r.int(0, 2))}
    return Theory(facts=tuple(sorted(facts)), rules=tuple(rs), superiority=tuple(sup),
                  conflicts=tuple(conflicts))


def _fact_set(r: _Bytes, th: Theory) -> list[GLit]:
    """Input facts for one decision, over the theory's atoms (and now and then a new atom)."""
    pool = tuple(dict.fromkeys(tuple(th.atoms()) + INPUTS + ("fresh",)))
    return list(dict.fromkeys(_lit(pool, r.int(0, 2 * len(pool) - 1))
                              for _ in range(r.int(0, 3))))


#: enough bytes for the largest theory of the default profile and its fact sets (a fixed
#: length: Hypothesis keeps variable-length byte strings short, which would bias to tiny cases)
_BYTES = 128


def theories(p: Profile = DEFAULT) -> st.SearchStrategy[Theory]:
    """A random ground theory over a small atom pool."""
    return st.binary(min_size=_BYTES, max_size=_BYTES).map(lambda b: _theory(_Bytes(b), p))


def _case(data: bytes, p: Profile, decisions: int) -> tuple[Theory, list[list[GLit]]]:
    r = _Bytes(data)
    th = _theory(r, p)
    return th, [_fact_set(r, th) for _ in range(decisions)]


def cases(p: Profile = DEFAULT, decisions: int = 3) -> st.SearchStrategy[tuple[Theory, list]]:
    """A theory and ``decisions`` fact sets to reason with on one live engine."""
    return st.binary(min_size=_BYTES, max_size=_BYTES).map(lambda b: _case(b, p, decisions))


def _rename(th: Theory, decisions: list[list[GLit]], tag: str) -> tuple[Theory, list[list[GLit]]]:
    """``th`` and its fact sets with every atom and rule id prefixed by ``tag``."""

    def lit(x: GLit) -> GLit:
        return GLit(tag + x.atom, x.neg)

    rules_ = tuple(GRule(tag + r.id, tag + r.label, r.kind, r.mode,
                         tuple(GBody(lit(b.lit), b.modal, b.negated) for b in r.body),
                         tuple(lit(h) for h in r.head)) for r in th.rules)
    renamed = Theory(facts=tuple(lit(f) for f in th.facts), rules=rules_,
                     superiority=tuple((tag + a, tag + b) for a, b in th.superiority),
                     conflicts=tuple((lit(a), lit(b)) for a, b in th.conflicts),
                     inputs=tuple(tag + x for x in th.inputs))
    return renamed, [[lit(f) for f in fs] for fs in decisions]


@dataclass(frozen=True)
class Batch:
    """Independent cases joined into one theory over disjoint atoms (part ``k``'s atoms and rule
    ids start with ``t{k}_``).  DDL conclusions are local to the atoms a rule graph connects, so
    the joined theory's conclusions are exactly the union of the parts' (renamed) conclusions:
    one engine (one clingo grounding) then checks every part at once."""

    theory: Theory
    decisions: list[list[GLit]]  # decision i: the union of every part's i-th fact set
    parts: list[tuple[Theory, list[list[GLit]]]]  # the original cases

    @staticmethod
    def tag(k: int) -> str:
        return f"t{k}_"

    def part_of(self, key_: str) -> int:
        """The part a conclusion key (``[O]~t3_a``) belongs to."""
        atom = key_.split("]")[-1].lstrip("~")
        return int(atom[1:atom.index("_")])


def join(parts: list[tuple[Theory, list[list[GLit]]]]) -> Batch:
    """The :class:`Batch` of ``parts`` (each a theory and its fact sets, as :func:`cases` draws)."""
    ths, decs = [], []
    for k, (th, ds) in enumerate(parts):
        t, d = _rename(th, ds, Batch.tag(k))
        ths.append(t)
        decs.append(d)
    whole = Theory()
    for t in ths:
        whole = whole.merged(t)
    n = max((len(d) for d in decs), default=0)
    decisions = [[f for d in decs if i < len(d) for f in d[i]] for i in range(n)]
    return Batch(whole, decisions, list(parts))


def batches(p: Profile = DEFAULT, size: int = 16, decisions: int = 3) -> st.SearchStrategy[Batch]:
    """``size`` independent :func:`cases` joined into one :class:`Batch`."""
    return st.lists(cases(p, decisions), min_size=size, max_size=size).map(join)
