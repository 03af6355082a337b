"""The JSON Schema of ``ddlc.episode/2``, derived from the dataclasses of
:mod:`ddlc.episodes.schema` and :class:`~ddlc.episodes.runspec.RunSpec`.

The annotations give the types, the nesting and which fields are required (no default) or
nullable (``| None``); a field's ``metadata["json"]`` adds what a type cannot say (bounds, enums,
descriptions, the JSON name, a nested group such as ``timings``).  ``episode.schema.json`` is this
output, checked in (``tests/test_episode_contract.py`` compares them); rewrite it with
``python -m ddlc.episodes.derive``.
"""

from __future__ import annotations

import json
import typing
from dataclasses import MISSING, fields, is_dataclass
from typing import Any

from ddlc.episodes import runspec
from ddlc.episodes import schema as S

#: The $defs name of each record type (``RunSpec`` is inlined: its schema is its own module's).
NAMES: dict[type, str] = {S.Task: "task", S.LawsetRef: "lawset", S.PlannerInterp: "interpretation",
                          S.Conclusion: "conclusion", S.Event: "event", S.Step: "step",
                          S.Outcome: "outcome", S.WorldRef: "world"}
#: Record types whose objects take no other fields.
CLOSED = {S.WorldRef}
_SCALARS = {str: "string", int: "integer", float: "number", bool: "boolean"}


def _kinds() -> dict[str, dict[str, Any]]:
    """The named value kinds fields refer to (``metadata["json"]["kind"]``)."""
    from ddlc.lower.world import BODIES, HISTORY_TIMINGS, MAX_CELLS

    return {"cell": {"minimum": 0, "maximum": MAX_CELLS - 1},
            "cell_or_off": {"minimum": -1, "maximum": MAX_CELLS - 1},
            "sha256": {"$ref": "#/$defs/sha256"},
            "body": {"enum": list(BODIES)},
            "timing": {"enum": list(HISTORY_TIMINGS)}}


def _nullable(s: dict[str, Any]) -> dict[str, Any]:
    if "enum" in s:
        return {**s, "enum": [*s["enum"], None]}
    if isinstance(s.get("type"), str):
        return {**s, "type": [s["type"], "null"]}
    return {"anyOf": [s, {"type": "null"}]}


def _of(hint: Any) -> dict[str, Any]:
    """The schema of a value annotated ``hint``."""
    args = typing.get_args(hint)
    if type(None) in args:
        (inner,) = [a for a in args if a is not type(None)]
        return _nullable(_of(inner))
    if hint == S.XY:
        return {"$ref": "#/$defs/xy"}
    if typing.get_origin(hint) is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return {"type": "array", "items": _of(args[0])}
        return {"type": "array", "items": _of(args[0]), "minItems": len(args), "maxItems": len(args)}
    if typing.get_origin(hint) is dict:
        return {"type": "object"}
    if hint in NAMES:
        return {"$ref": f"#/$defs/{NAMES[hint]}"}
    if hint is runspec.RunSpec:
        return {**runspec.json_schema(), "description": RUN_DESCRIPTION}
    return {"type": _SCALARS[hint]}


def _field(hint: Any, extra: dict[str, Any], kinds: dict[str, dict[str, Any]]) -> dict[str, Any]:
    s = _of(hint)
    kind = kinds.get(extra.get("kind", ""), {})
    if "$ref" in kind:  # a string of a named form (a sha256)
        s = kind if s.get("type") == "string" else _nullable(kind)
    elif "enum" in kind:
        s = {"enum": kind["enum"] + ([None] if "null" in s.get("type", []) else [])}
    else:
        s.update(kind)
    if "items" in extra:  # more about the array's items: their ref with added constraints
        s["items"] = {"allOf": [s["items"]], **extra["items"]}
    for k in ("const", "enum"):  # the value itself is given: no type to add
        if k in extra:
            s = {k: extra[k]}
    s.update({k: v for k, v in extra.items() if k in ("minimum", "minLength", "description", "properties")})
    return s


def record(cls: type) -> dict[str, Any]:
    """The object schema of a record dataclass."""
    kinds = _kinds()
    hints = typing.get_type_hints(cls)
    props: dict[str, Any] = {}
    required: list[str] = []
    for f in fields(cls):
        extra: dict[str, Any] = dict(f.metadata.get("json", {}))
        if "fields" in extra:  # data held as (key, value) pairs: the keys are the object's fields
            props.update(extra["fields"])
            continue
        name = extra.get("name", f.name)
        s = _field(hints[f.name], extra, kinds)
        if "group" in extra:
            group = props.setdefault(extra["group"], {"type": "object", "properties": {}})
            group["properties"][name] = s
            continue
        props[name] = s
        if extra.get("required", f.default is MISSING and f.default_factory is MISSING):
            required.append(name)
    out: dict[str, Any] = {"type": "object"}
    if required:
        out["required"] = required
    if cls in CLOSED:
        out["additionalProperties"] = False
    out["properties"] = props
    return out


def episode_schema() -> dict[str, Any]:
    """The JSON Schema of ``ddlc.episode/2`` (what ``episode.schema.json`` holds)."""
    top = record(S.Episode)
    first = "schema"  # the record's tag leads, as in every line
    top["required"].sort(key=lambda k: k != first)
    top["properties"] = {first: top["properties"].pop(first), **top["properties"]}
    defs: dict[str, Any] = {
        "xy": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        "sha256": {"type": "string", "pattern": "^[0-9a-f]{64}$"},
    }
    for cls, name in NAMES.items():
        assert is_dataclass(cls)
        defs[name] = record(cls)
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://ddlc.dev/schemas/ddlc.episode-2.json", "title": S.SCHEMA,
            "description": "One finished episode of a legislated planner: one JSON object per line "
                           "of an episodes.jsonl file. See docs/episodes.md.",
            **top, "$defs": defs}


RUN_DESCRIPTION = "The run's identity (RunSpec): every episode of one run has the same; analyses group by it."


def text() -> str:
    """``episode.schema.json``'s text."""
    return json.dumps(episode_schema(), indent=2, ensure_ascii=False) + "\n"


if __name__ == "__main__":  # pragma: no cover
    S.SCHEMA_FILE.write_text(text(), encoding="utf-8")
    print(f"wrote {S.SCHEMA_FILE}")
