"""Coordinates in episode logs are bounded when decoded (issue 26): 1e308, 1e400 (infinity) and
magnitudes absurd for a table-top world are a bad line naming file, line, field and the bound;
rescore, audit and export skip them under --skip-bad with the reason counted."""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path

import pytest
from episode_builders import episode, paper_ref, step
from typer.testing import CliRunner

from ddlc.cli import app
from ddlc.episodes import ReadStats, read_episodes, write_episodes
from ddlc.errors import DdlcError
from ddlc.lower.world import MAX_COORD

runner = CliRunner()

#: (a field of the record as a path into the JSON, the JSON path the error names)
FIELDS = [
    (("steps", 0, "xy_after", 0), "$.steps[0].xy_after[0]"),
    (("steps", 0, "xy_before", 1), "$.steps[0].xy_before[1]"),
    (("steps", 0, "trace", 1, 0), "$.steps[0].trace[1][0]"),
    (("steps", 0, "predicted_xy", 1), "$.steps[0].predicted_xy[1]"),
    (("steps", 0, "action", 2), "$.steps[0].action[2]"),
    (("task", "goal_xy", 0), "$.task.goal_xy[0]"),
    (("outcome", "final_xy", 1), "$.outcome.final_xy[1]"),
    (("interpretation", "cushion"), "$.interpretation.cushion"),
]
#: JSON number texts, each absurd for a table-top world (1e400 decodes as infinity)
VALUES = ["1e308", "-1e308", "1e400", "-1e400", str(MAX_COORD * 1.5), "123456789012345678901234"]


def _good(id: str = "g"):
    s = step(0, (-0.13, -0.13), (-0.1, -0.13), in_cell=0, trace=[(-0.13, -0.13), (-0.1, -0.13)],
             predicted=(-0.1, -0.13))
    return episode([s], id=id, lawset=paper_ref())


def _log(tmp_path: Path, where: tuple, text: str) -> Path:
    """A log of a good episode, then one whose ``where`` holds the JSON number ``text``."""
    path = tmp_path / "e.jsonl"
    write_episodes(path, [_good("g"), _good("b")])
    lines = path.read_text().splitlines()
    d = json.loads(lines[1])
    node = d
    for k in where[:-1]:
        node = node[k]
    node[where[-1]] = "@@HERE@@"
    lines[1] = json.dumps(d).replace('"@@HERE@@"', text)
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("text", VALUES)
@pytest.mark.parametrize(("where", "jpath"), FIELDS)
def test_an_absurd_coordinate_is_a_bad_line_naming_file_line_field_and_bound(tmp_path, where, jpath, text):
    path = _log(tmp_path, where, text)
    with pytest.raises(DdlcError) as e:
        list(read_episodes(path))
    assert e.value.where == f"{path}:2"
    msg = str(e.value)
    assert jpath in msg and f"{MAX_COORD:g}" in msg, msg
    stats = ReadStats()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning anywhere
        assert [ep.id for ep in read_episodes(path, skip_bad=True, stats=stats)] == ["g"]
    assert stats.skipped == [(f"{path}:2", stats.skipped[0][1])] and jpath in stats.skipped[0][1]


def test_coordinates_at_the_bound_still_read(tmp_path):
    path = _log(tmp_path, ("steps", 0, "xy_after", 0), repr(-MAX_COORD))
    (_, ep) = list(read_episodes(path))
    assert ep.steps[0].xy_after[0] == -MAX_COORD


def test_a_non_finite_timing_is_a_bad_line(tmp_path):
    path = _log(tmp_path, ("steps", 0, "timings", "reasoning_ms"), "1e400")
    with pytest.raises(DdlcError, match=r"steps\[0\]\.timings\.reasoning_ms: expected a finite number"):
        list(read_episodes(path))


@pytest.mark.parametrize("command", [["rescore"], ["audit"], ["export", "--level", "step"]])
def test_rescore_audit_and_export_skip_the_line_and_count_the_reason(tmp_path, command):
    path = _log(tmp_path, ("steps", 0, "xy_after", 0), "1e308")
    extra = ["--out", str(tmp_path / "steps.csv")] if command[0] == "export" else []
    r = runner.invoke(app, [*command, str(path), *extra])
    assert r.exit_code == 1 and f"{path}:2" in r.output and "$.steps[0].xy_after[0]" in r.output
    assert not (tmp_path / "steps.csv").exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = runner.invoke(app, [*command, str(path), "--skip-bad", *extra])
    assert r.exit_code == 0, r.output
    assert "skipped 1 bad line" in r.output and f"{path}:2" in r.output and "outside" in r.output
    if command[0] == "export":
        with open(tmp_path / "steps.csv", newline="") as f:
            assert [row["id"] for row in csv.DictReader(f)] == ["g"]
