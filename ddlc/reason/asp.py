"""The clingo engine: DDL as an ASP meta-program, grounded once, solved per decision.

The theory becomes facts (``rule/3``, ``head/3``, ``body/2``, ``elem/3``, ``sup/2``,
``conflict/2``, ``tfact/1``) over integer ids; the proof conditions of ddl-semantics.md
section 2 live in :file:`ddl.lp` as program parts chosen by the semantics options.  The
program is stratified (every tag is a least fixpoint of monotone conditions), so each solve
is pure propagation and yields one model.

Multi-shot use: ``__init__`` grounds the theory and the meta-program once, with an
``#external in(L)`` for every *open* literal: those of the lawset's declared inputs, and
every literal a call has used as a fact so far.  Everything else is known at grounding time,
so gringo evaluates most of the program while grounding (as a single-shot encoding with its
facts would).  :meth:`ClingoEngine.reason` flips externals and solves; a call whose facts
name a literal that is not open yet opens it and grounds afresh once.
:meth:`ClingoEngine.amend` adds the new rules' facts and grounds afresh (a fresh control, so
no retired step lingers in the solver).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

import clingo

from ddlc.reason.conclusions import Conclusions, Semantics, key
from ddlc.theory import GBody, GLit, GRule, Kind, Theory

ENCODING = Path(__file__).with_name("ddl.lp")

_KIND = {Kind.STRICT: "s", Kind.DEFEASIBLE: "d", Kind.DEFEATER: "f"}
_MODE = {None: "n", "O": "o", "P": "p"}
#: shown predicate -> (tag, modal)
_TAG = {
    "pD": ("+D", None),
    "mD": ("-D", None),
    "pd": ("+d", None),
    "md": ("-d", None),
    "pO": ("+d", "O"),
    "mO": ("-d", "O"),
    "pP": ("+d", "P"),
    "mP": ("-d", "P"),
}
_MODAL_INDEX = {None: 0, "O": 1, "P": 2}


def _sections(text: str) -> dict[str, str]:
    """The ``#program name(k).`` sections of the encoding, each with its directive."""
    out: dict[str, str] = {}
    name = None
    for line in text.splitlines(keepends=True):
        if line.startswith("#program "):
            name = line[len("#program "):].split("(")[0].strip()
            out[name] = ""
        if name is not None:
            out[name] += line
    return out


#: the encoding's parts, read once (only the parts the options need go into an engine)
SECTIONS = _sections(ENCODING.read_text(encoding="utf-8"))
_K = re.compile(r"\bk\b")


def _instance(part: str, step: int) -> str:
    """The text of one part with its parameter ``k`` replaced by ``step`` (no ``#program``
    line).  Grounding a part with a program parameter is far slower than grounding the same
    rules with a constant in its place (gringo: 16 s against 0.6 s on chain-strict(4000)), so
    every step adds its own instance of the parts as a plain program."""
    body = SECTIONS[part].split("\n", 1)[1]
    return _K.sub(str(step), body)

_SHOW = "".join(f"#show {p}/2.\n" for p in _TAG) + "#show why/4.\n#show unf/3.\n"


def _elem_type(b: GBody) -> str:
    if b.modal is None:
        return "l"
    return ("n" if b.negated else "") + b.modal.lower()


class ClingoEngine:
    """A live clingo reasoner over one ground theory (see the module docstring)."""

    name = "clingo"

    def __init__(self, theory: Theory, semantics: Semantics) -> None:
        self.semantics = semantics
        self.theory = Theory()
        self._ctl = clingo.Control(["--warn=none"])
        self._ctl.add("show", [], _SHOW)
        self._atom_ids: dict[str, int] = {}
        self._lits: list[GLit] = []
        self._keys: list[list[str]] = [[], [], []]  # plain, [O], [P] key of literal id
        self._rules: list[GRule] = []
        self._rule_ids: dict[str, int] = {}
        self._elems: dict[tuple[str, int], int] = {}
        self._texts: list[str] = []  # the facts of the theory and of every amendment
        self._inputs: set[int] = set()  # literal ids whose in(L) is currently true
        self._cache: dict[clingo.Symbol, tuple] = {}
        self._open: set[int] = set()  # literal ids with an in(L) external
        self._dlit: set[int] = set()  # literals with [O]/[P] tags computed by the encoding
        self._add(theory, first=True)

    def _parts(self) -> list[str]:
        """The encoding's parts for this engine's semantics options."""
        sem = self.semantics
        parts = ["step", sem.ambiguity, "team" if sem.team_defeat else "noteam"]
        if sem.well_founded:
            parts += ["wf", "wf_team" if sem.team_defeat else "wf_noteam"]
        return parts

    # -- building -------------------------------------------------------------------------
    def _lit(self, lit: GLit, new: list[str]) -> int:
        a = self._atom_ids.get(lit.atom)
        if a is None:
            a = len(self._atom_ids)
            self._atom_ids[lit.atom] = a
            new.append(lit.atom)
        return 2 * a + (1 if lit.neg else 0)

    def _facts(self, theory: Theory) -> str:
        """The ASP facts of ``theory``'s rules, superiority, conflicts and facts (new ids only)."""
        first_lit = 2 * len(self._atom_ids)
        new_atoms: list[str] = []
        out: list[str] = []
        for a in theory.atoms():
            self._lit(GLit(a), new_atoms)
        for r in theory.rules:
            if r.id in self._rule_ids:
                raise ValueError(f"amendment redefines rule {r.id}")
            rid = len(self._rules)
            self._rules.append(r)
            self._rule_ids[r.id] = rid
            out.append(f"rule({rid},{_KIND[r.kind]},{_MODE[r.mode]}).")
            for i, h in enumerate(r.head, 1):
                lid = self._lit(h, new_atoms)
                out.append(f"head({rid},{i},{lid}).")
                if r.mode is not None and lid not in self._dlit:
                    self._dlit.add(lid)
                    out.append(f"dlit({lid}).")
            for b in r.body:
                el = (_elem_type(b), self._lit(b.lit, new_atoms))
                e = self._elems.get(el)
                if e is None:
                    e = len(self._elems)
                    self._elems[el] = e
                    out.append(f"elem({e},{el[0]},{el[1]}).")
                    if el[0] != "l" and el[1] not in self._dlit:
                        self._dlit.add(el[1])
                        out.append(f"dlit({el[1]}).")
                out.append(f"body({rid},{e}).")
        for s, w in theory.superiority:
            if s not in self._rule_ids or w not in self._rule_ids:
                missing = s if s not in self._rule_ids else w
                raise ValueError(f"superiority {s} > {w} names an unknown rule {missing}")
            out.append(f"sup({self._rule_ids[s]},{self._rule_ids[w]}).")
        for x, y in theory.conflicts:
            if x.atom == y.atom:  # l vs ~l is implicit; l vs l is meaningless
                continue
            out.append(f"conflict({self._lit(x, new_atoms)},{self._lit(y, new_atoms)}).")
        for f in theory.facts:
            out.append(f"tfact({self._lit(f, new_atoms)}).")
        for atom in new_atoms:
            for neg in (False, True):
                lit = GLit(atom, neg)
                self._lits.append(lit)
                for m, modal in enumerate((None, "O", "P")):
                    self._keys[m].append(key(lit, modal))
        last_lit = 2 * len(self._atom_ids) - 1
        if last_lit >= first_lit:
            out.append(f"lit({first_lit}..{last_lit}).")
            if self.semantics.well_founded:
                out.append(
                    f"#external wn(T,L) : lit(L), L >= {first_lit}, L <= {last_lit}, "
                    "T = (dD;d;o;p)."
                )
        return "\n".join(out)

    def _add(self, theory: Theory, first: bool = False) -> None:
        self._texts.append(self._facts(theory))
        for atom in theory.inputs:  # declared inputs: open from the start, both polarities
            a = self._atom_ids[atom]
            self._open.update((2 * a, 2 * a + 1))
        self.theory = theory if first else self.theory.merged(theory)
        self._ground()

    def _ground(self) -> None:
        """A fresh control: every theory part, the open inputs as externals, the meta-program.

        Only the literals in ``self._open`` get an ``#external in(L)``: everything else is a
        fact or not at grounding time, so gringo evaluates most of the (stratified) program
        while grounding, as a single-shot encoding does, instead of grounding every rule
        symbolically.  ``reason`` opens more literals (and grounds again) when a call's facts
        need them; the declared inputs of a lawset are open from the start."""
        ctl = clingo.Control(["--warn=none"])
        ctl.add("show", [], _SHOW)
        ctl.add("theory", [], "\n".join(self._texts))
        opened = "".join(f"open({lid}).\n" for lid in sorted(self._open))
        ctl.add("inputs", [], opened + "#external in(L) : open(L).\n")
        ctl.add("meta", [], "".join(_instance(p, 0) for p in self._parts()))
        ctl.ground([("theory", []), ("inputs", []), ("meta", []), ("show", [])])
        self._ctl = ctl
        self._inputs = set()
        self._cache.clear()

    def amend(self, theory: Theory) -> None:
        """Insert ``theory``'s rules, superiority, conflicts and facts (grounds afresh)."""
        self._add(theory)

    # -- solving --------------------------------------------------------------------------
    def _set_inputs(self, ids: set[int]) -> None:
        ctl = self._ctl
        for lid in self._inputs - ids:
            ctl.assign_external(clingo.Function("in", [clingo.Number(lid)]), False)
        for lid in ids - self._inputs:
            ctl.assign_external(clingo.Function("in", [clingo.Number(lid)]), True)
        self._inputs = ids

    def _decode(self, sym: clingo.Symbol) -> tuple:
        args = sym.arguments
        name = sym.name
        if name == "why":
            return ("why", args[1].name, args[2].number, args[3].number)
        if name == "unf":
            return ("unf", args[1].name, args[2].number)
        tag, modal = _TAG[name]
        return (tag, _MODAL_INDEX[modal], args[1].number)

    def _solve(self) -> list[tuple]:
        out: list[clingo.Symbol] = []

        def on_model(m: clingo.Model) -> None:
            out.extend(m.symbols(shown=True))

        self._ctl.solve(on_model=on_model)
        cache = self._cache
        rows = []
        for s in out:
            row = cache.get(s)
            if row is None:
                row = cache[s] = self._decode(s)
            rows.append(row)
        return rows

    def reason(self, facts: Iterable[GLit]) -> Conclusions:
        """Conclusions of the theory plus ``facts`` (input facts of one decision)."""
        facts = list(facts)
        ids: set[int] = set()
        unknown: list[GLit] = []
        for f in facts:
            a = self._atom_ids.get(f.atom)
            if a is None:
                unknown.append(f)
            else:
                ids.add(2 * a + (1 if f.neg else 0))
        if not ids <= self._open:
            self._open |= ids
            self._ground()
        self._set_inputs(ids)
        rows = self._solve()
        if self.semantics.well_founded:
            rows = self._well_founded(rows)
        return self._conclusions(rows, unknown)

    def _well_founded(self, rows: list[tuple]) -> list[tuple]:
        """Assert greatest unfounded sets as ``wn`` until none is new, then retract them."""
        asserted: list[clingo.Symbol] = []
        while True:
            unf = [r for r in rows if r[0] == "unf"]
            if not unf:
                break
            for _, t, lid in unf:
                sym = clingo.Function("wn", [clingo.Function(t), clingo.Number(lid)])
                self._ctl.assign_external(sym, True)
                asserted.append(sym)
            rows = self._solve()
        for sym in asserted:
            self._ctl.assign_external(sym, False)
        return rows

    def _conclusions(self, rows: list[tuple], unknown: list[GLit]) -> Conclusions:
        tags: list[dict[int, set[str]]] = [{}, {}, {}]
        why: dict[tuple[str, int], int] = {}
        for row in rows:
            if row[0] == "why":
                _, t, lid, rid = row
                old = why.get((t, lid))
                if old is None or rid < old:
                    why[(t, lid)] = rid
            elif row[0] != "unf":
                tag, m, lid = row
                tags[m].setdefault(lid, set()).add(tag)
        minus = frozenset({"-d"})
        dlit = self._dlit
        proved: dict[str, frozenset[str]] = {}
        for m in (1, 2):  # no O- or P-rule for it and in no modal body: -d [O] and -d [P]
            keys = self._keys[m]
            for lid in range(len(keys)):
                if lid not in dlit:
                    proved[keys[lid]] = minus
        for m in range(3):
            keys = self._keys[m]
            for lid, ts in tags[m].items():
                proved[keys[lid]] = frozenset(ts)
        rules: dict[tuple[str, str], str] = {}
        label = self._rules
        plain, ob, pe = self._keys
        for (t, lid), rid in why.items():
            lab = label[rid].label
            if t == "dD":
                rules[("+D", plain[lid])] = lab
                rules.setdefault(("+d", plain[lid]), lab)
            elif t == "d":
                rules[("+d", plain[lid])] = lab
            elif t == "o":
                rules[("+d", ob[lid])] = lab
                rules.setdefault(("+d", pe[lid]), lab)
            else:
                rules[("+d", pe[lid])] = lab
        if unknown:
            _unknown_atoms(unknown, proved)
        from ddlc.reason.explain import explain

        return Conclusions(self.name, self.semantics, self.theory, proved, rules, explainer=explain)


def _unknown_atoms(facts: list[GLit], proved: dict[str, frozenset[str]]) -> None:
    """A fact over an atom the theory never mentions is just +D and +d (no rule can use it)."""
    for f in facts:
        proved[key(f)] = frozenset({"+D", "+d"})
