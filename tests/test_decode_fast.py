"""The decoder's bulk checks (a trace's points, a step's rest poses and stroke) decide as the
per-value checks do: the same tuple of floats, or the same error at the same JSON path."""

from __future__ import annotations

import math
from typing import Any

from episode_builders import step
from hypothesis import given, settings
from hypothesis import strategies as st

from ddlc.episodes import SchemaError
from ddlc.episodes import schema as S
from ddlc.episodes import values as V
from ddlc.lower.world import MAX_COORD

#: Coordinates a log may hold, and the values it may not: past the bound, non-finite, not a
#: number (a boolean is not a number here, as in the schema), or not a pair.
good = st.one_of(st.floats(-MAX_COORD, MAX_COORD, allow_nan=False), st.integers(-1000, 1000),
                 st.sampled_from([MAX_COORD, -MAX_COORD, 0.0, -0.0]))
bad = st.sampled_from([math.nextafter(MAX_COORD, math.inf), -1000.5, 1e308, math.nan, math.inf, -math.inf,
                       10**400, True, False, None, "0.1", [], {}, [0.0], [0.0, 0.0, 0.0]])


@st.composite
def spoiled(draw: st.DrawFn, n: int | None = None) -> Any:
    """A list of pairs of good coordinates (``n`` numbers instead, when given), one of them
    spoiled half the time: a bad value in place of one number or one pair."""
    if n is None:
        v: list[Any] = draw(st.lists(st.lists(good, min_size=2, max_size=2), max_size=30))
    else:
        v = draw(st.lists(good, min_size=n, max_size=n))
    if v and draw(st.booleans()):
        i = draw(st.integers(0, len(v) - 1))
        if n is None and draw(st.booleans()):
            v[i][draw(st.integers(0, 1))] = draw(bad)
        else:
            v[i] = draw(bad)
    return v


trace = st.one_of(spoiled(), bad)
pair = st.one_of(spoiled(2), bad)
stroke = st.one_of(st.none(), spoiled(4), bad)


def _outcome(f: Any, *args: Any) -> tuple[str, Any]:
    try:
        got = f(*args)
    except SchemaError as e:
        return "error", (str(e), e.path)
    return "ok", got


def _checked_points(v: Any, p: str) -> tuple[tuple[float, float], ...]:
    """The per-point path: each point through the checked helpers."""
    return tuple(V._xy(q, f"{p}.trace[{i}]") for i, q in enumerate(V._list(v, f"{p}.trace")))


def _same(a: tuple[str, Any], b: tuple[str, Any]) -> bool:
    if a[0] != b[0]:
        return False
    if a[0] == "ok":  # equal values, every one a float (an integer is converted)
        return repr(a[1]) == repr(b[1]) and all(type(x) is float for pt in a[1] or () for x in pt)
    return bool(a == b)


@settings(max_examples=600, deadline=None)
@given(trace)
def test_a_trace_is_read_in_bulk_as_point_by_point(v: Any) -> None:
    assert _same(_outcome(V._fpoints, v, "$.steps[0]", "trace"), _outcome(_checked_points, v, "$.steps[0]"))


def _step_dict(**fields: Any) -> dict[str, Any]:
    d = step(0, (-0.13, -0.13), (-0.13, 0.0), in_cell=0).to_json()
    d["action"] = [0.0, 0.1, 0.2, 0.3]
    d.update(fields)
    return d


def _checked_step(d: dict[str, Any]) -> tuple[Any, ...]:
    """What the per-value checks make of the rest poses and the stroke."""
    p = "$.steps[0]"
    action = d["action"]
    return (None if action is None else V._vec(action, 4, f"{p}.action"),
            V._xy(d["xy_before"], f"{p}.xy_before"), V._xy(d["xy_after"], f"{p}.xy_after"))


@settings(max_examples=600, deadline=None)
@given(pair, pair, stroke)
def test_rest_poses_and_the_stroke_are_read_as_value_by_value(before: Any, after: Any, action: Any) -> None:
    d = _step_dict(xy_before=before, xy_after=after, action=action)
    fast = _outcome(lambda: (lambda s: (s.action, s.xy_before, s.xy_after))(S._step(d, "$.steps[0]")))
    slow = _outcome(_checked_step, d)
    assert fast[0] == slow[0], (fast, slow)
    if fast[0] == "ok":
        assert repr(fast[1]) == repr(slow[1])
    else:
        assert fast == slow


def test_a_record_with_two_bad_fields_names_the_one_it_named_before() -> None:
    """The stroke is checked before the rest poses (as the per-field decoder did)."""
    d = _step_dict(xy_before=["x", 0.0], action=[True, 0.0, 0.0, 0.0])
    kind, (msg, path) = _outcome(S._step, d, "$.steps[0]")
    assert kind == "error" and path == "$.steps[0].action[0]", msg
