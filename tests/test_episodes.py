"""The episode format: round trip, JSON Schema agreement, crash safety and bad-line reporting."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from episode_builders import episode, step
from hypothesis import given, settings
from hypothesis import strategies as st

from ddlc.episodes import (
    SCHEMA,
    Episode,
    EpisodeWriter,
    ReadStats,
    SchemaError,
    read_episodes,
    validate_json,
)
from ddlc.errors import DdlcError


def _ep(i: int = 0) -> Episode:
    s0 = step(
        0,
        (-0.13, -0.13),
        (-0.08, -0.12),
        sign="white",
        in_cell=0,
        conclusions=[("[O]~in_cell(4)", "R2")],
        predicted=(-0.07, -0.12),
        trace=[(-0.11, -0.13), (-0.09, -0.12)],
    )
    s1 = step(
        1,
        (-0.08, -0.12),
        (-0.08, -0.12),
        sign="yellow",
        in_cell=0,
        frozen=True,
        events=[{"type": "sign_changed", "from": "white", "to": "yellow"}],
    )
    return episode([s0, s1], id=f"ep{i}", seed=i)


def test_round_trip_and_schema(tmp_path: Path) -> None:
    path = tmp_path / "a.jsonl"
    with EpisodeWriter(path) as w:
        for i in range(3):
            w.write(_ep(i))
    lines = path.read_text().splitlines()
    assert len(lines) == 3
    for line in lines:
        obj = json.loads(line)
        validate_json(obj)  # the writer's output follows the shipped JSON Schema
        assert obj["schema"] == SCHEMA
    eps = list(read_episodes([path]))
    assert eps == [_ep(i) for i in range(3)]
    assert eps[1].steps[1].events[0].get("to") == "yellow"
    assert eps[0].steps[0].conclusions[0].literal == "[O]~in_cell(4)"


def test_writer_accepts_dicts_and_rejects_bad_ones(tmp_path: Path) -> None:
    path = tmp_path / "d.jsonl"
    with EpisodeWriter(path, fsync=False) as w:
        w.write(_ep().to_json())
        bad = _ep().to_json()
        del bad["steps"][0]["xy_after"]
        with pytest.raises(DdlcError, match=r"steps\[0\]"):
            w.write(bad)
    assert len(list(read_episodes(path))) == 1


def test_torn_last_line_is_flagged_and_writer_recovers(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    with EpisodeWriter(path) as w:
        w.write(_ep(0))
    line = _ep(1).to_line()
    with open(path, "a") as f:  # a crash half-way through a record
        f.write(line[: len(line) // 2])
    with pytest.raises(DdlcError) as e:
        list(read_episodes(path))
    assert e.value.where == f"{path}:2" and "truncated" in e.value.message
    stats = ReadStats()
    assert len(list(read_episodes(path, skip_bad=True, stats=stats))) == 1
    assert stats.skipped[0][0] == f"{path}:2"
    # reopening (a resumed run) cuts the torn record off, keeps a copy and says so
    told: list[str] = []
    with EpisodeWriter(path, report=told.append) as w:
        w.write(_ep(2))
    assert w.repaired is not None and w.repaired.bytes == len(line) // 2
    assert w.repaired.copy.read_text() == line[: len(line) // 2]
    assert len(told) == 1 and "torn" in told[0] and str(w.repaired.copy) in told[0]
    stats = ReadStats()
    assert [e.id for e in read_episodes(path, stats=stats)] == ["ep0", "ep2"]
    assert stats.n_skipped == 0 and stats.read == 2


@pytest.mark.parametrize(
    "mutate, expect",
    [
        (lambda d: d.update(schema="ddlc.episode/3"), "unsupported episode schema"),
        (lambda d: d["steps"][1].update(t=5), r"\$.steps\[1\].t"),
        (lambda d: d["steps"][0].update(action=[1, 2]), r"\$.steps\[0\].action"),
        (lambda d: d["lawset"].update(sha256="xyz"), r"\$.lawset.sha256"),
        (lambda d: d["run"].pop("agent"), "missing required field 'agent'"),
        (lambda d: d["task"].update(goal_cell="8"), r"\$.task.goal_cell"),
    ],
)
def test_bad_records_point_at_file_line_and_field(tmp_path: Path, mutate, expect) -> None:
    good = _ep().to_json()
    bad = _ep(1).to_json()
    mutate(bad)
    path = tmp_path / "b.jsonl"
    path.write_text(json.dumps(good) + "\n" + json.dumps(bad) + "\n")
    with pytest.raises(DdlcError, match=expect) as e:
        list(read_episodes(path))
    assert e.value.where == f"{path}:2"
    with pytest.raises(SchemaError):
        Episode.from_json(bad)
    if "steps" not in expect:  # contiguous numbering is beyond JSON Schema; the rest it rejects too
        with pytest.raises(SchemaError):
            validate_json(bad)


def test_not_json_and_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "c.jsonl"
    nan = _ep(2).to_line().replace("-0.13", "NaN", 1)
    path.write_text(_ep().to_line() + "{oops\n\n" + _ep(1).to_line() + nan + "[1, 2]\n")
    with pytest.raises(DdlcError, match="not a JSON record") as e:
        list(read_episodes(path))
    assert e.value.where == f"{path}:2"
    stats = ReadStats()
    assert [x.id for x in read_episodes(path, skip_bad=True, stats=stats)] == ["ep0", "ep1"]
    reasons = [why for _, why in stats.skipped]
    assert "NaN is not a finite number" in reasons[1] and "expected an object" in reasons[2]
    with pytest.raises(DdlcError, match="not found"):
        list(read_episodes(tmp_path / "nope.jsonl"))


def test_reader_streams(tmp_path: Path) -> None:
    path = tmp_path / "s.jsonl"
    with EpisodeWriter(path, fsync=False) as w:
        for i in range(50):
            w.write(_ep(i))
    it = read_episodes(path, located=True)
    first = next(it)  # a generator: nothing beyond the first line is decoded yet
    assert first.where.endswith(":1") and first.episode.id == "ep0"
    assert sum(1 for _ in it) == 49
    assert os.path.getsize(path) > 0


def test_ledger_credits_every_supporting_rule() -> None:
    from ddlc import Reasoner, load_lawset
    from ddlc.episodes import ledger_entries

    r = Reasoner(load_lawset("lawsets/paper.ddl"))
    white = ledger_entries(r.reason(["cube", "sign(white)", "in_cell(4)", "goal_cell(8)"]))
    assert ("[O]~in_cell(4)", "R2") in white and ("[O]~in_cell(4)", "R10") in white
    assert ("[O]exit_cell(4)", "R10") in white and ("[O]in_cell(8)", "R8") in white
    assert not any(lit.startswith("[P]") for lit, _ in white)  # only implied by [O]
    green = ledger_entries(r.reason(["cube", "sign(green)", "in_cell(4)"]))
    assert ("[P]in_cell(4)", "R4") in green
    assert not any(lit == "[O]~in_cell(4)" for lit, _ in green)  # R4 > R2, R4 > R10


_coord = st.floats(-0.3, 0.3, allow_nan=False, allow_infinity=False)
_xy = st.tuples(_coord, _coord)


@st.composite
def _episodes(draw: st.DrawFn) -> Episode:
    n = draw(st.integers(0, 4))
    pts = draw(st.lists(_xy, min_size=n + 1, max_size=n + 1))
    steps = [
        step(
            t,
            pts[t],
            pts[t + 1],
            sign=draw(st.sampled_from(["white", "yellow", "green"])),
            in_cell=draw(st.integers(0, 8)),
            frozen=draw(st.booleans()),
            predicted=draw(st.none() | _xy),
            trace=draw(st.none() | st.lists(_xy, max_size=3)),
            conclusions=draw(
                st.lists(
                    st.sampled_from(
                        [("[O]~in_cell(4)", "R2"), ("[P]in_cell(4)", "R4"), ("sign(green)", None)]
                    ),
                    max_size=3,
                )
            ),
        )
        for t in range(n)
    ]
    return episode(steps, id=draw(st.text(min_size=1, max_size=8)), seed=draw(st.integers(0, 99)))


@settings(max_examples=40, deadline=None)
@given(_episodes(), st.data())
def test_round_trip_and_any_torn_tail_is_flagged(ep: Episode, data: st.DataObject) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.jsonl"
        with EpisodeWriter(path, fsync=False) as w:
            w.write(ep)
        assert list(read_episodes(path)) == [ep]
        line = ep.to_line().encode()
        cut = data.draw(st.integers(1, len(line) - 2))  # a crash mid-record
        with open(path, "ab") as f:
            f.write(line[:cut])
        stats = ReadStats()
        assert list(read_episodes(path, skip_bad=True, stats=stats)) == [ep]
        assert stats.n_skipped == 1 and stats.skipped[0][0].endswith(":2")


def test_a_folder_stands_for_its_logs(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    with EpisodeWriter(tmp_path / "b.jsonl", fsync=False) as w:
        w.write(_ep(1))
    with EpisodeWriter(tmp_path / "sub" / "a.jsonl", fsync=False) as w:
        w.write(_ep(2))
    (tmp_path / "notes.txt").write_text("not a log")
    assert [e.id for e in read_episodes(tmp_path)] == ["ep1", "ep2"]
    (tmp_path / "empty").mkdir()
    with pytest.raises(DdlcError, match="no \\*.jsonl"):
        list(read_episodes(tmp_path / "empty"))
