"""World models as the planner sees them: declared capabilities (``ddlc.harness.model.Model``),
perception apart from prediction (the analytic model's perception error, R10's false
positives), the sign's vocabulary from the scenario, one lawset analysis per process, and the
default analytic run unchanged (a golden file made on the commit before these changes)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from ddlc.errors import DdlcError  # noqa: E402
from ddlc.harness.model import Model, ModelContext  # noqa: E402
from ddlc.harness.plan.experiment import EpisodeSpec, RunConfig, Runner  # noqa: E402
from ddlc.harness.plan.models import MODELS, AnalyticPushModel, make_model, model_class  # noqa: E402
from ddlc.lower.world_file import load_world

GOLDEN = Path(__file__).parent / "golden" / "analytic-episodes.json"


def test_default_analytic_episodes_are_unchanged() -> None:
    """No perception noise (the default): every step and outcome as before the change."""
    want = json.loads(GOLDEN.read_text())
    for agent, ref in sorted(want.items()):
        run = Runner(RunConfig(agent=agent, max_steps=4)).run(EpisodeSpec(3, 5, 0))
        ep = json.loads(json.dumps(run.to_json()))
        steps = [{k: v for k, v in s.items() if k != "timings"} for s in ep["steps"]]
        assert ep["id"] == ref["id"]
        assert steps == ref["steps"], agent
        assert ep["outcome"] == ref["outcome"], agent


def test_builtin_models_declare_their_capabilities() -> None:
    for name in MODELS.names():
        assert issubclass(model_class(name), Model), name
    assert model_class("wm").needs_frames and model_class("wm-state").needs_frames
    assert not model_class("analytic").needs_frames and model_class("analytic").uses_noise
    assert model_class("physics").ground_truth and not model_class("physics").uses_noise
    assert model_class("physics").default_samples == 128 and model_class("wm").default_samples == 512
    # the run's name follows the declarations: noise names an analytic run only
    assert RunConfig(noise=0.02).key() == "noise0.02" and RunConfig(model="wm", noise=0.02).key() == "wm"
    assert RunConfig(perception_noise=0.03).key() == "pnoise0.03"
    assert RunConfig(model="wm", perception_noise=0.03).key() == "wm"


def test_a_registered_non_model_is_a_clean_error(monkeypatch) -> None:
    monkeypatch.setattr(MODELS, "_entries", dict(MODELS._entries))
    MODELS.register("not-a-model", dict, help="a dict")
    with pytest.raises(DdlcError, match="not a subclass of ddlc.harness.model.Model"):
        make_model("not-a-model", ModelContext(world=load_world()))


def test_base_perceive_default_is_the_last_prediction_or_the_truth() -> None:
    m = make_model("analytic", ModelContext(world=load_world()))
    true, pred = np.array([0.1, 0.0]), np.array([0.12, 0.01])
    assert np.array_equal(m.perceive({"cube_xy": true, "predicted_xy": None}).xy, true)
    assert np.array_equal(m.perceive({"cube_xy": true, "predicted_xy": pred}).xy, pred)
    physics = model_class("physics")
    assert physics.ground_truth  # a ground-truth model perceives the true pose, whatever it predicted
    assert np.array_equal(Model.perceive.__get__(object.__new__(physics))(
        {"cube_xy": true, "predicted_xy": pred}).xy, true)


def test_perception_error_is_its_own_seeded_draw() -> None:
    """The perceived pose is the true one plus an error of sd ``perception_noise``; drawing it
    leaves the prediction noise's stream alone."""
    w = load_world()
    ctx = ModelContext(world=w, seed=5, noise=0.015, perception_noise=0.02)
    a, b = make_model("analytic", ctx), make_model("analytic", ModelContext(world=w, seed=5, noise=0.015))
    strokes = np.array([[-0.1, 0.0, 0.08, 0.0]] * 16)
    true = np.array([0.0, 0.0])
    errs = []
    for _ in range(200):
        errs.append(a.perceive({"cube_xy": true, "predicted_xy": None}).xy - true)
        np.testing.assert_array_equal(a.predict(true, strokes).xy, b.predict(true, strokes).xy)
    e = np.asarray(errs)
    assert 0.016 < e.std() < 0.024 and abs(e.mean()) < 0.004
    again = make_model("analytic", ctx)
    np.testing.assert_array_equal(again.perceive({"cube_xy": true}).xy, true + e[0])
    with pytest.raises(DdlcError, match="perception noise must be >= 0"):
        AnalyticPushModel(w, perception_noise=-1.0)
    with pytest.raises(DdlcError, match="--perception-noise"):
        RunConfig(perception_noise=-0.1)


def test_perception_noise_gives_r10_false_positives_in_an_analytic_arm(tmp_path) -> None:
    """Perceived in the centre while truly outside: R10's repair duty engages (a false positive
    the audit counts), reproducibly from the seed."""
    from ddlc.analysis.audit import audit
    from ddlc.episodes import EpisodeWriter

    cfg = RunConfig(agent="deviant", perception_noise=0.03, max_steps=2)
    runner = Runner(cfg)
    ep = runner.run(EpisodeSpec(2, 6, 0))
    w = runner.world
    assert all(s.perceived_xy != s.xy_before for s in ep.steps)
    false_pos = [s for s in ep.steps if int(w.cell_of(np.asarray([s.xy_before]))[0]) != 4
                 and any(c.rule == "R10" and c.literal == "[O]exit_cell(4)" for c in s.conclusions)]
    assert false_pos and "in_cell(4)" in false_pos[0].facts and "occupies(4)" not in false_pos[0].facts

    def what(e):  # everything but the timings
        return [(s.xy_before, s.perceived_xy, s.predicted_xy, s.action, s.facts, s.conclusions)
                for s in e.steps]

    assert what(Runner(cfg).run(EpisodeSpec(2, 6, 0))) == what(ep)  # seeded: the same episode
    log = tmp_path / cfg.file_name()
    with EpisodeWriter(log, fsync=False) as out:
        out.write(ep)
    rules = audit([log]).to_json()["agents"][0]["rules"]
    r10 = next(r for r in rules if r["rule"] == "R10" and r["literal"] == "[O]exit_cell(4)")
    assert r10["false_positive"] >= 1


def test_sign_vocabulary_comes_from_the_scenario(tmp_path) -> None:
    from ddlc.harness.plan.legal import LegalLayer
    from ddlc.harness.scenario import Signs, load_scenario
    from ddlc.lang.lawset import load_lawset
    from ddlc.lower.interpret import load_interpretation

    base = load_scenario("paper-baseline")
    assert base.signs == Signs("white", ("red", "green"))
    orig = Path(base.path).read_text().replace('"../tasks.toml"', json.dumps(
        str(Path(base.path).parent.parent / "tasks.toml")))

    def with_verdicts(v: str) -> str:
        return orig.replace('initial = "white"', f'initial = "white"\nverdicts = {v}')

    (tmp_path / "s.toml").write_text(with_verdicts('["green"]'))
    mine = load_scenario(str(tmp_path / "s.toml"))
    assert mine.signs.verdicts == ("green",)
    law, w = load_lawset("lawsets/paper.ddl"), load_world()
    # R7b: back in a yellow cell after the centre, on a yellow sign -> +d sign(red)
    facts = ["cube", "sign(yellow)", "in_cell(3)", "occupies(3)", "visited(4)", "visited(3)",
             "goal_cell(5)", "start_cell(3)"]
    paper = LegalLayer(law, load_interpretation("center-at-rest"), w, signs=base.signs)
    assert paper.decide(0, facts).sign_next == "red"
    only_green = LegalLayer(law, load_interpretation("center-at-rest"), w, signs=mine.signs)
    assert only_green.decide(0, facts).sign_next is None  # red is not a verdict of this scenario
    (tmp_path / "bad.toml").write_text(with_verdicts('["blue"]'))
    with pytest.raises(DdlcError, match="sign.verdicts"):
        load_scenario(str(tmp_path / "bad.toml"))


def test_a_lawset_is_analysed_once_per_process(tmp_path, monkeypatch) -> None:
    import ddlc.lang.lawset as lawset_mod
    from ddlc.harness.scenario import cached_lawset

    src = Path("lawsets/paper.ddl").read_text()
    f = tmp_path / "law.ddl"
    f.write_text(src)
    calls: list[Path] = []
    real = lawset_mod.analyse
    monkeypatch.setattr(lawset_mod, "analyse", lambda p, **kw: calls.append(p) or real(p, **kw))
    cfg = RunConfig(agent="social", lawset=str(f), max_steps=1)
    cfg.check()
    Runner(cfg)
    Runner(RunConfig(agent="deviant", lawset=str(f), max_steps=1))
    assert len(calls) == 1 and cached_lawset(f) is cached_lawset(str(f))
    f.write_text(src + "\n% edited\n")
    cached_lawset(f)
    assert len(calls) == 2  # a changed file is analysed again


def test_the_model_registry_imports_neither_torch_nor_the_simulator() -> None:
    """Every command lists the models; only building a learned one may import torch."""
    import subprocess
    import sys

    code = ("import sys, ddlc.harness.plan.models as m; m.model_class('wm').needs_frames; "
            "print(sorted(x for x in ('torch', 'mujoco', 'gymnasium') if x in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
