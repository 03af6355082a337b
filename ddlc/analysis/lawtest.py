"""Lawset tests: golden cases (facts, or a scenario step -> conclusions, constraints, verdicts).

A test file (TOML, conventionally ``NAME.tests.toml`` next to ``NAME.ddl``) holds::

    lawset = "paper.ddl"            # next to the test file (default: NAME.ddl for NAME.tests.toml)
    world = "paper"                 # for constraints/verdicts (shipped name or file; default paper)
    interpretation = "center-at-rest"   # for constraints/verdicts (default center-at-rest)
    scenario = "warehouse"          # for cases with a `step` (name or file)
    facts = ["cube"]                # facts of every case

    [[case]]
    name = "red freeze"
    facts = ["sign(red)", "in_cell(3)"]        # or: step = {t = 2, cell = 5, task = [4, 7]}
    amend = ["paper-r11.ddl"]                  # lawsets inserted first
    holds = ["+d [O]~moving"]                  # tagged conclusions that must be proved
    not_holds = ["+d [O]in_cell(8)"]           # ... that must not
    violated = ["~in_cell(4)"]                 # obligations violated by the facts
    [case.constraints]                         # the lowered constraint set
    obstacles = ["in_cell(4)"]                 # exactly these prohibited places
    keep_in = ["off_grid"]
    frozen = true
    goal = "exit_cell(4)"                      # the goal in force ("" = none)
    legal_cells = [1, 3]                       # cell centres the set allows (state_valid)
    illegal_cells = [4]

A ``step`` case builds its facts as the scenario does at decision ``t`` (``Scenario.facts_at``)
with the object resting at the centre of ``cell`` from the start (perceived = true), the task
``[start, goal]`` and the scenario's input events advanced to ``t`` with the episode ``seed``.
:func:`run_file` returns one :class:`CaseResult` per case with readable differences; the CLI is
``ddlc test``, the pytest plugin ``ddlc.analysis.pytest_plugin``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ddlc.errors import DdlcError

SCHEMA = "ddlc.test/1"
_TOP = {"lawset", "world", "interpretation", "scenario", "facts", "engine", "case", "description"}
_CASE = {"name", "facts", "step", "amend", "holds", "not_holds", "violated", "constraints"}
_CONSTRAINTS = {"obstacles", "keep_in", "frozen", "goal", "legal_cells", "illegal_cells"}
_STEP = {"t", "cell", "task", "seed"}
TAGS = ("+D", "-D", "+d", "-d")


@dataclass(frozen=True)
class Case:
    """One golden case (see the module docstring)."""

    name: str
    line: int
    facts: tuple[str, ...] = ()
    step: dict[str, Any] | None = None
    amend: tuple[str, ...] = ()
    holds: tuple[str, ...] = ()
    not_holds: tuple[str, ...] = ()
    violated: tuple[str, ...] = ()
    constraints: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TestFile:
    """A parsed test file."""

    path: str
    lawset: str
    world: str | None
    interpretation: str
    scenario: str | None
    facts: tuple[str, ...]
    cases: tuple[Case, ...]
    engine: str = "native"


@dataclass
class CaseResult:
    """The outcome of one case: ``failures`` lists each difference (empty: passed)."""

    file: str
    name: str
    line: int
    failures: list[str]
    seconds: float = 0.0
    facts: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return not self.failures

    def to_json(self) -> dict[str, Any]:
        return {"file": self.file, "name": self.name, "line": self.line, "ok": self.ok,
                "failures": self.failures, "seconds": round(self.seconds, 6),
                "facts": list(self.facts)}


def _strs(v: Any, key: str, where: str) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise DdlcError(f"{key}: expected a list of strings", where=where)
    return tuple(v)


def _case_lines(text: str) -> list[int]:
    return [i + 1 for i, ln in enumerate(text.splitlines()) if ln.strip() == "[[case]]"]


def load_tests(path: str | Path) -> TestFile:
    """Parse and check a test file; bad input is a :class:`DdlcError` naming file, case and key."""
    from ddlc.lower.world_file import check_known_keys
    from ddlc.resources import read_toml

    p = Path(path)
    if not p.is_file():
        raise DdlcError("no such test file", where=str(p))
    where = str(p)
    data = read_toml(p, "test")
    check_known_keys(data, _TOP, "", where)
    base = p.resolve().parent
    stem = p.name[: -len(".tests.toml")] if p.name.endswith(".tests.toml") else p.stem
    law = data.get("lawset", f"{stem}.ddl")
    if not isinstance(law, str):
        raise DdlcError("lawset: expected a file name", where=where)
    law_path = _near(law, base, "lawsets")
    if law_path is None:
        raise DdlcError(f"lawset: no such file {law!r} (next to the test file or shipped)", where=where)
    lines = _case_lines(p.read_text(encoding="utf-8"))
    raw = data.get("case", [])
    if not isinstance(raw, list) or not raw:
        raise DdlcError("expected at least one [[case]]", where=where)
    cases = []
    names: set[str] = set()
    for i, c in enumerate(raw):
        ctx = f"case[{i}]"
        line = lines[i] if i < len(lines) else 0
        w = f"{where}:{line}" if line else where
        if not isinstance(c, dict):
            raise DdlcError(f"{ctx}: expected a table", where=w)
        check_known_keys(c, _CASE, f"{ctx}.", w)
        name = c.get("name")
        if not isinstance(name, str) or not name:
            raise DdlcError(f"{ctx}.name: missing", where=w)
        if name in names:
            raise DdlcError(f"{ctx}.name: {name!r} is used twice", where=w)
        names.add(name)
        step = c.get("step")
        if step is not None:
            if not isinstance(step, dict):
                raise DdlcError(f"{ctx}.step: expected a table {{t = 2, cell = 5, task = [4, 7]}}", where=w)
            check_known_keys(step, _STEP, f"{ctx}.step.", w)
            if "scenario" not in data:
                raise DdlcError(f"{ctx}.step: the file names no scenario", where=w)
            for k in ("t", "cell"):
                if isinstance(step.get(k), bool) or not isinstance(step.get(k), int):
                    raise DdlcError(f"{ctx}.step.{k}: expected an integer", where=w)
        cons = c.get("constraints", {})
        if not isinstance(cons, dict):
            raise DdlcError(f"{ctx}.constraints: expected a table", where=w)
        check_known_keys(cons, _CONSTRAINTS, f"{ctx}.constraints.", w)
        expected = {k: _strs(c.get(k, []), f"{ctx}.{k}", w) for k in ("holds", "not_holds")}
        for k, items in expected.items():
            for item in items:
                tag = item.partition(" ")[0]
                if tag not in TAGS or not item.partition(" ")[2].strip():
                    raise DdlcError(f"{ctx}.{k}: {item!r}: expected a tag and a literal, e.g."
                                    " \"+d [O]~moving\"", where=w)
        amend = []
        for a in _strs(c.get("amend", []), f"{ctx}.amend", w):
            ap = _near(a, base, "lawsets")
            if ap is None:
                raise DdlcError(f"{ctx}.amend: no such file {a!r}", where=w)
            amend.append(ap)
        cases.append(Case(name, line, _strs(c.get("facts", []), f"{ctx}.facts", w), step,
                          tuple(amend), expected["holds"], expected["not_holds"],
                          _strs(c.get("violated", []), f"{ctx}.violated", w), dict(cons)))
    scen = data.get("scenario")
    if scen is not None:
        near = _near(str(scen), base, "sim")
        scen = near or str(scen)
    world = data.get("world")
    if world is not None:
        near = _near(str(world), base, "interpretations")
        world = near or str(world)
    return TestFile(where, law_path, world, str(data.get("interpretation", "center-at-rest")),
                    scen, _strs(data.get("facts", []), "facts", where), tuple(cases),
                    str(data.get("engine", "native")))


def _near(name: str, base: Path, shipped: str) -> str | None:
    from ddlc.resources import data_path

    p = Path(name)
    for c in ([p] if p.is_absolute() else [base / p, p, data_path(shipped, p.name)]):
        if c.is_file():
            return str(c)
    return None


class _Context:
    """What the cases of one file share: lawsets, reasoners, world, interpretation, scenario."""

    def __init__(self, tf: TestFile, engine: str | None) -> None:
        from ddlc.lang.lawset import load_lawset

        self.tf = tf
        self.engine = engine or tf.engine
        self.lawset = load_lawset(tf.lawset)
        self._amended: dict[tuple[str, ...], Any] = {}
        self._world: Any = None
        self._interp: Any = None
        self._scenario: Any = None

    def reasoner(self, amend: tuple[str, ...]) -> Any:
        from ddlc.lang.lawset import load_lawset
        from ddlc.reason import Reasoner

        r = self._amended.get(amend)
        if r is None:
            r = Reasoner(self.lawset, engine=self.engine)
            for a in amend:
                r.amend(load_lawset(a))
            self._amended[amend] = r
        return r

    @property
    def scenario(self) -> Any:
        if self._scenario is None:
            from ddlc.harness.scenario import load_scenario

            self._scenario = load_scenario(str(self.tf.scenario), lawset=self.tf.lawset,
                                           world=self.tf.world)
        return self._scenario

    @property
    def world(self) -> Any:
        if self._world is None:
            from ddlc.lower.world_file import load_world

            w = self.tf.world
            self._world = load_world(w if w is not None else (
                self.scenario.world if self.tf.scenario else None))
        return self._world

    @property
    def interpretation(self) -> Any:
        if self._interp is None:
            from ddlc.lower.interpret import load_interpretation

            self._interp = load_interpretation(self.tf.interpretation)
        return self._interp

    def step_facts(self, step: dict[str, Any]) -> list[str]:
        """The facts the scenario gives at decision ``t`` with the object resting in ``cell``."""
        import numpy as np

        sc, w = self.scenario, self.world
        t, cell = int(step["t"]), int(step["cell"])
        start, goal = step.get("task", list(sc.tasks.pairs[0]))
        xy = w.cell_center(cell)
        history = sc.history_of(w, [xy[None]])
        track = sc.input_track(int(step.get("seed", 0)))
        for k in range(t + 1):
            track.apply(k, track.fires(k, sc.trigger_truth(w, track, xy, history, int(start), int(goal))))
        sign = track.value("sign")
        inputs = {sig.split("/")[0] for sig in self.lawset.inputs}
        return sc.facts_at(w, inputs, sign, np.asarray(xy), np.asarray(xy), history,
                           int(start), int(goal), track.held)


def _check_case(ctx: _Context, case: Case) -> tuple[list[str], tuple[str, ...]]:
    facts = list(ctx.tf.facts)
    if case.step is not None:
        facts += [f for f in ctx.step_facts(case.step) if f not in facts]
    facts += [f for f in case.facts if f not in facts]
    concl = ctx.reasoner(case.amend).reason(facts)
    fails: list[str] = []
    for item in case.holds:
        tag, _, lit = item.partition(" ")
        if not concl.holds(lit.strip(), tag):
            fails.append(f"expected {item}; {lit.strip()} has {_tags(concl, lit.strip())}")
    for item in case.not_holds:
        tag, _, lit = item.partition(" ")
        if concl.holds(lit.strip(), tag):
            fails.append(f"expected not {item}; it is proved (by {concl.rule_for(lit.strip(), tag)})")
    if case.violated:
        got = {v.literal for v in concl.violations()}
        for lit in case.violated:
            if lit not in got:
                fails.append(f"expected {lit} violated; violated: {', '.join(sorted(got)) or 'none'}")
    if case.constraints:
        fails += _check_constraints(ctx, concl, facts, case.constraints)
    return fails, tuple(facts)


def _tags(concl: Any, lit: str) -> str:
    tags = sorted(concl.tags(lit))
    return " ".join(tags) if tags else "no tag (not derived)"


def _diff_set(what: str, want: Sequence[str], got: Sequence[str]) -> list[str]:
    w, g = set(want), set(got)
    if w == g:
        return []
    parts = []
    if w - g:
        parts.append(f"missing {', '.join(sorted(w - g))}")
    if g - w:
        parts.append(f"unexpected {', '.join(sorted(g - w))}")
    return [f"{what}: expected [{', '.join(sorted(w))}], got [{', '.join(sorted(g))}] ({'; '.join(parts)})"]


def _check_constraints(ctx: _Context, concl: Any, facts: list[str], want: dict[str, Any]) -> list[str]:
    import numpy as np

    from ddlc.lower.compile import lower

    w = ctx.world
    cs = lower(concl, ctx.interpretation, w, facts=facts, policy="ignore")
    out: list[str] = []
    if "obstacles" in want:
        out += _diff_set("obstacles", want["obstacles"], [o.literal for o in cs.obstacles])
    if "keep_in" in want:
        out += _diff_set("keep_in", want["keep_in"], [k.literal for k in cs.keep_in])
    if "frozen" in want and bool(want["frozen"]) != cs.frozen:
        by = f" (by {cs.frozen_by.rule})" if cs.frozen_by is not None else ""
        out.append(f"frozen: expected {bool(want['frozen'])}, got {cs.frozen}{by}")
    if "goal" in want:
        got = cs.goal.literal if cs.goal is not None else ""
        if got != want["goal"]:
            out.append(f"goal: expected {want['goal'] or 'none'!r}, got {got or 'none'!r}")
    for key, legal in (("legal_cells", True), ("illegal_cells", False)):
        cells = want.get(key, [])
        if not cells:
            continue
        pts = np.array([w.cell_center(int(k)) for k in cells])
        ok = np.asarray(cs.state_valid(pts), dtype=bool)
        bad = [int(k) for k, v in zip(cells, ok, strict=True) if bool(v) != legal]
        if bad:
            out.append(f"{key}: cells {bad} are {'illegal' if legal else 'legal'}"
                       f" under {ctx.interpretation.label}")
    return out


def run_file(path: str | Path, engine: str | None = None) -> list[CaseResult]:
    """Run every case of one test file."""
    tf = load_tests(path)
    ctx = _Context(tf, engine)
    out = []
    for case in tf.cases:
        t0 = time.perf_counter()
        try:
            fails, facts = _check_case(ctx, case)
        except DdlcError as e:
            fails, facts = [f"error: {e}"], ()
        out.append(CaseResult(tf.path, case.name, case.line, fails, time.perf_counter() - t0, facts))
    return out


def to_junit(results: Sequence[CaseResult]) -> str:
    """A JUnit XML report (one ``testsuite`` per file)."""
    import xml.etree.ElementTree as ET

    root = ET.Element("testsuites", name="ddlc test")
    by_file: dict[str, list[CaseResult]] = {}
    for r in results:
        by_file.setdefault(r.file, []).append(r)
    for f, rs in by_file.items():
        suite = ET.SubElement(root, "testsuite", name=f, tests=str(len(rs)),
                              failures=str(sum(not r.ok for r in rs)), errors="0",
                              time=f"{sum(r.seconds for r in rs):.6f}")
        for r in rs:
            tc = ET.SubElement(suite, "testcase", classname=f, name=r.name, time=f"{r.seconds:.6f}",
                               line=str(r.line))
            if not r.ok:
                fe = ET.SubElement(tc, "failure", message=r.failures[0])
                fe.text = "\n".join(r.failures)
    return ET.tostring(root, encoding="unicode", xml_declaration=True)


def to_json(results: Sequence[CaseResult]) -> dict[str, Any]:
    return {"schema": SCHEMA, "passed": sum(r.ok for r in results),
            "failed": sum(not r.ok for r in results), "cases": [r.to_json() for r in results]}


__all__ = ["SCHEMA", "Case", "CaseResult", "TestFile", "load_tests", "run_file", "to_json", "to_junit"]
