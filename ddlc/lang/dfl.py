"""SPINdle's DFL theory format: read it as a ddlc lawset, write a ground theory as DFL.

DFL (SPINdle 2.2.x) is one statement a line, ``#`` starts a comment:

- ``>> a`` a fact; ``r1: a, b -> c`` strict, ``=>`` defeasible, ``~>`` defeater; the label is
  optional (SPINdle numbers unlabelled rules);
- ``r1[O]: a => b`` a rule of mode ``O`` (its conclusion is ``[O]b``); ``[O]a`` a modal
  literal, ``-a`` (or ``¬a``) negation, ``p(1,x)`` a literal with arguments;
- ``r1 > r2`` (or ``r2 < r1``) superiority; ``BEL == INT`` and ``BEL != INT`` mode conversion
  and mode conflict.

Reading (:func:`dfl_to_ddl`) is line for line -- line ``k`` of the DFL file is line ``k`` of the
ddlc text -- so every diagnostic of ``load_lawset("x.dfl")`` points into the DFL file.  Modes
``O``/``OBL``, ``P``/``PER`` and ``F``/``FORB`` map to ddlc's ``[O]``, ``[P]``, ``[F]``; names
that start with a capital letter (a variable in ddlc) get a lower-case first letter.  What ddlc
cannot say the same way is refused with the line: other modes, mode conversions and conflicts,
negated modes (``[-O]a``: a provable "not obligatory"; ddlc's ``~[O]a`` is "not proved"),
modal facts, literal variables (``?x``), several head literals.

Writing (:func:`theory_to_dfl`) refuses likewise what DFL cannot say: ``conflict``
declarations, ``⊗`` chains and ``~[O]a`` body elements.  Ground rule ids such as ``R5b[Y=3]``
become DFL labels ``R5b_Y_3`` (``[`` would open a mode).
"""

from __future__ import annotations

import re

from ddlc.errors import DdlcError
from ddlc.lang.theory import GBody, GLit, Kind, Theory


class DflError(DdlcError, ValueError):
    """What DFL (or ddlc) cannot say the same way, or a DFL line that does not parse."""


_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_LIT = re.compile(
    r"^\s*(?:\[\s*(?P<mneg>-?)\s*(?P<mode>[A-Za-z]+)\s*\])?\s*(?P<neg>[-¬~]?)\s*"
    r"(?P<name>[A-Za-z][A-Za-z0-9_]*)\s*(?:\((?P<args>[^()]*)\))?\s*$")
_LABEL = re.compile(r"^\s*(?P<label>[A-Za-z0-9_]*)\s*(?:\[\s*(?P<mneg>-?)\s*(?P<mode>[A-Za-z]+)\s*\])?\s*$")
_SUP = re.compile(r"^\s*([A-Za-z0-9_]+)\s*([<>])\s*([A-Za-z0-9_]+)\s*$")
_MODES = {"O": "O", "OBL": "O", "P": "P", "PER": "P", "PERM": "P", "F": "F", "FORB": "F"}
_ARROWS = ("->", "=>", "~>")


# -- reading -------------------------------------------------------------------------------------
def _name(text: str) -> str:
    return text[:1].lower() + text[1:]


def _mode(m: str | None, neg: str, what: str) -> str | None:
    if m is None:
        return None
    if neg:
        raise DflError(f"{what}: a negated mode [-{m}] has no ddlc counterpart (~[{m}]a means 'not proved')")
    got = _MODES.get(m.upper())
    if got is None:
        raise DflError(f"{what}: mode [{m}] has no ddlc counterpart (expected O, P or F)")
    return got


def _literal(text: str) -> tuple[str | None, str]:
    """A DFL literal -> (its mode or None, the ddlc literal text)."""
    m = _LIT.match(text)
    if m is None:
        raise DflError(f"{text.strip()!r} is not a DFL literal")
    mode = _mode(m.group("mode"), m.group("mneg"), f"literal {text.strip()!r}")
    args = ""
    if m.group("args") is not None:
        parts = [a.strip() for a in m.group("args").split(",")]
        if any(not a for a in parts):
            raise DflError(f"literal {text.strip()!r}: an empty argument")
        if any(a.startswith("?") for a in parts):
            raise DflError(f"literal {text.strip()!r}: literal variables (?x) have no ddlc counterpart")
        if any(not re.fullmatch(r"[A-Za-z0-9_]+", a) for a in parts):
            raise DflError(f"literal {text.strip()!r}: arguments must be names or integers")
        args = "(" + ",".join(a if a.isdigit() else _name(a) for a in parts) + ")"
    return mode, ("~" if m.group("neg") else "") + _name(m.group("name")) + args


def _split(text: str) -> list[str]:
    """Split at the commas outside parentheses."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
            continue
        depth += (ch == "(") - (ch == ")")
        cur += ch
    out.append(cur)
    return [p for p in out if p.strip()] if text.strip() else []


def _statement(s: str, auto: str) -> str:
    if s.startswith(">>") or re.match(r"^[A-Za-z0-9_]*\s*:\s*>>", s):
        lit = s.split(">>", 1)[1]
        mode, text = _literal(lit)
        if mode is not None:
            raise DflError(f"a modal fact ({s}) has no ddlc counterpart")
        return f">> {text}"
    hits = [(s.find(a), a) for a in _ARROWS if a in s]
    if not hits:
        if "==" in s or "!=" in s:
            raise DflError(f"mode conversions and mode conflicts ({s}) have no ddlc counterpart")
        m = _SUP.match(s)
        if m is None:
            raise DflError(f"cannot read {s!r}: expected a fact, a rule or a superiority")
        a, op, b = m.groups()
        return f"{a} > {b}" if op == ">" else f"{b} > {a}"
    at, arrow = min(hits)
    head_s, colon = s[at + len(arrow):], s.find(":")
    label, mode = auto, None
    if 0 <= colon < at:
        lm = _LABEL.match(s[:colon])
        if lm is None:
            raise DflError(f"cannot read the rule label {s[:colon].strip()!r}")
        label = lm.group("label") or auto
        mode = _mode(lm.group("mode"), lm.group("mneg"), f"rule {label}")
        body_s = s[colon + 1:at]
    else:
        body_s = s[:at]
    heads = _split(head_s)
    if len(heads) != 1:
        raise DflError(f"rule {label}: expected one head literal, got {len(heads)}")
    hmode, head = _literal(heads[0])
    if hmode is not None and mode is not None and hmode != mode:
        raise DflError(f"rule {label}: a [{mode}] rule concluding [{hmode}] is a mode conversion")
    mode = mode or hmode
    body = []
    for b in _split(body_s):
        bm, bt = _literal(b)
        body.append(f"[{bm}]{bt}" if bm else bt)
    return f"{label}: {', '.join(body)} {arrow} {f'[{mode}] ' if mode else ''}{head}".replace(":  ", ": ")


def dfl_to_ddl(text: str) -> tuple[str, list[tuple[int, str]]]:
    """DFL text -> ddlc lawset text (line for line) and the ``(line, message)`` of each line
    that ddlc cannot say the same way (those lines are left blank)."""
    lines = text.splitlines()
    used = set()
    for ln in lines:
        m = re.match(r"^\s*([A-Za-z0-9_]+)\s*(?:\[[^\]]*\])?\s*:", ln)
        if m:
            used.add(m.group(1))
    out: list[str] = []
    problems: list[tuple[int, str]] = []
    for i, raw in enumerate(lines, 1):
        code, hashed, comment = raw.partition("#")
        s = code.strip()
        note = f"#{comment}" if hashed else ""
        if not s:
            out.append(note)
            continue
        auto = f"r{i}"
        while auto in used:
            auto += "_"
        try:
            stmt = _statement(s, auto)
        except DflError as e:
            problems.append((i, e.message))
            out.append(note)
            continue
        out.append(f"{stmt}  {note}" if note else stmt)
    return "\n".join(out) + "\n", problems


# -- writing -------------------------------------------------------------------------------------
def _lit(x: GLit) -> str:
    name, _, rest = x.atom.partition("(")
    if not _NAME.match(name):
        raise DflError(f"atom {x.atom!r} is not a DFL literal name")
    return ("-" if x.neg else "") + x.atom


def _body(b: GBody, rid: str) -> str:
    if b.modal is None:
        return _lit(b.lit)
    if b.negated:
        raise DflError(f"rule {rid}: ~[{b.modal}]{b.lit} ('not proved') has no DFL counterpart")
    return f"[{b.modal}]{_lit(b.lit)}"


def dfl_labels(t: Theory) -> dict[str, str]:
    """Each ground rule id -> a DFL label (``R5b[Y=3]`` -> ``R5b_Y_3``), unique."""
    out: dict[str, str] = {}
    taken: set[str] = set()
    for r in t.rules:
        lab = r.id if _NAME.match(r.id) else (re.sub(r"[^A-Za-z0-9_]+", "_", r.id).strip("_") or "r")
        if not lab[:1].isalpha():
            lab = "r" + lab
        base, k = lab, 1
        while lab in taken:
            k += 1
            lab = f"{base}_{k}"
        taken.add(lab)
        out[r.id] = lab
    return out


def theory_to_dfl(t: Theory) -> str:
    """``t`` as DFL text; :class:`DflError` for what DFL cannot say the same way."""
    if t.conflicts:
        raise DflError("conflict declarations have no DFL counterpart")
    labels = dfl_labels(t)
    out = [f">> {_lit(f)}" for f in t.facts]
    for r in t.rules:
        if len(r.head) != 1:
            raise DflError(f"rule {r.id}: a compensation chain (x) has no DFL counterpart")
        if r.mode is not None and r.kind is Kind.STRICT:
            raise DflError(f"rule {r.id}: a strict rule with a mode")
        body = ", ".join(_body(b, r.id) for b in r.body)
        mode = f"[{r.mode}]" if r.mode is not None else ""
        out.append(f"{labels[r.id]}{mode}: {body} {r.kind.arrow} {_lit(r.head[0])}".replace(":  ", ": "))
    out += [f"{labels[a]} > {labels[b]}" for a, b in t.superiority]
    return "\n".join(out) + "\n"


__all__ = ["DflError", "dfl_labels", "dfl_to_ddl", "theory_to_dfl"]
