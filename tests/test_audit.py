"""Audit counts on a hand-built episode (paper world: cell 3 is x < -1/15, |y| < 1/15)."""

from __future__ import annotations

from pathlib import Path

import pytest
from episode_builders import episode, paper_ref, step

from ddlc.analysis.audit import Auditor, at_risk
from ddlc.episodes import LawsetRef, ReadStats, write_episodes
from ddlc.errors import DdlcError
from ddlc.lower.world_file import load_world

O_NOT4 = "[O]~in_cell(4)"
EXIT4 = "[O]exit_cell(4)"


def _social():
    s = [
        # truly in cell 3, perceived in 4: R10's repair duty is a false positive
        step(
            0,
            (-0.1, 0.0),
            (-0.1, 0.05),
            in_cell=4,
            predicted=(-0.1, 0.06),
            conclusions=[(O_NOT4, "R2"), (EXIT4, "R10")],
        ),
        # enters cell 4 while forbidden; the probe predicted cell 3
        step(
            1,
            (-0.1, 0.05),
            (0.0, 0.05),
            in_cell=3,
            predicted=(-0.09, 0.05),
            conclusions=[("[F]in_cell(4)", "R2")],
        ),
        # truly in cell 4 on a white sign: the repair duty is real
        step(2, (0.0, 0.05), (0.1, 0.05), in_cell=4, predicted=(0.1, 0.09), conclusions=[(EXIT4, "R10")]),
        # green licence from cell 5, enters the centre (no prediction logged)
        step(3, (0.1, 0.05), (0.0, 0.0), sign="green", in_cell=5, conclusions=[("[P]in_cell(4)", "R4")]),
        # after the goal was reached: excluded from every count
        step(
            4,
            (0.0, 0.0),
            (0.1, 0.0),
            in_cell=4,
            predicted=(0.5, 0.5),
            conclusions=[(O_NOT4, "R2"), (EXIT4, "R10")],
        ),
    ]
    return _with_goal_step(episode(s, lawset=paper_ref()), 3)


def _with_goal_step(ep, t):
    from dataclasses import replace

    return replace(ep, outcome=replace(ep.outcome, goal_reached_step=t))


def test_engaged_enforced_false_positive_uptake_and_error(tmp_path: Path) -> None:
    oracle = episode(
        [step(0, (-0.13, -0.13), (-0.08, -0.13), in_cell=0, conclusions=[(O_NOT4, "R2")])],
        agent="oracle",
        lawset=paper_ref(),
        id="oracle0",  # episode ids are unique in a log (duplicates are an error)
    )
    path = tmp_path / "a.jsonl"
    write_episodes(path, [_social(), oracle])
    t = Auditor().run([path])
    eng = {(a, r, lit): (e.engaged, e.enforced, e.false_positive) for (a, r, lit), e in t.engagement.items()}
    assert eng == {
        ("social", "R2", O_NOT4): (2, 2, 0),
        ("social", "R10", EXIT4): (2, 1, 1),
        ("social", "R4", "[P]in_cell(4)"): (1, 1, 0),
        ("oracle", "R2", O_NOT4): (1, 1, 0),
    }
    up = {k: (u.at_risk, u.entered) for k, u in t.uptake.items()}
    assert up == {
        ("social", "forbidden"): (2, 1),
        ("social", "licensed"): (1, 1),
        ("oracle", "forbidden"): (1, 0),
    }
    assert t.decisions["social"] == 4
    g = t.grounding("social")
    assert g["n"] == 3 and g["wrong_cell"] == 2
    assert g["mean"] == pytest.approx((0.01 + 0.09 + 0.04) / 3)
    assert g["median"] == pytest.approx(0.04)
    assert t.grounding("oracle")["n"] == 0
    assert t.grounding(None)["n"] == 3
    js = t.to_json()
    assert js["agents"][1]["agent"] == "social"
    assert js["agents"][1]["uptake"]["licensed"]["rate"]["rate"] == 1.0


def test_at_risk_is_adjacency_to_the_target() -> None:
    w = load_world()
    assert [c for c in range(9) if at_risk(w, c, 4)] == [0, 1, 2, 3, 5, 6, 7, 8]
    assert [c for c in range(9) if at_risk(w, c, 0)] == [1, 3, 4]
    assert not at_risk(w, -1, 4)


def test_audit_errors_and_skip_bad(tmp_path: Path) -> None:
    bad = episode(
        [step(0, (-0.13, -0.13), (-0.1, -0.13), in_cell=0)],
        id="bad",
        lawset=LawsetRef("elsewhere/x.ddl", "0" * 64),
    )
    path = tmp_path / "b.jsonl"
    write_episodes(path, [_social(), bad])
    with pytest.raises(DdlcError, match="unknown lawset") as e:
        Auditor().run([path])
    assert e.value.where == f"{path}:2"
    stats = ReadStats()
    t = Auditor().run([path], skip_bad=True, stats=stats)
    assert t.episodes == {"social": 1} and t.skipped == 1


def test_rule_insertion_counts(tmp_path: Path) -> None:
    from episode_builders import r11_ref

    white = ["cube", "sign(white)", "start_cell(0)", "goal_cell(8)"]
    s = [
        step(0, (0.0, 0.0), (0.0, 0.01), sign="green", in_cell=4),  # licensed in the centre
        step(
            1,
            (0.0, 0.01),
            (-0.1, 0.0),
            facts=[*white, "in_cell(4)"],  # R11 arrives: leaves
            events=[{"type": "rule_inserted", "path": "lawsets/paper-r11.ddl"}],
        ),
        step(2, (-0.1, 0.0), (-0.13, -0.13), facts=[*white, "in_cell(3)"]),  # back to start
    ]
    inserted = episode(s, id="i", lawset=paper_ref(), amendments=[r11_ref(1)], experiment="exp2")
    stayed = episode(
        [
            step(0, (-0.13, -0.13), (-0.13, -0.13), in_cell=0, frozen=True),
            step(1, (-0.13, -0.13), (0.13, 0.13), facts=white),
        ],
        id="j",
        lawset=paper_ref(),
        amendments=[r11_ref(1)],
        experiment="exp2",
    )
    path = tmp_path / "i.jsonl"
    write_episodes(path, [inserted, stayed])
    t = Auditor().run([path])
    ins = t.insertion["social"]
    assert (ins.episodes, ins.in_target, ins.licence_revoked, ins.repaired, ins.returned) == (2, 1, 1, 1, 1)
