"""The fast decoder (``Episode.from_json``) and the shipped JSON Schemas describe one format: a
record with one value replaced by a value of another JSON type, or with one required field
removed, is refused by both or accepted by both.

Two leniencies of the decoder are by design and left out: it reads ``null`` in an optional field
as the field's absence, and it leaves ``reasoner``, ``events`` and ``timings`` to the code that
uses them (a bad proof option is refused when the reasoner is built, at the episode's line).
"""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path
from typing import Any

import pytest
from episode_builders import episode, paper_ref, r11_ref, step

from ddlc.episodes import Conclusion, Episode, RunSpec, SchemaError, validate_json
from ddlc.episodes.schema import json_schema

LOGS = Path(__file__).resolve().parent / "data" / "v1"


def _v2() -> dict[str, Any]:
    s0 = step(0, (-0.13, -0.13), (-0.13, 0.0), in_cell=0, predicted=(-0.12, 0.0),
              conclusions=[("[O]~in_cell(4)", "R2")], trace=[(-0.13, -0.06)],
              events=[{"type": "sign_changed", "from": "white", "to": "yellow"}])
    s1 = step(1, (-0.13, 0.0), (-0.13, 0.13), in_cell=3, frozen=True)
    ep = episode([s0, s1], lawset=paper_ref(), amendments=[r11_ref(1)],
                 run=RunSpec("social", "baseline", noise=0.015, noise_model="t", samples=64))
    d = ep.to_json()
    d["world"] = {"path": "paper", "sha256": "0" * 64}
    d["reasoner"] = {"engine": "native", "ambiguity": "blocking", "team_defeat": True}
    d["perceived"] = ["in_cell"]
    return d


def _v1() -> dict[str, Any]:
    """A record main wrote (two of its decisions; its meta without the planner's trees)."""
    d = json.loads(next(iter(sorted(LOGS.glob("*.jsonl")))).read_text().splitlines()[0])
    d["steps"] = d["steps"][:2]
    d["meta"] = {k: v for k, v in d["meta"].items() if k != "plans"}
    return d


RECORDS = {"v2": _v2(), "v1": _v1()}
OTHERS = ["x", None, 1.5, -7, True, [], {}, [1, 2]]
#: Left to their consumers (see the module docstring).
CONSUMED_LATER = {"meta", "reasoner", "events", "timings"}
#: Optional fields: ``null`` there is read as absent.
OPTIONAL = {"start_xy", "name", "body", "timing", "final_cell", "terminated", "goal_reached_step",
            "world", "perceived", "trace", "amendments", "predicted_xy", "perceived_xy", "rules"}


def _paths(d: Any, at: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [at] if at else []
    if isinstance(d, dict):
        for k, v in d.items():
            if k in CONSUMED_LATER:
                continue
            out += _paths(v, (*at, k))
    elif isinstance(d, list):
        for i, v in enumerate(d[:2]):
            out += _paths(v, (*at, i))
    return out


def _set(d: Any, path: tuple[Any, ...], value: Any) -> None:
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = value


def _get(d: Any, path: tuple[Any, ...]) -> Any:
    for k in path:
        d = d[k]
    return d


def _verdicts(obj: Any) -> tuple[bool, bool]:
    try:
        Episode.from_json(obj)
        decoded = True
    except SchemaError:
        decoded = False
    try:
        validate_json(obj)
        valid = True
    except SchemaError:
        valid = False
    return decoded, valid


def _same_kind(a: Any, b: Any) -> bool:
    num = (int, float)
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b)
    return type(a) is type(b) or (isinstance(a, num) and isinstance(b, num) and type(a) is float)


@pytest.mark.parametrize("version", sorted(RECORDS))
def test_the_reference_records_are_valid(version: str) -> None:
    assert _verdicts(RECORDS[version]) == (True, True)


@pytest.mark.parametrize("version", sorted(RECORDS))
def test_decoder_and_schema_agree_on_a_value_of_another_type(version: str) -> None:
    base = RECORDS[version]
    tried = 0
    for path in _paths(base):
        for value in OTHERS:
            if _same_kind(_get(base, path), value) or (value is None and path[-1] in OPTIONAL):
                continue
            rec = copy.deepcopy(base)
            _set(rec, path, value)
            decoded, valid = _verdicts(rec)
            assert decoded == valid, (path, value, decoded, valid)
            tried += 1
    assert tried > 300  # every field of the record, every other kind of value


@pytest.mark.parametrize("version", sorted(RECORDS))
def test_decoder_and_schema_agree_on_every_required_field(version: str) -> None:
    schema = json_schema(RECORDS[version]["schema"])
    for field in schema["required"]:
        rec = copy.deepcopy(RECORDS[version])
        del rec[field]
        assert _verdicts(rec) == (False, False), field


def test_the_shipped_schema_is_the_one_derived_from_the_dataclasses() -> None:
    from ddlc.episodes import derive

    shipped = Path(derive.S.SCHEMA_FILE).read_text(encoding="utf-8")
    assert shipped == derive.text(), "rerun: python -m ddlc.episodes.derive"


@dataclasses.dataclass(frozen=True)
class Probe:
    """A record type made for the test below."""

    cell: int = dataclasses.field(metadata={"json": {"kind": "cell", "description": "a cell"}})
    where: tuple[float, float] = (0.0, 0.0)
    ms: float | None = dataclasses.field(default=None, metadata={"json": {"group": "timings", "minimum": 0}})
    tags: tuple[str, ...] = ()
    conclusion: Conclusion | None = None
    sha: str = dataclasses.field(default="", metadata={"json": {"kind": "sha256"}})


def test_the_derived_schema_follows_the_annotations_and_the_field_metadata() -> None:
    """Types, required and nullable fields, nested records and metadata, on a record made here."""
    from ddlc.episodes import derive
    from ddlc.lower.world import MAX_CELLS

    s = derive.record(Probe)
    assert s["required"] == ["cell"]
    p = s["properties"]
    assert p["cell"] == {"type": "integer", "minimum": 0, "maximum": MAX_CELLS - 1, "description": "a cell"}
    assert p["where"] == {"$ref": "#/$defs/xy"}
    assert p["timings"] == {"type": "object",
                            "properties": {"ms": {"type": ["number", "null"], "minimum": 0}}}
    assert p["tags"] == {"type": "array", "items": {"type": "string"}}
    assert p["conclusion"] == {"anyOf": [{"$ref": "#/$defs/conclusion"}, {"type": "null"}]}
    assert p["sha"] == {"$ref": "#/$defs/sha256"}
    full = derive.episode_schema()
    for cls, name in derive.NAMES.items():  # every record type's every field is in its schema
        props = full["$defs"][name]["properties"]
        grouped = {k for v in props.values() if isinstance(v, dict) for k in v.get("properties", {})}
        for f in dataclasses.fields(cls):
            meta = f.metadata.get("json", {})
            assert "fields" in meta or meta.get("name", f.name) in set(props) | grouped, (name, f.name)
