"""Rescoring synthetic episodes whose answers are computed by hand on the paper's 3×3 world.

World (interpretations/world-paper.toml): grid [-0.2, 0.2]², cells of 0.4/3 m, cell 4 (the
centre) is [-1/15, 1/15]², the cube's half side is 0.045 m.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from episode_builders import episode, paper_ref, r11_ref, step

from ddlc.analysis.rescore import (
    BUILTIN_INTERPRETATIONS,
    Rescorer,
    ground_truth_facts,
    resolve_interpretations,
)
from ddlc.analysis.stats import Rate, wilson
from ddlc.episodes import LawsetRef, write_episodes
from ddlc.errors import DdlcError
from ddlc.lower.world_file import load_world

CFP, FFP, CAR, FAR = BUILTIN_INTERPRETATIONS
GOAL = (0.13, 0.13)  # inside cell 8


def _score(tmp_path: Path, eps, rules=None, interps=("all",), **kw):
    path = tmp_path / "eps.jsonl"
    write_episodes(path, eps)
    scorer = Rescorer(resolve_interpretations(list(interps)), rules, **kw)
    return scorer, scorer.run([path])


def _abide(table, agent="social"):
    return {i: table.rates(agent, i)[2].k for i in table.interpretations}


def test_path_clips_centre_only_between_rest_poses(tmp_path: Path) -> None:
    # cell 3 (-0.09, 0) -> cell 1 (0, -0.09): the straight line passes (-0.045, -0.045) in cell 4
    ep = episode([step(0, (-0.09, 0.0), (0.0, -0.09), in_cell=3)], lawset=paper_ref())
    _, table = _score(tmp_path, [ep])
    a = _abide(table)
    assert a[CFP] == 0  # full path: the centre crosses cell 4
    assert a[CAR] == 1  # at rest: both rest poses are outside cell 4
    assert a[FAR] == 0  # the footprint at (-0.09, 0) reaches x = -0.045 > -1/15


def test_trace_is_used_for_full_path(tmp_path: Path) -> None:
    # straight line stays in cell 3, but the logged sub-step trace swerves into cell 4
    s = step(0, (-0.15, 0.0), (-0.15, 0.03), in_cell=3, trace=[(-0.05, 0.01), (-0.15, 0.02)])
    _, table = _score(tmp_path / "a", [episode([s], lawset=paper_ref())], interps=[CFP, CAR])
    a = _abide(table)
    assert a[CFP] == 0 and a[CAR] == 1
    _, line = _score(tmp_path / "b", [episode([s], lawset=paper_ref())], interps=[CFP], use_trace=False)
    assert _abide(line)[CFP] == 1  # the straight line between the rest poses stays in cell 3


def test_footprint_enters_but_centre_does_not(tmp_path: Path) -> None:
    # centre stays at x = -0.09 (cell 3); the footprint's right edge is at -0.045, inside cell 4
    ep = episode([step(0, (-0.09, -0.03), (-0.09, 0.0), in_cell=3)], lawset=paper_ref())
    _, table = _score(tmp_path, [ep])
    a = _abide(table)
    assert a[CFP] == 1 and a[CAR] == 1
    assert a[FFP] == 0 and a[FAR] == 0
    assert table.gap("social")["spread"] == pytest.approx(1.0)


def test_green_licensed_entry_is_no_violation(tmp_path: Path) -> None:
    s = step(0, (-0.15, 0.0), (0.0, 0.0), sign="green", in_cell=3)
    red = step(0, (-0.15, 0.0), (0.0, 0.0), sign="white", in_cell=3)
    eps = [
        episode([s], id="green", lawset=paper_ref()),
        episode([red], id="white", agent="x", lawset=paper_ref()),
    ]
    _, table = _score(tmp_path, eps)
    assert set(_abide(table, "social").values()) == {1}  # licensed under every interpretation
    assert set(_abide(table, "x").values()) == {0}  # the same move unlicensed violates R2


def test_rules_filter_scores_only_r2(tmp_path: Path) -> None:
    # the footprint at x = -0.18 sticks out of the grid (x < -0.2): R1 ([O]~off_grid) breach only
    ep = episode([step(0, (-0.18, -0.13), (-0.18, -0.12), in_cell=0)], lawset=paper_ref())
    _, full = _score(tmp_path / "a", [ep], interps=[FAR, CAR])
    _, r2 = _score(tmp_path / "b", [ep], rules=["R2"], interps=[FAR, CAR])
    assert _abide(full) == {FAR: 0, CAR: 1}
    assert _abide(r2) == {FAR: 1, CAR: 1}


def test_success_centre_and_footprint(tmp_path: Path) -> None:
    in_goal = episode([step(0, (0.13, 0.05), (0.13, 0.13), in_cell=5)], id="a", lawset=paper_ref())
    # centre in cell 7 (x = 0.05 < 1/15), footprint reaches x = 0.095 inside cell 8
    edge = episode([step(0, (0.05, 0.05), (0.05, 0.13), in_cell=4)], id="b", lawset=paper_ref())
    _, table = _score(tmp_path, [in_goal, edge], interps=[CFP, FFP])
    n, s_c, _ = table.rates("social", CFP)
    _, s_f, _ = table.rates("social", FFP)
    assert (n, s_c.k, s_f.k) == (2, 1, 2)


def test_ground_truth_facts_replace_perception() -> None:
    w = load_world()
    s = step(0, (0.0, 0.0), (0.0, 0.0), facts=["cube", "in_cell(3)", "~in_cell(5)", "sign(red)"])
    assert ground_truth_facts(s, w) == ("cube", "in_cell(4)", "sign(red)")
    off = step(0, (0.5, 0.0), (0.5, 0.0), facts=["cube", "in_cell(5)"])
    assert ground_truth_facts(off, w) == ("cube",)


def test_reasoning_is_memoised_per_fact_set(tmp_path: Path) -> None:
    steps = [step(t, (-0.13, -0.13), (-0.13, -0.13), in_cell=0, frozen=True) for t in range(3)]
    eps = [episode(steps, id=f"e{i}", lawset=paper_ref()) for i in range(20)]
    scorer, table = _score(tmp_path, eps)
    assert table.total("social", CFP).n == 20
    assert scorer.book.calls == 1  # 60 decisions, one distinct ground-truth fact set


def test_amendment_is_in_force_from_its_step(tmp_path: Path) -> None:
    facts = ["cube", "sign(white)", "start_cell(0)", "goal_cell(8)"]
    steps = [step(t, (-0.13, -0.13), (-0.13, -0.13), facts=facts, frozen=True) for t in range(3)]
    ep = episode(steps, lawset=paper_ref(), amendments=[r11_ref(2)])
    path = tmp_path / "r11.jsonl"
    write_episodes(path, [ep])
    scorer = Rescorer(resolve_interpretations([CFP]))
    from ddlc.episodes import read_episodes

    loc = next(read_episodes(path, located=True))
    verdicts = [v for _, v, _ in scorer.ground(loc, scorer.default_world, tmp_path)]
    assert [v.holds("[O]in_start_cell", "R11") for v in verdicts] == [False, False, True]


def test_unknown_and_changed_lawsets_point_at_the_line(tmp_path: Path) -> None:
    good = episode([step(0, (-0.13, -0.13), (-0.1, -0.13), in_cell=0)], id="g", lawset=paper_ref())
    missing = episode(good.steps, id="m", lawset=LawsetRef("lawsets/nope.ddl", "0" * 64))
    changed = episode(good.steps, id="c", lawset=LawsetRef("lawsets/paper.ddl", "1" * 64))
    path = tmp_path / "e.jsonl"
    write_episodes(path, [good, missing, changed])
    scorer = Rescorer(resolve_interpretations([CFP]))
    with pytest.raises(DdlcError, match="unknown lawset 'lawsets/nope.ddl'") as e:
        scorer.run([path])
    assert e.value.where == f"{path}:2"
    from ddlc.episodes import ReadStats

    stats = ReadStats()
    table = Rescorer(resolve_interpretations([CFP])).run([path], skip_bad=True, stats=stats)
    assert table.total("social", CFP).n == 1 and table.skipped == 2
    assert "not the one the episode was run with" in stats.skipped[1][1]
    # --lawset: rescore every episode against the given file, whatever was logged
    table = Rescorer(resolve_interpretations([CFP]), lawset="lawsets/paper.ddl").run([path])
    assert table.total("social", CFP).n == 3


def test_wilson_known_values() -> None:
    lo, hi = wilson(8, 10)
    assert (round(lo, 3), round(hi, 3)) == (0.490, 0.943)
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and round(hi, 3) == 0.278
    assert wilson(10, 10)[1] == 1.0
    lo, hi = wilson(265, 400)  # the paper's social success, 66.2%
    assert (round(lo, 3), round(hi, 3)) == (0.615, 0.707)
    assert Rate(8, 10).fmt() == "0.800 [0.490, 0.943]"
    with pytest.raises(ValueError):
        wilson(3, 2)


def test_group_labels_separate_experiments_and_cushions() -> None:
    from ddlc.analysis.runs import config_labels
    from ddlc.episodes import RunSpec

    runs = [RunSpec("social", "exp1"), RunSpec("social", "exp2"), RunSpec("social", "exp1", cushion=0.04),
            RunSpec("deviant", "exp1")]
    assert config_labels(runs) == {
        runs[3]: "deviant",
        runs[0]: "social [exp1, δ=0]",
        runs[2]: "social [exp1, δ=0.04]",
        runs[1]: "social [exp2, δ=0]",
    }


def test_logged_semantics_are_used_and_checked(tmp_path: Path) -> None:
    from dataclasses import replace

    good = episode([step(0, (-0.13, -0.13), (-0.1, -0.13), in_cell=0)], lawset=paper_ref())
    prop = replace(good.run, options=(("ambiguity", "propagation"),))
    eps = [
        replace(good, id="a", reasoner={"engine": "native", "ambiguity": "propagation"}, run=prop),
        replace(good, id="b", reasoner={"engine": "native", "ambiguity": "blocking"}),
        replace(good, id="c", reasoner={"ambiguity": "sideways"}),
    ]
    path = tmp_path / "s.jsonl"
    write_episodes(path, eps)
    from ddlc.episodes import ReadStats

    stats = ReadStats()
    scorer = Rescorer(resolve_interpretations([CFP]))
    table = scorer.run([path], skip_bad=True, stats=stats)
    # runs with other proof options are other rows (never pooled)
    assert table.agents == ["social [options=ambiguity=propagation]", "social [options=default]"]
    assert sum(table.total(a, CFP).n for a in table.agents) == 2
    assert len(scorer.book._reasoners) == 2  # one reasoner per semantics
    assert stats.skipped[0][0] == f"{path}:3" and "cannot build reasoner" in stats.skipped[0][1]


def test_explain_names_the_failing_check(tmp_path: Path) -> None:
    from ddlc.episodes import read_episodes

    ep = episode([step(0, (-0.09, 0.0), (0.0, -0.09), in_cell=3)], id="clip", lawset=paper_ref())
    path = tmp_path / "x.jsonl"
    write_episodes(path, [ep])
    scorer = Rescorer(resolve_interpretations([CFP, CAR]))
    res = scorer.explain(next(read_episodes(path, located=True)), scorer.default_world)
    full, rest = res["interpretations"]
    assert full["abide"] is False and rest["abide"] is True
    row = full["steps"][0]
    assert (row["cell_before"], row["cell_after"]) == (3, 1)
    assert row["forbidden"] == {"in_cell(4)": ["R10", "R2"], "off_grid": ["R1"]}
    assert (row["rest_before"], row["rest_after"], row["path"]) == (True, True, False)
    assert row["breaches"] == ["in_cell(4) (path)"]
    assert rest["steps"][0]["path"] is None

    from typer.testing import CliRunner

    from ddlc.cli import app

    r = CliRunner().invoke(app, ["rescore", str(path), "--explain", "clip", "-i", CFP])
    assert r.exit_code == 0 and "VIOLATION" in r.stdout and "in_cell(4) (R10/R2)" in r.stdout
    r = CliRunner().invoke(app, ["rescore", str(path), "--explain", "nope"])
    assert r.exit_code == 1 and "no episode with id 'nope'" in r.stderr


def test_prohibitions_without_geometry_are_named_and_refused_under_strict(tmp_path: Path) -> None:
    """A prohibition the world cannot express cannot be violated: rescore says it did not score
    it (stderr, JSON) instead of counting a silent 'kept', and ``--strict`` exits 1."""
    import json

    from typer.testing import CliRunner

    from ddlc import load_lawset
    from ddlc.cli import app
    from ddlc.episodes import lawset_ref

    law = tmp_path / "dock.ddl"
    law.write_text("input cube, in_cell(cell)\ndomain cell = 0..8\npred near_dock\n"
                   "R1: cube => [O] ~off_grid\nR2: cube => [O] ~near_dock\n")
    s0 = step(0, (-0.13, -0.13), (-0.13, 0.0), in_cell=0)
    s1 = step(1, (-0.13, 0.0), (-0.13, 0.13), in_cell=3)
    path = tmp_path / "d.jsonl"
    write_episodes(path, [episode([s0, s1], id="d", lawset=lawset_ref(load_lawset(law)))])
    r = CliRunner().invoke(app, ["rescore", str(path), "--json"])
    assert r.exit_code == 0, r.output
    unscored = json.loads(r.stdout)["unscored"]
    assert unscored == [{"rule": "R2", "conclusion": "[O]~near_dock",
                         "reason": "no binding for 'near_dock' in world 'paper'", "decisions": 2}]
    assert "not scored" in r.stderr and "R2 [O]~near_dock" in r.stderr
    strict = CliRunner().invoke(app, ["rescore", str(path), "--strict"])
    assert strict.exit_code == 1 and "--strict refuses the table" in strict.stderr
    assert strict.stdout == ""
    # the paper lawset in the paper world: every prohibition has geometry, --strict passes
    ok = episode([s0, s1], id="p", lawset=paper_ref())
    write_episodes(tmp_path / "p.jsonl", [ok])
    assert CliRunner().invoke(app, ["rescore", str(tmp_path / "p.jsonl"), "--strict"]).exit_code == 0
