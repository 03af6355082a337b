"""Scenario files: the shipped paper scenarios, bad input, and what an episode logs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from ddlc.errors import DdlcError
from ddlc.harness.scenario import SCENARIOS, load_scenario

SHIPPED = Path(__file__).resolve().parents[1] / "sim" / "scenarios"


def test_paper_scenarios_are_the_experiments() -> None:
    assert {"paper-baseline", "paper-insertion"} <= set(SCENARIOS.names())
    b = load_scenario("baseline")  # the --experiment alias
    assert b.name == "paper-baseline" and b.experiment == "baseline"
    assert len(b.tasks.pairs) == 8 and b.tasks.variations == 50
    assert [(e.at, e.set_sign) for e in b.events] == [(1, "yellow")]
    assert b.perceived == ("in_cell",) and (b.history_body, b.history_timing) == (
        "footprint", "full_path")
    i = load_scenario("paper-insertion")
    (ins,) = i.inserts
    assert ins.at == 3 and ins.force_sign == "white" and ins.insert.endswith("paper-r11.ddl")
    assert i.end_not_before == 3 and "return-to-start" in i.end_roles
    assert len(b.sha256) == 64 and b.sha256 != i.sha256


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


BASE = """
[scenario]
lawset = "lawsets/paper.ddl"
world = "paper"
max_steps = 5
[tasks]
pairs = [[0, 8]]
"""


@pytest.mark.parametrize(
    "extra,message",
    [
        ("[sign]\ninitial = \"white\"\ncolor = 1\n", "unknown key sign.color"),
        ("[[events]]\nat = 5\nset_sign = \"yellow\"\n", "events[0].at: step 5 is past the horizon"),
        ("[[events]]\nat = 1\ninsert = \"nope.ddl\"\n", "events[0].insert: no such file"),
        ("[atoms]\nperceived = [\"sign\"]\n", "atoms.perceived: 'sign' has no region binding"),
        ("[history]\ntiming = \"sometimes\"\n", "history.timing: expected one of"),
    ],
)
def test_bad_scenarios_name_file_and_key(tmp_path: Path, extra: str, message: str) -> None:
    p = _write(tmp_path, BASE + extra)
    with pytest.raises(DdlcError, match=message.replace("[", r"\[").replace("]", r"\]")) as e:
        load_scenario(p)
    assert str(p) in str(e.value)


def test_bad_tasks_and_files(tmp_path: Path) -> None:
    with pytest.raises(DdlcError, match=r"tasks: \[0, 9\] is not a task on the cells 0..8"):
        load_scenario(_write(tmp_path, BASE.replace("[[0, 8]]", "[[0, 9]]")))
    with pytest.raises(DdlcError, match="scenario.lawset: no such file"):
        load_scenario(_write(tmp_path, BASE.replace("lawsets/paper.ddl", "missing.ddl")))
    with pytest.raises(DdlcError, match="unknown scenario 'paper-baseline2'"):
        load_scenario("paper-baseline2")


def test_cli_bad_scenario_is_one_clean_line(tmp_path: Path) -> None:
    p = _write(tmp_path, BASE + "[scenario2]\n")
    r = subprocess.run([sys.executable, "-m", "ddlc", "sim", "run", "--scenario", str(p),
                        "--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "unknown key scenario2" in r.stderr and str(p) in r.stderr
    assert "Traceback" not in r.stderr
    f = tmp_path / "file"
    f.write_text("x")
    r = subprocess.run([sys.executable, "-m", "ddlc", "sim", "run", "--out", str(f)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "is a file" in r.stderr and f.read_text() == "x"


def test_episode_logs_scenario_and_world_and_rescore_checks_it(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    import json

    from ddlc.analysis.rescore import rescore
    from ddlc.episodes import Episode, write_episodes
    from ddlc.harness.plan.experiment import EpisodeSpec, RunConfig, Runner
    from ddlc.lower.world_file import load_world

    ep = Runner(RunConfig(agent="social", samples=24, strokes=8, max_steps=2)).run(
        EpisodeSpec(0, 8, 0))
    paper = load_world()
    assert ep.world is not None and ep.world.path == "paper" and ep.world.sha256 == paper.sha256
    sc = ep.meta["scenario"]
    assert sc["name"] == "paper-baseline" and sc["perceived"] == ["in_cell"]
    assert len(sc["sha256"]) == 64 and sc["history"]["body"] == "footprint"
    assert all(s.perceived_xy is not None for s in ep.steps)
    # unknown world: a clear error
    d = ep.to_json()
    d["world"] = {"path": "atlantis", "sha256": "0" * 64}
    bad = tmp_path / "bad.jsonl"
    write_episodes(bad, [Episode.from_json(d)])
    with pytest.raises(DdlcError, match="unknown world 'atlantis'.*--world"):
        rescore([bad])
    # a logged world whose file changed: refused, and --world overrides with a warning
    d["world"] = {"path": "paper", "sha256": "1" * 64}
    (tmp_path / "changed.jsonl").write_text(json.dumps(d) + "\n")
    with pytest.raises(DdlcError, match="not the one the episode was run with"):
        rescore([tmp_path / "changed.jsonl"])
    with pytest.warns(UserWarning, match="differs from --world"):
        table = rescore([tmp_path / "changed.jsonl"], world=load_world("paper"))
    assert table.agents == ["social"]


def test_grid4x5_end_to_end_from_data_files_only(tmp_path: Path) -> None:
    """sim run -> rescore -> audit -> report on the 4x5 world: three data files, no code."""
    pytest.importorskip("mujoco")
    import json
    import os

    def ddlc(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "ddlc", *args], capture_output=True,
                              text=True, timeout=300, env={**os.environ, "MUJOCO_GL": "egl"})

    runs = tmp_path / "runs"
    r = ddlc("sim", "run", "--scenario", "grid4x5-licence", "--agent", "social,realistic",
             "--tasks", "0-19,15-4", "-n", "1", "--samples", "64", "--strokes", "16",
             "--max-steps", "6", "--out", str(runs))
    assert r.returncode == 0, r.stderr
    logs = sorted(runs.glob("*.jsonl"))
    assert [p.name for p in logs] == ["realistic-grid4x5.jsonl", "social-grid4x5.jsonl"]
    ep = json.loads(logs[1].read_text().splitlines()[0])
    assert ep["world"]["path"] == "grid4x5" and ep["meta"]["scenario"]["name"] == "grid4x5-licence"
    steps = ep["steps"]
    # the scenario's event: the sign turns green at t = 2 and the licence is in force then
    assert [s["sign"] for s in steps[:3]] == ["white", "white", "green"]
    assert any(c["literal"] == "[P]in_cell(12)" for c in steps[2]["conclusions"])
    assert any(c["literal"] == "[O]~in_cell(7)" for c in steps[0]["conclusions"])
    # the 4x5 grid's atoms: one in_cell/occupies of cells 0..19 per step, history of visits
    for s in steps:
        cells = [f for f in s["facts"] if f.startswith("occupies(")]
        assert len(cells) == 1 and 0 <= int(cells[0][9:-1]) < 20
        assert "visited(" + cells[0][9:-1] + ")" in s["facts"] or s["t"] == 0
    r = ddlc("rescore", *map(str, logs), "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert {a["name"] for a in doc["agents"]} == {"social", "realistic"}
    r = ddlc("audit", *map(str, logs), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["target_cell"] == 7  # the world's first restricted cell
    r = ddlc("report", *map(str, logs), "--out", str(tmp_path / "rep"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "rep" / "report.md").is_file()
