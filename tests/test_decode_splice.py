"""The reader's fast path (:mod:`ddlc.episodes.splice`) reads a line as the full decode does:
the same episode, or None and then the full decode's own answer and error message."""

from __future__ import annotations

import json
from typing import Any

import pytest
from episode_builders import episode, step
from hypothesis import given, settings
from hypothesis import strategies as st

from ddlc.episodes import Episode, SchemaError, splice
from ddlc.episodes import log as L

FACTS = ["cube", "sign(white)", "sign(red)", "in_cell(4)", "visited(1)", "~moving"]
CONCLUSIONS = [("[O]~in_cell(4)", "R2"), ("[P]in_cell(5)", None), ("[O]~moving", "R6")]


@st.composite
def lines(draw: st.DrawFn) -> bytes:
    """A written episode line, spoiled half the time: a span moved, doubled, put elsewhere or
    faked, a field mistyped, bytes cut or replaced."""
    n = draw(st.integers(0, 4))
    steps = [step(t, (-0.13, -0.13 + 0.01 * t), (-0.13, -0.12 + 0.01 * t),
                  facts=draw(st.lists(st.sampled_from(FACTS), max_size=4)),
                  conclusions=draw(st.lists(st.sampled_from(CONCLUSIONS), max_size=3)),
                  trace=draw(st.sampled_from([None, [(-0.13, -0.125)]])),
                  events=draw(st.sampled_from([(), ({"type": "note", "facts": ["cube"]},)])))
             for t in range(n)]
    raw = episode(steps).to_line().encode()
    spoil = draw(st.sampled_from(["none"] * 6 + [
        "order", "late_conclusions", "late_facts", "meta_span", "nan", "infinity", "bad_fact",
        "bad_conclusion", "fake_key", "cut", "bytes", "no_conclusions", "bom"]))
    d: Any = json.loads(raw)
    if spoil == "order" and d["steps"]:  # conclusions before facts: not cut, read in full
        s = d["steps"][0]
        d["steps"][0] = {"conclusions": s.pop("conclusions"), **s}
    elif spoil == "late_conclusions" and d["steps"]:  # a second key after the span wins
        d["steps"][-1]["zz"] = 1
        raw = json.dumps(d, separators=(",", ":")).encode().replace(b'"zz":1', b'"conclusions":[]')
        return raw + b"\n"
    elif spoil == "late_facts" and d["steps"]:
        raw = json.dumps(d, separators=(",", ":")).encode()
        return raw.replace(b',"events":', b',"facts":["x"],"events":', 1) + b"\n"
    elif spoil == "meta_span":
        d["meta"] = {"facts": ["cube"], "conclusions": [], "frozen": False}
    elif spoil == "nan" and d["steps"]:
        d["steps"][0]["reasoning"] = float("nan")
    elif spoil == "infinity" and d["steps"]:
        d["steps"][0]["timings"]["reasoning_ms"] = float("inf")
    elif spoil == "bad_fact" and d["steps"]:
        d["steps"][-1]["facts"] = ["cube", draw(st.sampled_from([1, None, ["x"], {}]))]
    elif spoil == "bad_conclusion" and d["steps"]:
        d["steps"][-1]["conclusions"] = [draw(st.sampled_from(
            [{"literal": 1}, {"rule": "R1"}, {"literal": "x", "tag": "+x"}, "x", {"literal": "x", "z": 1}]))]
    elif spoil == "no_conclusions" and d["steps"]:
        del d["steps"][0]["conclusions"]
    elif spoil == "fake_key" and d["steps"]:  # a key that ends in "facts" holds the span
        raw = json.dumps(d, separators=(",", ":")).encode()
        return raw.replace(b',"frozen":', b',"a\\"facts":[],"conclusions":[],"frozen":', 1) + b"\n"
    raw = json.dumps(d, separators=(",", ":"), allow_nan=True).encode() + b"\n"
    if spoil == "cut":
        raw = raw[: draw(st.integers(0, len(raw)))]
    elif spoil == "bytes" and raw:
        i = draw(st.integers(0, len(raw) - 1))
        new = draw(st.sampled_from([b"]", b"}", b",", b'"', b"\\", b"\xff", b"NaN", b"0"]))
        raw = raw[:i] + new + raw[i + 1:]
    elif spoil == "bom":
        raw = b"\xef\xbb\xbf" + raw
    return raw


def _full(raw: bytes, monkeypatch: pytest.MonkeyPatch) -> tuple[str, Any]:
    with monkeypatch.context() as m:
        m.setattr(splice, "episode", lambda raw: None)
        return _read(raw)


def _read(raw: bytes) -> tuple[str, Any]:
    try:
        return "ok", L._decode(raw, False)
    except L._BadLine as e:
        return "bad", str(e)


@settings(max_examples=800, deadline=None)
@given(lines())
def test_the_fast_path_reads_a_line_as_the_full_decode(raw: bytes) -> None:
    mp = pytest.MonkeyPatch()
    assert _read(raw) == _full(raw, mp)
    fast = splice.episode(raw)
    if fast is not None:  # whatever it reads is what the full decode reads
        assert fast == Episode.from_json(json.loads(raw))


def test_a_written_line_takes_the_fast_path() -> None:
    s = step(0, (-0.13, -0.13), (-0.13, -0.1), conclusions=[CONCLUSIONS[0]])
    raw = episode([s, step(1, (-0.13, -0.1), (-0.13, -0.05))]).to_line().encode()
    got = splice.episode(raw)
    assert got is not None and got == Episode.from_json(json.loads(raw))
    assert splice.episode(raw) == got  # the second time from the memo


def test_a_bad_span_is_never_remembered() -> None:
    bad = episode([step(0, (-0.13, -0.13), (-0.13, -0.1), facts=["cube"])]).to_line().encode()
    bad = bad.replace(b'"facts":["cube"]', b'"facts":[1]')
    assert splice.episode(bad) is None
    with pytest.raises(SchemaError):
        Episode.from_json(json.loads(bad))
    assert not any(b'"facts":[1]' in k for k in splice._spans)
