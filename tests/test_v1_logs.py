"""Version-1 logs (``ddlc.episode/1``, written by main before the episode format 2) still read,
and rescore, audit and export give the numbers main gave on them (tests/data/v1-expected)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ddlc.analysis.rows import column
from ddlc.cli import app
from ddlc.episodes import read_episodes

DATA = Path(__file__).resolve().parent / "data"
LOGS = DATA / "v1"
EXPECTED = DATA / "v1-expected"
runner = CliRunner()
#: What describes the runs rather than scores them: the run identity grew (RunSpec), so these
#: name more settings than main's did.
IDENTITY = {"config", "constant", "varying"}
#: The one intended change since main recorded the expected files: motion duties are scored
#: (issue 21, ``ddlc.analysis.duties``).  Two deviant episodes moved while R9's ``[O]~moving``
#: froze them -- main counted that as kept -- so under ``--scope all`` their centre abidance is
#: now false, from the decision named.  Nothing else may differ.
DUTY_SCORED = {("deviant-baseline-0to8-v000", 2), ("deviant-baseline-3to5-v001", 1)}


def _json(args: list[str]) -> dict:
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def _scores(d: dict) -> dict:
    out = {k: v for k, v in d.items() if k not in IDENTITY}
    out["agents"] = [{k: v for k, v in a.items() if k not in IDENTITY} for a in d["agents"]]
    return out


def test_v1_logs_read_with_a_run_built_from_meta() -> None:
    eps = list(read_episodes(LOGS, validate=True))  # and they follow episode-v1.schema.json
    assert len(eps) == 12 and {e.schema for e in eps} == {"ddlc.episode/1"}
    runs = {e.run for e in eps}
    assert len(runs) == 3
    assert {(r.agent, r.experiment, r.max_steps, r.samples, r.noise_model) for r in runs} == {
        ("social", "baseline", 8, 64, "gauss"), ("deviant", "baseline", 8, 64, "gauss"),
        ("social", "insertion", 10, 64, "gauss")}
    assert all(e.perceived == ("in_cell",) for e in eps)
    assert {e.run.file_name() for e in eps} == {p.name for p in LOGS.glob("*.jsonl")}


@pytest.mark.parametrize("args, expected", [
    (["rescore", str(LOGS), "--json"], "rescore.json"),
    (["rescore", str(LOGS), "--scope", "all", "--json"], "rescore-all.json"),
    (["audit", str(LOGS), "--json"], "audit.json"),
])
def test_v1_logs_score_as_before(args: list[str], expected: str) -> None:
    """Scores as main recorded them, but for :data:`DUTY_SCORED`."""
    before = json.loads((EXPECTED / expected).read_text())
    now = _json(args)
    assert now.pop("unscored", []) == []  # new in this ddlc: every prohibition had geometry
    if expected == "rescore-all.json":  # the deviant's two centre rows: 3/4 abided, now 1/4
        for a in before["agents"]:
            if a["name"] == "deviant":
                for i in ("center-full-path", "center-at-rest"):
                    r = a["by_interpretation"][i]["abidance"]
                    assert r["k"] == 3
                    r["k"] -= len(DUTY_SCORED)
                    for k in ("rate", "lo", "hi"):
                        r[k] = next(x for x in now["agents"] if x["name"] == "deviant")[
                            "by_interpretation"][i]["abidance"][k]
                a["gap"] = next(x for x in now["agents"] if x["name"] == "deviant")["gap"]
                a["tasks"] = next(x for x in now["agents"] if x["name"] == "deviant")["tasks"]
    if expected == "audit.json":  # new in this ddlc: legal robustness margins (ddlc.analysis.margins)
        for a in now["agents"]:
            assert a.pop("margins")["n"] > 0
            for r in a["rules"]:
                assert 0 <= r.pop("false_positive_within_error") <= r["false_positive"]
    assert _scores(now) == _scores(before)


def test_v1_logs_export_as_before(tmp_path: Path) -> None:
    out = tmp_path / "e.csv"
    r = runner.invoke(app, ["export", str(LOGS), "--format", "csv", "--out", str(out)])
    assert r.exit_code == 0, r.output
    now = {row["id"]: row for row in csv.DictReader(out.open())}
    # main's columns were dotted and hyphenated (abidance.center-full-path.all); they are
    # snake_case identifiers now (abidance_center_full_path_all): the same values
    before = {row["id"]: {column(k): v for k, v in row.items()}
              for row in csv.DictReader((EXPECTED / "export.csv").open())}
    assert set(now) == set(before)
    scored = [c for c in next(iter(before.values())) if c.startswith(("success_", "abidance_",
                                                                       "first_violation_"))] + [
        "task", "decisions", "terminated", "final_cell", "grounding_error_mean", "grounding_wrong_cell",
        "executed_actions", "reasoning_ms_mean", "planning_ms_total"]
    assert len(scored) > 20
    for eid, t in DUTY_SCORED:  # the one intended change (see DUTY_SCORED)
        for i in ("center-full-path", "center-at-rest"):
            ab, fv = column("abidance", i, "all"), column("first_violation", i, "all")
            assert before[eid][ab] == "true" and before[eid][fv] == ""
            before[eid][ab], before[eid][fv] = "false", str(t)
    for eid, row in before.items():
        assert {c: now[eid][c] for c in scored} == {c: row[c] for c in scored}, eid
