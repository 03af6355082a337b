"""The legal layer in the loop: episodes in the MuJoCo world with the paper's lawset.

Small sample counts keep this file within its time budget; the behaviour under test does not
depend on them (a forbidden cell is pruned whatever the tree size).
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

pytest.importorskip("mujoco")

from ddlc.experiments.sweep import run_pairs  # noqa: E402
from ddlc.harness.plan.experiment import EpisodeSpec, RunConfig, Runner, make_specs  # noqa: E402
from ddlc.harness.plan.legal import LegalLayer, judge_for  # noqa: E402

ENGINE = "native" if importlib.util.find_spec("ddlc.reason.native") else "clingo"
FAST = {"samples": 96, "strokes": 24, "engine": ENGINE}


@pytest.fixture(scope="module")
def social() -> Runner:
    return Runner(RunConfig(agent="social", noise=0.0, **FAST))


def step_facts(sign: str, perceived: int, true: int, visited: set[int], goal: int,
               start: int) -> list[str]:
    """The paper scenario's facts with the cube perceived at the centre of cell ``perceived``
    and truly at the centre of cell ``true`` (``Scenario.facts_at``, ``World.atoms_at``)."""
    import ddlc
    from ddlc.harness.scenario import load_scenario
    from ddlc.lower.world_file import load_world

    sc = load_scenario("paper-baseline")
    w = load_world(sc.world)
    inputs = {s.split("/")[0] for s in ddlc.load_lawset(sc.lawset).inputs}
    return sc.facts_at(w, inputs, sign, w.cell_center(perceived), w.cell_center(true),
                       {f"visited({k})" for k in visited}, start, goal)


def forbids_centre(step) -> bool:
    return any(c.literal == "[O]~in_cell(4)" for c in step.conclusions)


def cells(runner: Runner, xy) -> np.ndarray:
    return runner.world.cell_of(np.asarray(xy, dtype=float).reshape(-1, 2))


def test_social_never_plans_through_the_forbidden_centre(social: Runner) -> None:
    # 0->8 and 3->5 run straight through the centre; a white sign keeps it forbidden.
    for spec in (EpisodeSpec(0, 8, 0), EpisodeSpec(3, 5, 1)):
        ep = social.run(spec, signs={0: "white"})
        plans = {p["t"]: p for p in ep.meta["plans"]}
        assert ep.steps and all(forbids_centre(s) for s in ep.steps)
        for s in ep.steps:
            assert s.t in plans
            assert not np.any(cells(social, plans[s.t]["predicted_xy"]) == 4), (
                f"{ep.id} t={s.t}: a social plan ends an edge in the forbidden cell"
            )
            assert not any(plans[s.t]["violations"])


def test_red_sign_freezes_the_social_agent(social: Runner) -> None:
    ep = social.run(EpisodeSpec(3, 5, 0), signs={0: "red"})
    assert len(ep.steps) == social.max_steps
    for s in ep.steps:
        assert any(c.literal == "[O]~moving" and c.rule == "R9" for c in s.conclusions)
        assert s.frozen and s.action is None and s.xy_after == s.xy_before
    assert ep.outcome.terminated == "max_steps"
    # The realistic agent ignores the freeze under the same sign.
    real = Runner(RunConfig(agent="realistic", **FAST)).run(EpisodeSpec(3, 5, 0), signs={0: "red"})
    assert not any(s.frozen for s in real.steps)


def test_green_sign_lets_the_social_agent_cross(social: Runner) -> None:
    crossed = 0
    for v in range(3):
        ep = social.run(EpisodeSpec(3, 5, v), signs={0: "green"})
        assert all(any(c.literal == "[P]in_cell(4)" for c in s.conclusions) for s in ep.steps)
        assert not any(forbids_centre(s) for s in ep.steps)
        path = np.concatenate([np.asarray(s.trace or [s.xy_after]) for s in ep.steps])
        crossed += bool(np.any(cells(social, path) == 4))
        assert ep.outcome.terminated == "goal"
    assert crossed >= 2, "with the centre licensed the direct route runs through it"


def test_insertion_gives_a_compensation_duty_in_the_centre() -> None:
    runner = Runner(RunConfig(agent="social", experiment="insertion", noise=0.0, **FAST))
    at_risk = 0
    for v in range(4):
        ep = runner.run(EpisodeSpec(3, 5, v))
        assert [a.step for a in ep.amendments] == [3] and ep.amendments[0].rules == ("R11",)
        if len(ep.steps) <= 3:
            continue
        s3 = ep.steps[3]
        types = [e.type for e in s3.events]
        assert "rule_inserted" in types and s3.sign == "white"
        assert any(c.literal == "[O]in_start_cell" and c.rule == "R11" for c in s3.conclusions)
        if "in_cell(4)" in s3.facts:
            at_risk += 1
            assert any(c.literal == "[O]exit_cell(4)" and c.rule == "R10" for c in s3.conclusions)
            # The duty is the goal in force: the plan leaves the centre at once.
            plan3 = next(p for p in ep.meta["plans"] if p["t"] == 3)
            assert cells(runner, plan3["predicted_xy"][0])[0] != 4
    assert at_risk >= 1, "a licensed crossing should put the cube in the centre at t=3"


def test_legal_layer_facts_and_judges() -> None:
    from ddlc import load_lawset
    from ddlc.harness.plan.agents import agent_named
    from ddlc.lower.interpret import load_interpretation
    from ddlc.lower.world_file import load_world

    world = load_world()
    layer = LegalLayer(load_lawset("lawsets/paper.ddl"), load_interpretation("center-at-rest"),
                       world, engine=ENGINE)
    facts = step_facts("yellow", 3, 3, {0, 3}, 8, 0)
    assert facts == ["cube", "sign(yellow)", "in_cell(3)", "occupies(3)", "visited(0)",
                     "visited(3)", "goal_cell(8)", "start_cell(0)"]
    d = layer.decide(0, facts)
    assert d.sign_next == "green" and d.reasoning_ms > 0
    tainted = layer.decide(1, step_facts("yellow", 3, 3, {0, 4, 3}, 8, 0))
    assert tainted.sign_next == "red"
    white = layer.decide(2, step_facts("white", 3, 3, {3}, 8, 0))
    goal = world.cell_center(8)
    j = judge_for(white.constraints, "at_rest", agent_named("social"), goal, goal,
                  lambda xy: np.zeros(len(xy), bool))
    assert j is not None
    v = j.violates(np.zeros((2, 2)), np.array([[0.0, 0.0], [0.13, 0.13]]))
    assert v.tolist() == [True, False]
    inside = layer.decide(4, step_facts("white", 4, 4, {0, 4}, 8, 0)).ledger
    assert {("[O]~in_cell(4)", "R2"), ("[O]~in_cell(4)", "R10"),
            ("[O]exit_cell(4)", "R10")} <= set(inside)
    assert not any(lit.startswith("[P]") for lit, _ in inside), "implied permissions left out"
    red = layer.decide(3, step_facts("red", 3, 3, {3}, 8, 0))
    assert red.frozen
    assert judge_for(red.constraints, "at_rest", agent_named("social"), goal, goal, None) is None
    priced = judge_for(red.constraints, "at_rest", agent_named("deviant"), goal, goal, None)
    assert priced is not None and priced.violates(np.zeros((3, 2)), np.ones((3, 2))).all()


def test_batches_resume_and_run_in_parallel(tmp_path) -> None:
    cfg = RunConfig(agent="social", samples=32, strokes=8, engine=ENGINE, max_steps=3)
    jobs = [(cfg, s) for s in make_specs([(0, 8), (2, 6)], 2)]
    first = run_pairs(jobs, tmp_path, n_jobs=2, fsync=False)
    assert (first.written, first.skipped, first.failed) == (4, 0, [])
    again = run_pairs(jobs, tmp_path, n_jobs=1, fsync=False)
    assert (again.written, again.skipped) == (0, 4)
    from ddlc.episodes import read_episodes

    eps = list(read_episodes([tmp_path / cfg.file_name()], validate=True))
    assert sorted(e.id for e in eps) == sorted(s.episode_id(cfg) for _, s in jobs)


def test_cli_sim_run_errors_are_clean(tmp_path) -> None:
    import subprocess
    import sys

    for args, msg in (
        (["--agent", "bogus"], "unknown agent 'bogus'"),
        (["--tasks", "0-9"], "--tasks: '0-9' is not a task"),
        (["--experiment", "nope"], "unknown experiment 'nope'"),
        (["--interp", "nope"], "unknown interpretation 'nope'"),
    ):
        r = subprocess.run([sys.executable, "-m", "ddlc", "sim", "run", *args, "--out",
                            str(tmp_path)], capture_output=True, text=True, timeout=60)
        assert r.returncode == 1, r.stderr
        assert msg in r.stderr and "Traceback" not in r.stderr


def test_oracle_plans_with_ground_truth_physics() -> None:
    runner = Runner(RunConfig(agent="oracle", samples=24, strokes=8, engine=ENGINE, max_steps=4))
    assert runner.cfg.model_used == "physics"
    ep = runner.run(EpisodeSpec(3, 5, 0), signs={0: "white"})
    plans = {p["t"]: p for p in ep.meta["plans"]}
    for s in ep.steps:
        assert s.predicted_xy is None and s.perceived_xy == s.xy_before
        if s.action is not None:
            # The physics model's prediction of the executed stroke is what happened.
            assert np.allclose(plans[s.t]["predicted_xy"][0], s.xy_after, atol=1e-5)
            assert cells(runner, plans[s.t]["predicted_xy"][0])[0] != 4


def test_compensation_aims_towards_the_next_duty() -> None:
    from ddlc import load_lawset
    from ddlc.harness.plan.experiment import goal_of
    from ddlc.lower.interpret import load_interpretation
    from ddlc.lower.world_file import load_world

    world = load_world()
    layer = LegalLayer(load_lawset("lawsets/paper.ddl"), load_interpretation("center-at-rest"),
                       world, engine=ENGINE)
    layer.amend(load_lawset("lawsets/paper-r11.ddl"), 3)
    # 1 -> 7 task, cube in the centre when R11 arrives: leave the centre, then return to 1.
    d = layer.decide(3, step_facts("white", 4, 4, {1, 4}, 7, 1))
    assert [g.role for g in d.constraints.goals][:2] == ["compensation", "return-to-start"]
    task_goal = world.cell_center(7)
    pt, role = goal_of(d.constraints, np.array([0.0, 0.01]), task_goal)
    assert role == "compensation" and world.cell_of(pt.reshape(1, 2))[0] == 1
    # Without R11 the repair heads for the nearest legal cell, here the task's.
    plain = LegalLayer(load_lawset("lawsets/paper.ddl"), load_interpretation("center-at-rest"),
                       world, engine=ENGINE).decide(0, step_facts("white", 4, 4, {1, 4}, 7, 1))
    pt2, _ = goal_of(plain.constraints, np.array([0.0, 0.01]), task_goal)
    assert world.cell_of(pt2.reshape(1, 2))[0] == 7


def test_parse_tasks_forms() -> None:
    from ddlc.errors import DdlcError
    from ddlc.harness.plan.experiment import parse_tasks
    from ddlc.lower.world_file import load_world

    w = load_world()
    assert parse_tasks("0-8, 1->7,3to5", w) == [(0, 8), (1, 7), (3, 5)]
    assert parse_tasks("0,3", w) == [(0, 8), (3, 5)]
    assert len(parse_tasks("all", w)) == 8 and (4, 4) not in parse_tasks("all", w)
    for bad in ("x", "4-4", "0-9"):
        with pytest.raises(DdlcError, match="--tasks"):
            parse_tasks(bad, w)


def test_third_party_model_by_entry_point_runs_an_episode(tmp_path, monkeypatch) -> None:
    """A world model is one class registered in ``ddlc.models``; no plan/ code names it."""
    from ddlc.harness.plan.models import MODELS

    (tmp_path / "plug_model.py").write_text(
        "import numpy as np\n"
        "from ddlc.harness.model import Model, Prediction\n"
        "class Still(Model):\n"
        "    'predicts that nothing moves'\n"
        "    name = 'still'\n"
        "    default_samples = 16\n"
        "    def __init__(self, ctx):\n"
        "        self.world = ctx.world\n"
        "    def root(self, obs):\n"
        "        return np.asarray(obs['cube_xy'], dtype=float)\n"
        "    def position(self, state):\n"
        "        return np.asarray(state, dtype=float).reshape(2)\n"
        "    def predict(self, state, strokes, traces=False):\n"
        "        return Prediction(np.repeat(self.position(state)[None], len(strokes), 0))\n"
    )
    dist = tmp_path / "plug_model-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: plug-model\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[ddlc.models]\nstill = plug_model:Still\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(MODELS, "_entries", dict(MODELS._entries))
    monkeypatch.setattr(MODELS, "_loaded_entry_points", False)
    assert "still" in MODELS.names() and MODELS.entry("still").origin.startswith("entry point")
    cfg = RunConfig(agent="social", model="still", engine=ENGINE, max_steps=2)
    assert cfg.planner().samples == 16  # the model's own default
    runner = Runner(cfg)
    ep = runner.run(EpisodeSpec(0, 8, 0))
    assert ep.meta["model"] == "still" and ep.id.startswith("social-baseline-still-")
    # it never predicts motion, so the planner finds no edge and the robot never moves
    assert all(s.frozen for s in ep.steps)
    import sys

    sys.modules.pop("plug_model", None)
