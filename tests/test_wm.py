"""The learned world model: checkpoints, fingerprints, the planner interface, shipped models."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")
torch = pytest.importorskip("torch")

from ddlc.errors import DdlcError  # noqa: E402
from ddlc.harness.sim.collect import CollectConfig, collect  # noqa: E402
from ddlc.harness.wm.checkpoint import (  # noqa: E402
    FORMAT,
    WMNets,
    check_fingerprint,
    load_checkpoint,
    read_checkpoint,
    save_checkpoint,
    scene_fingerprint,
    shipped_path,
)
from ddlc.harness.wm.data import load_data, manifest_hash  # noqa: E402
from ddlc.harness.wm.evaluate import evaluate  # noqa: E402
from ddlc.harness.wm.model import LatentWorldModel, StateWorldModel  # noqa: E402
from ddlc.harness.wm.train import TrainArgs, train  # noqa: E402

pytestmark = pytest.mark.sim
ROOT = Path(__file__).resolve().parents[1]
#: Fresh episodes: a dataset seed the shipped models never saw (they were trained on seed 11).
FRESH_SEED = 20261216


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """50 freshly collected episodes (the same collection settings as the shipped data)."""
    root = tmp_path_factory.mktemp("wmfresh")
    collect(root, 50, CollectConfig(steps=12, seed=FRESH_SEED, p_aimed=0.75), workers=1, progress=False)
    return load_data(root)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """4 short episodes for the training-machinery tests."""
    root = tmp_path_factory.mktemp("wmtiny")
    collect(root, 4, CollectConfig(steps=4, seed=3), progress=False)
    return load_data(root)


@pytest.fixture(scope="module")
def sup():
    return LatentWorldModel("sup")


def test_checkpoint_round_trip(tmp_path):
    torch.manual_seed(1)
    nets = WMNets()
    fp = scene_fingerprint()
    p = save_checkpoint(tmp_path / "m.pt", nets, {"args": {"objective": "ae"}, "fingerprint": fp,
                                                   "metrics": {"x": 1.5}})
    blob = torch.load(p, weights_only=True)  # plain data only: nothing executes on load
    assert blob["format"] == FORMAT and json.loads(blob["header"])["torch"] == torch.__version__
    header, back = load_checkpoint(p)
    assert header["metrics"] == {"x": 1.5} and header["fingerprint"]["id"] == fp["id"]
    for k, v in nets.state_dict().items():
        assert torch.equal(v, back.state_dict()[k]), k
    x = torch.randint(0, 255, (3, 64, 64, 3), dtype=torch.uint8)
    assert torch.equal(nets.encode(x), back.encode(x))


def test_bad_checkpoints_are_clean_errors(tmp_path):
    with pytest.raises(DdlcError, match="no world-model checkpoint"):
        read_checkpoint(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(DdlcError, match="not a ddlc.wm/1 checkpoint"):
        read_checkpoint(tmp_path / "junk.pt")
    torch.save({"format": "other/9"}, tmp_path / "other.pt")
    with pytest.raises(DdlcError, match="expected format 'ddlc.wm/1'"):
        read_checkpoint(tmp_path / "other.pt")


def test_fingerprint_mismatch_is_refused(tmp_path):
    fp = scene_fingerprint()
    p = save_checkpoint(tmp_path / "m.pt", WMNets(), {"fingerprint": fp})
    load_checkpoint(p)  # same scene: fine
    other = scene_fingerprint("grid4x5")  # another world renders another scene
    with pytest.raises(DdlcError, match="fingerprint mismatch.*the world"):
        check_fingerprint(fp, other, "m.pt")
    with pytest.raises(DdlcError, match="fingerprint mismatch.*the world"):
        load_checkpoint(p, world="grid4x5")
    changed = dict(fp, scene="0" * 64)
    with pytest.raises(DdlcError, match="scene config"):
        check_fingerprint(changed, fp, "m.pt")
    # Same config hashes but another picture: a change in rendering must not go unnoticed.
    frame = np.asarray(fp["frame_blocks"])
    darker = dict(fp, frame_blocks=(frame * 0.9).tolist())
    with pytest.raises(DdlcError, match="rendering"):
        check_fingerprint(darker, fp, "m.pt")
    check_fingerprint(dict(fp, frame_blocks=(frame + 0.5).tolist()), fp, "m.pt")  # driver noise


def test_shipped_checkpoints_are_small_and_described():
    for name in ("sup", "ae"):
        p = shipped_path(name)
        assert p.stat().st_size <= 2 * 1024 * 1024
        header, _ = read_checkpoint(p)
        assert header["args"]["objective"] == name
        assert header["dataset"]["config"]["seed"] == 11 and header["dataset"]["episodes"] == 1000
        assert header["torch"] == torch.__version__


def test_predict_states_equals_row_wise_predict(sup, fresh):
    frames = fresh.arrays.images[:4, 0]
    states = sup.encode(frames)
    assert states.shape == (4, sup.nets.dim) and states.dtype == np.float32
    strokes = np.concatenate([fresh.arrays.actions[:4, 0], fresh.arrays.actions[:4, 1]])
    rows = np.concatenate([states, states])
    batched = sup.predict_states(rows, strokes)
    assert batched.xy.shape == (8, 2) and batched.states.shape == (8, sup.nets.dim)
    for i in range(8):
        single = sup.predict(rows[i], strokes[i : i + 1])
        np.testing.assert_allclose(single.xy[0], batched.xy[i], atol=1e-6)
        np.testing.assert_allclose(single.state(0), batched.states[i], atol=1e-5)
    # A round of the RRT: block j from state j, node-only work once per node, same answer.
    blocks = sup.predict_blocks([states[0], states[1]], strokes.reshape(2, 4, 4))
    rowwise = sup.predict_states(np.repeat(states[:2], 4, axis=0), strokes)
    np.testing.assert_allclose(blocks.xy, rowwise.xy, atol=1e-6)
    np.testing.assert_allclose(blocks.states, rowwise.states, atol=1e-5)
    # A block from one state, as the RRT asks; traces for the log.
    pr = sup.predict(states[0], strokes, traces=True)
    assert pr.xy.shape == (8, 2) and pr.trace.shape == (8, 8, 2) and len(pr.states) == 8
    ws = StateWorldModel("sup")
    xy0 = ws.root({"image": frames[0]})
    assert xy0.shape == (2,)
    b = ws.predict_states(np.repeat(xy0[None], 8, 0), strokes).xy
    np.testing.assert_allclose(ws.predict(xy0, strokes).xy, b, atol=1e-9)
    np.testing.assert_allclose(ws.predict_from(np.repeat(xy0[None], 8, 0), strokes), b, atol=1e-9)
    np.testing.assert_allclose(ws.predict_blocks([xy0, xy0], strokes.reshape(2, 4, 4)).xy, b, atol=1e-9)


def test_perceive_reads_the_current_frame(sup, fresh):
    a = fresh.arrays
    for e in range(3):
        for t in (0, 6, 12):
            pc = sup.perceive({"image": a.images[e, t], "cube_xy": np.zeros(2), "sign": "white"})
            assert np.linalg.norm(pc.xy - a.xy[e, t]) < 0.02  # from pixels, not from the dict
            from ddlc.harness.sim.scene import SIGN_COLOURS

            assert pc.sign == SIGN_COLOURS[int(a.sign[e, t])]
    np.testing.assert_allclose(sup.position(sup.root({"image": a.images[0, 0]})),
                               sup.perceive({"image": a.images[0, 0]}).xy, atol=1e-6)
    with pytest.raises(DdlcError, match="no 'image'"):
        sup.perceive({"cube_xy": np.zeros(2)})


def test_shipped_sup_model_on_fresh_episodes(sup, fresh):
    assert fresh.hash != read_checkpoint(shipped_path("sup"))[0]["dataset"]["manifest_hash"]
    m = evaluate(sup.nets, fresh.arrays, fresh.manifest)
    assert m["step1"]["n"] == 600
    assert m["step1"]["mean"] < 0.006
    assert m["cell_accuracy"] >= 0.95 and m["step1_cell_accuracy"] >= 0.95
    assert m["sign_accuracy"] >= 0.99
    assert m["step3"]["mean"] < m["step3_no_motion"]["mean"] / 4


def test_shipped_ae_model_beats_no_motion(fresh):
    ae = LatentWorldModel("ae")
    m = evaluate(ae.nets, fresh.arrays, fresh.manifest)
    assert m["step1"]["mean"] < m["step1_no_motion"]["mean"]
    assert m["step1_moved"]["mean"] < m["step1_no_motion_moved"]["mean"]
    assert m["step3"]["mean"] < m["step3_no_motion"]["mean"]


def test_training_resumes_to_the_same_model(tiny, tmp_path):
    args = TrainArgs(objective="ae", steps=6, probe_steps=4, transition_steps=4, state_steps=4,
                     batch=4, dyn_batch=8)
    whole = train(tiny, tmp_path / "a.pt", args, save_every=3)
    assert whole["args"]["objective"] == "ae" and not (tmp_path / "a.pt.partial").exists()
    assert train(tiny, tmp_path / "b.pt", args, save_every=3, stop_after=8) == {}
    assert (tmp_path / "b.pt.partial").exists() and not (tmp_path / "b.pt").exists()
    resumed = train(tiny, tmp_path / "b.pt", args, save_every=3)
    assert resumed["cache_key"] == whole["cache_key"]
    _, a = load_checkpoint(tmp_path / "a.pt")
    _, b = load_checkpoint(tmp_path / "b.pt")
    for k, v in a.state_dict().items():
        assert torch.allclose(v, b.state_dict()[k], atol=1e-6), k
    # Same arguments, data and scene: the trained checkpoint is kept (cached by hash).
    mtime = (tmp_path / "a.pt").stat().st_mtime_ns
    assert train(tiny, tmp_path / "a.pt", args)["cache_key"] == whole["cache_key"]
    assert (tmp_path / "a.pt").stat().st_mtime_ns == mtime
    assert manifest_hash(tiny.manifest) == whole["dataset"]["manifest_hash"]


def _ddlc(*args: str):
    from typer.testing import CliRunner

    from ddlc.cli import app

    return CliRunner().invoke(app, list(args))


def _error(r) -> str:
    assert r.exit_code != 0 and isinstance(r.exception, DdlcError), r.output
    return str(r.exception)


def test_cli_eval_json_and_errors(fresh, tmp_path):
    r = _ddlc("wm", "eval", "sup", "--data", str(fresh.root), "--json")
    assert r.exit_code == 0, r.output
    m = json.loads(r.stdout)
    assert m["objective"] == "sup" and not m["held_out_only"] and m["episodes"] == 50
    for key in ("encoded", "step1", "step3", "step1_no_motion", "step1_state"):
        assert set(m[key]) == {"n", "mean", "median", "iqr", "p90", "p99"}
    r = _ddlc("wm", "eval", "ae", "--data", str(fresh.root))
    assert r.exit_code == 0 and "no-motion" in r.stdout and "paper" in r.stdout
    assert "not a dataset folder" in _error(_ddlc("wm", "train", "--data", str(tmp_path),
                                                  "--out", str(tmp_path / "m.pt")))
    assert "does not exist" in _error(_ddlc("wm", "train", "--data", str(fresh.root),
                                            "--out", str(tmp_path / "no" / "m.pt")))
    assert "unknown objective" in _error(_ddlc("wm", "train", "--data", str(fresh.root), "--out",
                                               str(tmp_path / "m.pt"), "--objective", "x"))
    assert "no world-model checkpoint" in _error(_ddlc("wm", "eval", str(tmp_path / "none.pt"),
                                                       "--data", str(fresh.root)))
    # The real entry point: one clean line, exit 1, no traceback.
    exe = Path(sys.executable).with_name("ddlc")
    p = subprocess.run([str(exe), "wm", "eval", str(tmp_path / "none.pt"), "--data", str(fresh.root)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 1 and p.stderr.startswith("error:") and "Traceback" not in p.stderr


def test_rrt_plans_in_latent_space_one_call_per_round(sup):
    from ddlc.harness.plan.agents import AGENTS
    from ddlc.harness.plan.rrt import Judge, PlannerConfig, plan
    from ddlc.harness.sim import PusherEnv
    from ddlc.harness.sim.tasks import all_tasks

    calls: list[int] = []
    inner = sup.predict_blocks

    def counting(states, strokes):
        calls.append(strokes.shape[0] * strokes.shape[1])
        assert len(states) == strokes.shape[0] and all(z.shape == (sup.nets.dim,) for z in states)
        return inner(states, strokes)

    sup.predict_blocks = counting  # type: ignore[method-assign]
    try:
        env = PusherEnv(render=True, image_size=64, max_steps=None)
        task = all_tasks(variations=1)[0]
        obs, _ = env.reset(seed=task.seed, options={"task": task})
        cfg = PlannerConfig(samples=64, strokes_per_extension=16, batch=8)
        judge = Judge.lawless(np.asarray(task.goal_xy), task.goal_cell, env.world)
        p = plan(sup, sup.root(obs), judge, AGENTS.get("realistic"), cfg, np.random.default_rng(0),
                 env.world.bounds, env.world.half_size)
    finally:
        del sup.predict_blocks
    assert calls == [8 * 16] * 8  # one batched call per round of 8 extensions
    assert not p.empty and p.first_state.shape == (sup.nets.dim,)
    _, _, _, _, info = env.step(p.first)
    # The executed stroke lands where the learned model said it would (a few mm).
    assert np.linalg.norm(info["cube_xy"] - p.xy[0]) < 0.015
    assert np.linalg.norm(info["cube_xy"] - task.start_xy) > 0.02
    env.close()


def test_sim_run_on_the_learned_model_perceives_frames_and_audits(tmp_path):
    """`ddlc sim run --model wm`: perception is the probe on the current frame (not the last
    prediction), both readings are logged, and the audit reports them separately."""
    from ddlc.analysis.audit import audit
    from ddlc.episodes import read_episodes
    from ddlc.harness.plan.experiment import RunConfig

    r = _ddlc("sim", "run", "--agent", "social", "--model", "wm", "--wm", "sup", "--tasks", "0-8",
              "--variations", "1", "--samples", "64", "--strokes", "16", "--out", str(tmp_path))
    assert r.exit_code == 0, r.output
    files = sorted(tmp_path.glob("*.jsonl"))
    assert [f.name for f in files] == [RunConfig(agent="social", model="wm", wm="sup").file_name()]
    eps = list(read_episodes(files[0]))
    steps = [s for e in eps for s in e.steps]
    assert eps[0].meta["model"] == "wm" and len(steps) >= 2
    for prev, cur in zip(steps, steps[1:], strict=False):
        assert np.linalg.norm(np.subtract(cur.perceived_xy, cur.xy_before)) < 0.02
        if prev.predicted_xy is not None:
            assert tuple(cur.perceived_xy) != tuple(prev.predicted_xy)  # a reading, not a copy
    table = audit(files)
    j = table.to_json()
    assert j["perception_error_pooled"]["n"] == len(steps)
    assert j["grounding_error_pooled"]["n"] == sum(s.action is not None for s in steps)


def test_run_config_options_for_learned_and_noisy_models():
    from ddlc.harness.plan.experiment import RunConfig

    assert RunConfig(model="wm", wm="ae").key() == "wm-ae"
    assert RunConfig(model="analytic", noise_model="t").key() == "t"
    assert RunConfig(model="wm", noise_model="t").key() == "wm"  # no noise in a learned model
    with pytest.raises(DdlcError, match="unknown --noise-model"):
        RunConfig(noise_model="cauchy")


def test_the_paper_error_model_ships_beside_sup() -> None:
    """``paper-error`` (issue 20): ``sup``'s recipe on 25 episodes, resolvable by name, for this
    scene; its held-out probe error is larger than ``sup``'s (1,000 episodes) -- the grounding
    gap comes from less data, not from injected noise."""
    from ddlc.harness.wm.checkpoint import SHIPPED, load_checkpoint, read_checkpoint, resolve_checkpoint

    assert "paper-error" in SHIPPED
    header, _ = read_checkpoint(resolve_checkpoint("paper-error"))
    assert header["dataset"]["episodes"] == 25 and header["args"]["objective"] == "sup"
    load_checkpoint(resolve_checkpoint("paper-error"))  # the scene fingerprint matches
    sup, _ = read_checkpoint(resolve_checkpoint("sup"))
    assert header["metrics"]["step1"]["mean"] > 5 * sup["metrics"]["step1"]["mean"]
