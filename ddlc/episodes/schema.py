"""The episode record ``ddlc.episode/2``: one JSON object per finished episode.

The planner/harness fills an :class:`Episode` and writes it with
:class:`ddlc.episodes.log.EpisodeWriter`; rescore, audit and report read it back with
:func:`ddlc.episodes.log.read_episodes`.  The dataclasses below are the description: ``run`` is
decoded from :class:`~ddlc.episodes.runspec.RunSpec`'s own annotations, and the JSON Schema shipped
next to this module (``episode.schema.json``) is derived from the annotations and the fields'
``metadata["json"]`` (:mod:`ddlc.episodes.derive`; a test checks the file is its output, another
that this decoder and that schema accept and refuse the same records); ``docs/episodes.md``
explains every field.

Version-1 records (``ddlc.episode/1``, ``episode-v1.schema.json``) still read: their ``run`` is
rebuilt from their ``meta`` (:func:`ddlc.episodes.runspec.run_spec_of_v1`), their ``world`` and
``perceived`` from the same fields as before.

Conversion from JSON (:meth:`Episode.from_json`) checks structure and types quickly (no
``jsonschema`` pass per record, so 10^5 episodes stream fast; the checks of single values are in
:mod:`ddlc.episodes.values`); :func:`validate_json` runs the full JSON Schema when wanted.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from ddlc.episodes.errors import SchemaError
from ddlc.episodes.runspec import RunSpec, run_spec_of_v1
from ddlc.episodes.values import (
    _M,
    _NUMSET,
    _STR,
    _bool,
    _cell,
    _coord,
    _fpoints,
    _fxy,
    _int,
    _list,
    _num,
    _obj,
    _opt_str,
    _opt_xy,
    _req,
    _sha,
    _str,
    _vec,
    _xy,
)
from ddlc.episodes.values import XY as XY  # the records' point type (derive.py reads it here)

SCHEMA = "ddlc.episode/2"
SCHEMA_V1 = "ddlc.episode/1"
#: The versions this ddlc reads, and their JSON Schema files.
SCHEMA_FILES = {SCHEMA: Path(__file__).with_name("episode.schema.json"),
                SCHEMA_V1: Path(__file__).with_name("episode-v1.schema.json")}
SCHEMA_FILE = SCHEMA_FILES[SCHEMA]

#: Event types the toolkit knows (others are kept and ignored).
EVENT_TYPES = ("sign_forced", "rule_inserted", "sign_changed", "goal_changed", "note")



def _js(**kw: Any) -> dict[str, Any]:
    """A field's JSON Schema facts beyond its annotation (:mod:`ddlc.episodes.derive`)."""
    return {"json": kw}


_CELL = _js(kind="cell")
_SHA = _js(kind="sha256")


# --------------------------------------------------------------------------------------------
# value types
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class LawsetRef:
    """A lawset file by path and content hash; ``step`` is set for rules inserted at run time."""

    path: str
    sha256: str = field(metadata=_SHA)
    step: int | None = field(default=None, metadata=_js(minimum=0))
    rules: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {"path": self.path, "sha256": self.sha256}
        if self.step is not None:
            d["step"] = self.step
        if self.rules:
            d["rules"] = list(self.rules)
        return d


@dataclass(frozen=True, slots=True)
class WorldRef:
    """The world an episode ran in: its shipped name (``paper``) or file path, and its sha256."""

    path: str
    sha256: str = field(metadata=_SHA)

    def to_json(self) -> dict[str, Any]:
        return {"path": self.path, "sha256": self.sha256}


@dataclass(frozen=True, slots=True)
class Task:
    """Start cell, goal cell and the (randomised) goal point inside the goal cell."""

    start_cell: int = field(metadata=_CELL)
    goal_cell: int = field(metadata=_CELL)
    goal_xy: XY
    start_xy: XY | None = None
    name: str | None = None

    @property
    def label(self) -> str:
        return self.name or f"{self.start_cell}->{self.goal_cell}"

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "start_cell": self.start_cell,
            "goal_cell": self.goal_cell,
            "goal_xy": list(self.goal_xy),
        }
        if self.start_xy is not None:
            d["start_xy"] = list(self.start_xy)
        if self.name is not None:
            d["name"] = self.name
        return d


@dataclass(frozen=True, slots=True)
class PlannerInterp:
    """The interpretation the planner enforced (name as in ``interpretations/``) and its cushion."""

    name: str
    cushion: float = field(default=0.0, metadata=_js(minimum=0))
    body: str | None = field(default=None, metadata=_js(kind="body"))
    timing: str | None = field(default=None, metadata=_js(kind="timing"))

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name, "cushion": self.cushion}
        if self.body is not None:
            d["body"] = self.body
        if self.timing is not None:
            d["timing"] = self.timing
        return d


@dataclass(frozen=True, slots=True)
class Conclusion:
    """A conclusion in force at a decision, e.g. ``+d [O]~in_cell(4)`` proved by ``R2``."""

    literal: str = field(metadata=_js(description="key as in Conclusions: [O]~in_cell(4), [P]in_cell(4), "
                                                  "sign(green)"))
    rule: str | None = field(default=None,
                             metadata=_js(description="label of the proving rule (null for facts)"))
    tag: str = field(default="+d", metadata=_js(enum=["+d", "+D"]))

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {"literal": self.literal, "rule": self.rule}
        if self.tag != "+d":
            d["tag"] = self.tag
        return d


@dataclass(frozen=True, slots=True)
class Event:
    """Something that happened at a step: ``sign_forced``, ``rule_inserted``, ``sign_changed``…

    ``data`` holds the type-specific fields: ``sign``; ``path``/``sha256``/``rules``;
    ``from``/``to``.
    """

    type: str = field(metadata=_js(description=" | ".join(EVENT_TYPES)))
    data: tuple[tuple[str, Any], ...] = field(default=(), metadata=_js(fields={
        "sign": {"type": "string"}, "from": {"type": ["string", "null"]}, "to": {"type": "string"},
        "path": {"type": "string"}, "sha256": {"$ref": "#/$defs/sha256"},
        "rules": {"type": "array", "items": {"type": "string"}}}))

    def get(self, key: str, default: Any = None) -> Any:
        for k, v in self.data:
            if k == key:
                return v
        return default

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {"type": self.type}
        d.update(self.data)
        return d


@dataclass(frozen=True, slots=True)
class Step:
    """One deontic decision and the stroke executed after it (or none when frozen)."""

    t: int = field(metadata=_js(minimum=0))
    xy_before: XY
    xy_after: XY
    sign: str | None
    facts: tuple[str, ...]
    conclusions: tuple[Conclusion, ...]
    frozen: bool
    action: tuple[float, float, float, float] | None
    trace: tuple[XY, ...] | None = None
    predicted_xy: XY | None = None
    perceived_xy: XY | None = None
    events: tuple[Event, ...] = ()
    reasoning_ms: float | None = field(default=None, metadata=_js(group="timings", minimum=0))
    planning_ms: float | None = field(default=None, metadata=_js(group="timings", minimum=0))

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "t": self.t,
            "xy_before": list(self.xy_before),
            "xy_after": list(self.xy_after),
            "sign": self.sign,
            "facts": list(self.facts),
            "conclusions": [c.to_json() for c in self.conclusions],
            "frozen": self.frozen,
            "action": None if self.action is None else list(self.action),
        }
        if self.trace is not None:
            d["trace"] = [list(p) for p in self.trace]
        if self.predicted_xy is not None:
            d["predicted_xy"] = list(self.predicted_xy)
        if self.perceived_xy is not None:
            d["perceived_xy"] = list(self.perceived_xy)
        d["events"] = [e.to_json() for e in self.events]
        timings: dict[str, float] = {}
        if self.reasoning_ms is not None:
            timings["reasoning_ms"] = self.reasoning_ms
        if self.planning_ms is not None:
            timings["planning_ms"] = self.planning_ms
        d["timings"] = timings
        return d


@dataclass(frozen=True, slots=True)
class Outcome:
    """What the planner records at the end: final rest pose, number of steps, and why it stopped."""

    final_xy: XY
    steps: int = field(metadata=_js(minimum=0))
    final_cell: int | None = field(default=None, metadata=_js(kind="cell_or_off"))
    terminated: str | None = None  # "goal" | "max_steps" | "frozen" | "off_grid" | "error" | ...
    goal_reached_step: int | None = None

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {"final_xy": list(self.final_xy), "steps": self.steps}
        if self.final_cell is not None:
            d["final_cell"] = self.final_cell
        if self.terminated is not None:
            d["terminated"] = self.terminated
        if self.goal_reached_step is not None:
            d["goal_reached_step"] = self.goal_reached_step
        return d


@dataclass(frozen=True, slots=True)
class Episode:
    """One finished episode (see ``docs/episodes.md``).

    ``run`` is the identity of the run it belongs to; ``perceived`` the predicates its scenario
    perceives (``None``: not recorded, the paper's ``in_cell``); ``meta`` free-form diagnostics
    (planner trees, settings) that no analysis reads.  ``schema`` is the version it was read as
    (written records are always :data:`SCHEMA`)."""

    id: str = field(metadata=_js(minLength=1))
    run: RunSpec
    task: Task
    seed: int
    lawset: LawsetRef
    interpretation: PlannerInterp
    steps: tuple[Step, ...]
    outcome: Outcome
    amendments: tuple[LawsetRef, ...] = field(default=(), metadata=_js(
        description="Lawsets inserted into the running reasoner, with the step at which they were inserted.",
        items={"required": ["step"], "properties": {"step": {"type": "integer", "minimum": 0}}}))
    world: WorldRef | None = field(default=None, metadata=_js(
        description="The world the episode ran in: shipped name or file path, and its sha256; absent for "
                    "the default paper world."))
    reasoner: dict[str, Any] | None = field(default=None, metadata=_js(
        description="Engine and semantics the planner reasoned with.",
        properties={"engine": {"type": "string"}, "ambiguity": {"enum": ["blocking", "propagation"]},
                    "team_defeat": {"type": "boolean"}, "well_founded": {"type": "boolean"}}))
    perceived: tuple[str, ...] | None = field(default=None, metadata=_js(
        description="Predicates the scenario perceives (the rest of the facts are ground truth or "
                    "exogenous)."))
    meta: dict[str, Any] = field(default_factory=dict, metadata=_js(
        description="Free-form diagnostics (planner trees, agent and scenario settings); no analysis "
                    "reads it."))
    schema: str = field(default=SCHEMA, metadata=_js(const=SCHEMA, required=True))

    @property
    def agent(self) -> str:
        return self.run.agent

    @property
    def experiment(self) -> str:
        return self.run.experiment

    @property
    def cushion(self) -> float:
        return self.interpretation.cushion

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "schema": SCHEMA,
            "id": self.id,
            "run": self.run.to_json(),
            "task": self.task.to_json(),
            "seed": self.seed,
            "lawset": self.lawset.to_json(),
            "amendments": [a.to_json() for a in self.amendments],
            "interpretation": self.interpretation.to_json(),
        }
        if self.world is not None:
            d["world"] = self.world.to_json()
        if self.reasoner is not None:
            d["reasoner"] = dict(self.reasoner)
        if self.perceived is not None:
            d["perceived"] = list(self.perceived)
        d["steps"] = [s.to_json() for s in self.steps]
        d["outcome"] = self.outcome.to_json()
        if self.meta:
            d["meta"] = dict(self.meta)
        return d

    def to_line(self) -> str:
        """The record as one JSON line (no newline inside, ``\\n`` at the end)."""
        return json.dumps(self.to_json(), separators=(",", ":"), allow_nan=False) + "\n"

    @staticmethod
    def from_json(obj: Any) -> Episode:
        """Build from a decoded JSON object; raises :class:`SchemaError` with the JSON path."""
        return _episode(obj)


# --------------------------------------------------------------------------------------------
# fast structural decoding (raises SchemaError with a JSON path)
# --------------------------------------------------------------------------------------------
def _lawset_ref(v: Any, p: str, with_step: bool) -> LawsetRef:
    d = _obj(v, p)
    step = _int(_req(d, "step", p), f"{p}.step") if with_step else None
    rules = tuple(_str(r, f"{p}.rules[{i}]") for i, r in enumerate(_list(d.get("rules", []), p)))
    return LawsetRef(
        _str(_req(d, "path", p), f"{p}.path"),
        _sha(_req(d, "sha256", p), f"{p}.sha256"),
        step,
        rules,
    )


def _task(v: Any, p: str) -> Task:
    d = _obj(v, p)
    return Task(
        start_cell=_cell(_req(d, "start_cell", p), f"{p}.start_cell"),
        goal_cell=_cell(_req(d, "goal_cell", p), f"{p}.goal_cell"),
        goal_xy=_xy(_req(d, "goal_xy", p), f"{p}.goal_xy"),
        start_xy=_opt_xy(d.get("start_xy"), f"{p}.start_xy"),
        name=_opt_str(d.get("name"), f"{p}.name"),
    )


def _interp(v: Any, p: str) -> PlannerInterp:
    d = _obj(v, p)
    cushion = _coord(d.get("cushion", 0.0), f"{p}.cushion")
    if cushion < 0:
        raise SchemaError("cushion must be >= 0", f"{p}.cushion")
    return PlannerInterp(
        _str(_req(d, "name", p), f"{p}.name"),
        cushion,
        _opt_str(d.get("body"), f"{p}.body"),
        _opt_str(d.get("timing"), f"{p}.timing"),
    )


def _conclusion(v: Any, p: str) -> Conclusion:
    d = _obj(v, p)
    tag = _str(d.get("tag", "+d"), f"{p}.tag")
    if tag not in ("+d", "+D"):
        raise SchemaError(f"tag must be '+d' or '+D', got {tag!r}", f"{p}.tag")
    return Conclusion(_str(_req(d, "literal", p), f"{p}.literal"), _opt_str(d.get("rule"), f"{p}.rule"), tag)


_CONCLUSIONS: dict[tuple[str, str | None, str], Conclusion] = {}


def _fconclusions(v: Any, p: str) -> tuple[Conclusion, ...]:
    if type(v) is not list:
        _list(v, f"{p}.conclusions")
    out = []
    get = _CONCLUSIONS.get
    for i, c in enumerate(v):
        try:  # a hit means the same (literal, rule, tag) was validated before
            hit = get((c["literal"], c.get("rule"), c.get("tag", "+d")))
        except (TypeError, KeyError, AttributeError):
            hit = None
        if hit is None:
            hit = _conclusion(c, f"{p}.conclusions[{i}]")
            if len(_CONCLUSIONS) < 65536:
                _CONCLUSIONS[(hit.literal, hit.rule, hit.tag)] = hit
        out.append(hit)
    return tuple(out)


def _event(v: Any, p: str) -> Event:
    d = _obj(v, p)
    typ = _str(_req(d, "type", p), f"{p}.type")
    return Event(typ, tuple((k, x) for k, x in d.items() if k != "type"))


_STEP_REQUIRED = ("t", "xy_before", "xy_after", "sign", "facts", "conclusions", "frozen", "action")


def _facts(v: Any, p: str) -> tuple[str, ...]:
    """A step's ``facts``: an array of strings."""
    if type(v) is not list or (v and set(map(type, v)) != _STR):
        for i, f in enumerate(_list(v, f"{p}.facts")):
            _str(f, f"{p}.facts[{i}]")
    return tuple(v)


#: A step's facts and conclusions, already checked (:mod:`ddlc.episodes.splice`).
Known = tuple[tuple[str, ...], tuple[Conclusion, ...]]


def _step(d: Any, p: str, known: Known | None = None) -> Step:
    """A step from its JSON object; ``known``: its facts and conclusions, read already (then
    ``d`` holds neither)."""
    if type(d) is not dict:
        _obj(d, p)
    try:
        t, xb, xa, sign, frozen, action = (
            d["t"], d["xy_before"], d["xy_after"], d["sign"], d["frozen"], d["action"])
        if known is None:
            facts, concl = d["facts"], d["conclusions"]
    except KeyError:
        for k in _STEP_REQUIRED:
            if k not in d:
                raise SchemaError(f"missing required field {k!r}", p) from None
        raise
    if type(t) is not int:
        _int(t, f"{p}.t")
    if sign is not None and type(sign) is not str:
        _str(sign, f"{p}.sign")
    if known is None:
        facts = _facts(facts, p)
    if type(frozen) is not bool:
        _bool(frozen, f"{p}.frozen")
    if action is not None:
        if (type(action) is list and len(action) == 4 and set(map(type, action)) <= _NUMSET
                and -_M <= min(action) and max(action) <= _M and (s := sum(action)) == s):
            action = (float(action[0]), float(action[1]), float(action[2]), float(action[3]))
        else:
            action = _vec(action, 4, f"{p}.action")
    get = d.get
    trace = get("trace")
    if trace is not None:
        trace = _fpoints(trace, p, "trace")
    pred = get("predicted_xy")
    perc = get("perceived_xy")
    events = get("events")
    timings = get("timings")
    rms = pms = None
    if timings:
        if type(timings) is not dict:
            _obj(timings, f"{p}.timings")
        rms = timings.get("reasoning_ms")
        pms = timings.get("planning_ms")
        if rms is not None and (type(rms) is not float or rms - rms != 0):
            rms = _num(rms, f"{p}.timings.reasoning_ms")
        if pms is not None and (type(pms) is not float or pms - pms != 0):
            pms = _num(pms, f"{p}.timings.planning_ms")
    # the rest poses, after the fields above as before: two floats each, else the checked path
    # (which also takes integers)
    if (type(xb) is list and type(xa) is list and len(xb) == 2 and len(xa) == 2
            and type(a := xb[0]) is float and type(b := xb[1]) is float
            and -_M <= a <= _M and -_M <= b <= _M
            and type(a := xa[0]) is float and type(b := xa[1]) is float
            and -_M <= a <= _M and -_M <= b <= _M):
        xb, xa = (xb[0], xb[1]), (xa[0], xa[1])
    else:
        xb, xa = _fxy(xb, p, "xy_before"), _fxy(xa, p, "xy_after")
    facts, conclusions = (facts, _fconclusions(concl, p)) if known is None else known
    return Step(
        t,
        xb,
        xa,
        sign,
        facts,
        conclusions,
        frozen,
        action,
        trace,
        None if pred is None else _fxy(pred, p, "predicted_xy"),
        None if perc is None else _fxy(perc, p, "perceived_xy"),
        ()
        if not events
        else tuple(_event(e, f"{p}.events[{i}]") for i, e in enumerate(_list(events, f"{p}.events"))),
        rms,
        pms,
    )


def _outcome(v: Any, p: str) -> Outcome:
    d = _obj(v, p)
    fc = d.get("final_cell")
    grs = d.get("goal_reached_step")
    return Outcome(
        final_xy=_xy(_req(d, "final_xy", p), f"{p}.final_xy"),
        steps=_int(_req(d, "steps", p), f"{p}.steps"),
        final_cell=None if fc is None else _cell(fc, f"{p}.final_cell", minimum=-1),
        terminated=_opt_str(d.get("terminated"), f"{p}.terminated"),
        goal_reached_step=None if grs is None else _int(grs, f"{p}.goal_reached_step"),
    )


def _world_ref(v: Any, p: str) -> WorldRef:
    d = _obj(v, p)
    return WorldRef(_str(_req(d, "path", p), f"{p}.path"), _sha(_req(d, "sha256", p), f"{p}.sha256"))


def _strings(v: Any, p: str) -> tuple[str, ...]:
    return tuple(_str(x, f"{p}[{i}]") for i, x in enumerate(_list(v, p)))


def _v1_perceived(meta: dict[str, Any]) -> tuple[str, ...] | None:
    sc = meta.get("scenario")
    got = sc.get("perceived") if isinstance(sc, dict) else None
    return _strings(got, "$.meta.scenario.perceived") if isinstance(got, list) else None


def _episode(obj: Any, known: Sequence[Known] | None = None) -> Episode:
    """An episode from its JSON object; ``known``: each step's facts and conclusions, read
    already (see :func:`_step`)."""
    d = _obj(obj, "$")
    schema = d.get("schema")
    if schema != SCHEMA and schema != SCHEMA_V1:
        raise SchemaError(f"unsupported episode schema {schema!r} (this ddlc reads {SCHEMA!r} and"
                          f" {SCHEMA_V1!r})", "$.schema")
    raw_steps = _list(_req(d, "steps", "$"), "$")
    ks = known if known is not None else [None] * len(raw_steps)
    steps = tuple(_step(s, f"$.steps[{i}]", k) for i, (s, k) in enumerate(zip(raw_steps, ks, strict=True)))
    for i, s in enumerate(steps):
        if s.t != i:
            raise SchemaError(f"steps must be numbered 0,1,2,...; found t={s.t}", f"$.steps[{i}].t")
    world = d.get("world")
    world_ref = None if world is None else _world_ref(world, "$.world")
    reasoner = d.get("reasoner")
    reasoner = None if reasoner is None else dict(_obj(reasoner, "$.reasoner"))
    meta = dict(_obj(d.get("meta", {}), "$.meta"))
    if schema == SCHEMA:
        run = RunSpec.from_json(_req(d, "run", "$"), "$.run")
        perc = d.get("perceived")
        perceived = None if perc is None else _strings(perc, "$.perceived")
    else:
        run = run_spec_of_v1(_str(_req(d, "agent", "$"), "$.agent"),
                             _str(_req(d, "experiment", "$"), "$.experiment"), meta, reasoner,
                             None if world_ref is None else world_ref.path)
        perceived = _v1_perceived(meta)
    return Episode(
        id=_str(_req(d, "id", "$"), "$.id"),
        run=run,
        task=_task(_req(d, "task", "$"), "$.task"),
        seed=_int(_req(d, "seed", "$"), "$.seed"),
        lawset=_lawset_ref(_req(d, "lawset", "$"), "$.lawset", with_step=False),
        interpretation=_interp(_req(d, "interpretation", "$"), "$.interpretation"),
        steps=steps,
        outcome=_outcome(_req(d, "outcome", "$"), "$.outcome"),
        amendments=tuple(
            _lawset_ref(a, f"$.amendments[{i}]", with_step=True)
            for i, a in enumerate(_list(d.get("amendments", []), "$.amendments"))
        ),
        world=world_ref,
        reasoner=reasoner,
        perceived=perceived,
        meta=meta,
        schema=schema,
    )


# --------------------------------------------------------------------------------------------
# full JSON Schema validation (optional, slower)
# --------------------------------------------------------------------------------------------
@lru_cache(maxsize=2)
def json_schema(version: str = SCHEMA) -> dict[str, Any]:
    """The shipped JSON Schema of ``ddlc.episode/2`` (or of ``version``)."""
    schema: dict[str, Any] = json.loads(SCHEMA_FILES[version].read_text(encoding="utf-8"))
    return schema


@lru_cache(maxsize=2)
def _validator(version: str) -> Any:
    import jsonschema

    cls = jsonschema.validators.validator_for(json_schema(version))
    return cls(json_schema(version))


def validate_json(obj: Any) -> None:
    """Validate a decoded record against the JSON Schema of its version; raises :class:`SchemaError`."""
    version = obj.get("schema") if isinstance(obj, dict) else None
    if not isinstance(version, str) or version not in SCHEMA_FILES:
        raise SchemaError(f"unsupported episode schema {version!r} (this ddlc reads {SCHEMA!r} and"
                          f" {SCHEMA_V1!r})", "$.schema")
    errors = sorted(_validator(version).iter_errors(obj), key=lambda e: list(e.absolute_path))
    if errors:
        e = errors[0]
        path = "$" + "".join(f"[{x}]" if isinstance(x, int) else f".{x}" for x in e.absolute_path)
        raise SchemaError(e.message, path)


__all__ = [
    "Conclusion", "EVENT_TYPES", "Episode", "Event", "LawsetRef", "Outcome", "PlannerInterp", "RunSpec",
    "SCHEMA", "SCHEMA_FILE", "SCHEMA_FILES", "SCHEMA_V1", "SchemaError", "Step", "Task", "json_schema",
    "lawset_ref", "validate_json", "WorldRef",
]


def lawset_ref(law: Any, step: int | None = None) -> LawsetRef:
    """The identity to log for a loaded ``Lawset`` (from ``ddlc.load_lawset``).

    ``step`` marks a lawset inserted at run time; the rule labels it defines are listed.
    """
    rules = tuple(dict.fromkeys(r.label for r in law.theory.rules)) if step is not None else ()
    return LawsetRef(str(law.path), law.sha256, step, rules)
