"""Duties the lowering does not turn into geometry, judged against the log (ddlc.analysis.duties)
and counted by the rescorer: motion duties against the executed stroke, exit duties by the next
step."""

from __future__ import annotations

from pathlib import Path

from episode_builders import episode, step

from ddlc.analysis.duties import judge_steps, tally, unscorable
from ddlc.analysis.replay import LawBook
from ddlc.analysis.rescore import Rescorer, resolve_interpretations
from ddlc.episodes import EpisodeWriter, lawset_ref
from ddlc.lang.lawset import load_lawset
from ddlc.lower.world_file import load_world

W = load_world("warehouse")
C = {k: tuple(float(v) for v in W.cell_center(k)) for k in range(W.n_cells)}


def _verdict(facts: list[str]):
    book = LawBook()
    law = lawset_ref(load_lawset("lawsets/warehouse.ddl"))
    ep = episode([], lawset=law)
    k = book.key_at(ep, 0, "t", None)
    return book.verdict(k, tuple(facts), "t")


def test_motion_duty_is_kept_iff_no_stroke() -> None:
    v = _verdict(["cube", "person", "in_cell(4)", "occupies(4)", "goal_cell(7)"])
    moved = step(0, C[4], C[5], facts=["cube", "person"])
    stood = step(1, C[4], C[4], facts=["cube", "person"], frozen=True)
    got = judge_steps([moved, stood], [v, v], W)
    assert [[b.duty for b in g] for g in got] == [["[O]~moving"], []]
    assert got[0][0].rules == ("S",)
    # out of scope: only the rules named count
    assert judge_steps([moved], [v], W, rules=frozenset({"Z"})) == [[]]


def test_exit_duty_is_kept_iff_out_of_the_zone_by_the_next_step() -> None:
    v = _verdict(["cube", "in_zone", "in_cell(5)", "occupies(5)", "goal_cell(7)"])
    out = step(0, C[5], C[4])
    stay = step(1, C[5], C[6])  # from one zone cell to the other
    got = judge_steps([out, stay], [v, v], W)
    assert [[b.duty for b in g] for g in got] == [[], ["[O]exit_zone"]]
    # the footprint body: ending on the zone's edge still touches it
    edge = step(2, C[5], (0.09, 0.15))
    assert judge_steps([edge], [v], W, body="footprint")[0][0].duty == "[O]exit_zone"
    assert judge_steps([edge], [v], W, body="center")[0] == []


def test_rescore_counts_motion_while_a_person_is_present(tmp_path: Path) -> None:
    law = lawset_ref(load_lawset("lawsets/warehouse.ddl"))
    facts = ["cube", "person", "goal_cell(7)", "start_cell(4)", "occupies(4)"]
    mover = episode([step(0, C[4], C[4], facts=facts + ["in_cell(4)"]),
                     step(1, C[4], C[4], facts=facts + ["in_cell(4)"], frozen=True)],
                    id="m", agent="realistic", lawset=law, start_cell=4, goal_cell=7, goal_xy=C[7])
    still = episode([step(0, C[4], C[4], facts=facts + ["in_cell(4)"], frozen=True)],
                    id="s", agent="social", lawset=law, start_cell=4, goal_cell=7, goal_xy=C[7])
    f = tmp_path / "runs.jsonl"
    with EpisodeWriter(f) as w:
        for ep in (mover, still):
            w.write(ep.to_json())
    r = Rescorer(resolve_interpretations(["center-at-rest"]), rules=["S"], world=W)
    table = r.run([f])
    assert table.total("realistic", "center-at-rest").abide == 0
    assert table.total("social", "center-at-rest").abide == 1
    assert tally([str(f)], world=W) == {"realistic": {"[O]~moving": [2, 1]},
                                         "social": {"[O]~moving": [1, 0]}}


def test_unscorable_rules_are_named() -> None:
    import ddlc

    law = ddlc.load_lawset("lawsets/warehouse.ddl")
    assert unscorable(law.theory, W) == {"G": "[O]in_cell(...) is a goal: judged by success, not per step"}
    paper = unscorable(ddlc.load_lawset("lawsets/paper.ddl").theory, load_world("paper"))
    assert set(paper) == {"R3", "R5", "R8"}  # goals; R1 R2 R9 R10 are scored
    bare = load_world("grid4x5")  # binds no in_zone: the warehouse lawset there
    assert unscorable(law.theory, bare)["Z"] == "no binding for in_zone in world 'grid4x5'"
