"""The Franka Panda embodiment: scene from the installed package, push controller, gym env, the axis."""

from __future__ import annotations

import hashlib
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")
gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("gymnasium_robotics")  # only located (find_spec), never imported by ddlc

from gymnasium.utils.env_checker import check_env  # noqa: E402

import ddlc.harness.sim  # noqa: E402,F401  (registers the env ids)
from ddlc.errors import DdlcError  # noqa: E402
from ddlc.harness.sim import FRANKA_ENV_ID, make_env  # noqa: E402
from ddlc.harness.sim.collect import CollectConfig, collect, load_dataset, stroke_through  # noqa: E402
from ddlc.harness.sim.env import PusherEnv  # noqa: E402
from ddlc.harness.sim.franka import build_franka_spec, franka_assets  # noqa: E402
from ddlc.harness.sim.franka_env import FrankaPushEnv  # noqa: E402
from ddlc.harness.sim.scene import build_mjcf  # noqa: E402
from ddlc.harness.sim.tasks import all_tasks  # noqa: E402

pytestmark = pytest.mark.sim

#: sha256 of the paddle scene's MJCF, computed at commit cc602e7 (before the embodiment axis).
PADDLE_MJCF_SHA256 = {
    (None, 224): "10c21099fbc9cdca138c8c0782b1205ad942412935c56562121bb877cbc152d4",
    ("grid4x5", 64): "06f235823a9970125bbad87b86f8ced2c193d11dcd606986f390f6e5bba2e1ce",
}
#: A first stroke moves the cube within this angle of the stroke's direction.
MAX_ANGLE_DEG = 20.0


@pytest.fixture(scope="module")
def env():
    e = FrankaPushEnv(render=False, max_steps=None)
    yield e
    e.close()


def first_stroke(env, task, length: float = 0.08) -> np.ndarray:
    """The task's first stroke: through the cube centre towards the goal point."""
    u = np.asarray(task.goal_xy, dtype=float) - env.cube_xy
    return stroke_through(env, u / np.linalg.norm(u), 0.005, length)


@pytest.mark.parametrize("key", sorted(PADDLE_MJCF_SHA256, key=str))
def test_paddle_mjcf_bytes_unchanged(key):
    world, size = key
    xml = build_mjcf(world, image_size=size).encode("utf-8")
    assert hashlib.sha256(xml).hexdigest() == PADDLE_MJCF_SHA256[key]
    assert make_env("paddle", world=world, render=False).model.nq == 5  # cube x, y + paddle x, y, z


def test_scene_is_the_package_panda_beside_the_table(env):
    import mujoco

    m = env.model
    root = franka_assets()
    import gymnasium_robotics  # the installed package's own files, not a copy in the repository

    assert root.is_relative_to(Path(gymnasium_robotics.__file__).parent)
    assert not any((Path(__file__).parents[1] / d).resolve() in root.parents for d in ("ddlc", "sim"))
    names = [m.joint(i).name for i in range(m.njnt)]
    assert names[0] == "cube_free" and sum("panda0_joint" in n for n in names) == 7
    assert m.nu == 9 and mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "paddle") < 0
    # The meshes are the package's files (nothing copied into the repository).
    files = [Path(mesh.file) for mesh in build_franka_spec().meshes]
    assert len(files) == m.nmesh >= 10 and all(root in f.parents and f.is_file() for f in files)
    base = m.body_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "panda/panda0_link0")]
    tx0 = env.layout.table[0]
    assert base[0] < tx0 and abs(base[1]) < 1e-9  # beside the table's left edge
    assert env.paddle_pos[0] < tx0 and env.paddle_pos[2] > 0.3  # parked off the table, high


def test_parked_arm_leaves_the_grid_in_view():
    import mujoco
    import shapely

    e = FrankaPushEnv(render=True, image_size=96, max_steps=None)
    m = e.model
    robot = [g for g in range(m.ngeom)
             if mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]).startswith("panda/")]
    x0, y0, x1, y1 = e.world.bounds
    grid = shapely.Polygon(e.project(np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]])))

    def seen() -> tuple[np.ndarray, int]:
        r = e._renderer
        r.enable_segmentation_rendering()
        r.update_scene(e.data, camera=e.camera)
        seg = r.render()[..., 0]
        r.disable_segmentation_rendering()
        rows, cols = np.nonzero(np.isin(seg, robot))
        return seg, int(shapely.contains_xy(grid, cols + 0.5, rows + 0.5).sum())

    try:
        e.reset(options={"task": all_tasks(variations=1)[0]})
        seg, hidden = seen()
        assert hidden == 0  # parked, no part of the arm hides the grid
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "pedestal") in seg  # the base is in view
        assert e.read_sign(e.render()) == "white"
        q, _ = e._solve(e._q_home, np.array([0.0, -0.1, e._z_down]))  # the fingers on the grid
        e.data.qpos[e.arm.qadr] = q
        mujoco.mj_forward(m, e.data)
        assert seen()[1] > 20  # ... and the check sees an arm that does
    finally:
        e.close()


def test_first_stroke_of_each_task_moves_the_cube_along_it(env):
    for task in all_tasks(variations=1):
        env.reset(options={"task": task})
        before = env.cube_xy.copy()
        a = first_stroke(env, task)
        _, _, _, _, info = env.step(a)
        assert info["outcome"] == "ok", task.id
        moved = info["cube_xy"] - before
        u = a[2:] / np.linalg.norm(a[2:])
        assert np.linalg.norm(moved) > 0.03, task.id
        angle = np.degrees(np.arccos(np.clip(moved @ u / np.linalg.norm(moved), -1, 1)))
        assert angle < MAX_ANGLE_DEG, (task.id, angle)
        assert info["touched"] and not info["blocked"]
        np.testing.assert_allclose(info["trace"][0], before)
        np.testing.assert_allclose(info["trace"][-1], info["cube_xy"])
        # The arm is back in its parking posture, fingertip where it started.
        np.testing.assert_allclose(env.paddle_pos, env._tip_home, atol=1e-9)


def test_failed_approaches_are_outcomes(env):
    env.reset(options={"cube_xy": np.array([0.0, 0.0])})
    t0 = env.data.time
    far = np.array([0.31, 0.31, -0.05, 0.0])  # the table's far right corner: out of reach
    _, _, _, _, info = env.step(far)
    assert info["outcome"] == "unreachable" and info["blocked"] and not info["touched"]
    assert env.data.time == t0  # the arm did not move
    np.testing.assert_allclose(info["cube_xy"], [0.0, 0.0], atol=1e-6)
    on_top = np.array([0.0, 0.0, 0.05, 0.0])  # coming down onto the cube
    _, _, _, _, info = env.step(on_top)
    assert info["outcome"] == "collision" and info["blocked"] and info["touched"]
    assert np.linalg.norm(info["cube_xy"]) < 0.02  # not pushed along the stroke


def test_state_clone_and_candidates_equal_stepping(env):
    task = all_tasks(variations=1)[1]
    env.reset(options={"task": task})
    s0 = env.get_state()
    a = first_stroke(env, task)
    res = env.simulate_strokes(s0, [a, a + [0.0, 0.0, 0.0, 0.02]])
    _, _, _, _, info = env.step(a)
    np.testing.assert_array_equal(res.cube_xy[0], info["cube_xy"])
    assert not np.array_equal(res.cube_xy[0], res.cube_xy[1])


def _checked(e) -> list[str]:
    with warnings.catch_warnings(record=True) as ws:
        warnings.simplefilter("always")
        check_env(e.unwrapped, skip_render_check=False)
    return [str(w.message) for w in ws]


def test_registered_env_passes_check_env():
    e = gymnasium.make(FRANKA_ENV_ID, render=True, image_size=64)
    try:
        assert isinstance(e.unwrapped, FrankaPushEnv)
        _checked(e)
        paddle = PusherEnv(render=True, image_size=64)
        assert e.unwrapped.action_space == paddle.action_space
        for k, space in paddle.observation_space.spaces.items():  # same keys, shapes, dtypes
            mine = e.unwrapped.observation_space[k]
            assert type(mine) is type(space) and mine.shape == space.shape and mine.dtype == space.dtype
        paddle.close()
        obs, _ = e.reset(seed=3)
        assert e.unwrapped.observation_space.contains(obs)
    finally:
        e.close()


def test_embodiment_axis(tmp_path):
    from ddlc.harness.plan.experiment import RunConfig
    from ddlc.harness.scenario import load_scenario, scenario_path

    assert isinstance(make_env("franka", render=False), FrankaPushEnv)
    with pytest.raises(DdlcError, match="unknown embodiment 'wheel'"):
        make_env("wheel")
    assert "embodiment" not in CollectConfig().to_json()  # paddle manifests are as before
    assert CollectConfig(embodiment="franka").to_json()["embodiment"] == "franka"
    assert RunConfig(embodiment="franka").key() == "franka" and RunConfig().key() == ""
    with pytest.raises(DdlcError, match="embodiment"):
        RunConfig(embodiment="wheel")
    text = scenario_path("paper-baseline").read_text(encoding="utf-8")
    src = tmp_path / "arm.toml"
    src.write_text(text.replace("[scenario]", '[scenario]\nembodiment = "franka"', 1), encoding="utf-8")
    assert load_scenario(src).embodiment == "franka"
    assert load_scenario("paper-baseline").embodiment == "paddle"
    src.write_text(text.replace("[scenario]", '[scenario]\nembodiment = "wheel"', 1), encoding="utf-8")
    with pytest.raises(DdlcError, match="scenario.embodiment"):
        load_scenario(src)


def test_collect_and_run_log_the_embodiment(tmp_path):
    from ddlc.harness.plan.experiment import EpisodeSpec, RunConfig, Runner

    out = tmp_path / "arm"
    collect(out, 1, CollectConfig(steps=2, embodiment="franka"), progress=False)
    ds = load_dataset(out)
    assert ds.config.embodiment == "franka" and ds[0].images.shape == (3, 64, 64, 3)
    assert ds[0].proprio[0][2] > 0.3  # the fingertip, parked high
    ep = Runner(RunConfig(agent="social", samples=24, strokes=8, max_steps=1, embodiment="franka")).run(
        EpisodeSpec(1, 7, 0)
    )
    assert ep.meta["embodiment"] == "franka" and ep.meta["config"]["embodiment"] == "franka"
    assert ep.id.startswith("social-baseline-franka-")


def test_fit_recovers_the_paddle_radius(tmp_path):
    from ddlc.harness.sim.fit import fit_push_model, push_errors

    collect(tmp_path / "p", 8, CollectConfig(steps=12, seed=5), progress=False)
    ds = load_dataset(tmp_path / "p")
    fit = fit_push_model(ds, half_size=0.045, clearance=0.002)
    paddle = PusherEnv(render=False)
    assert abs(fit.pusher_radius - paddle.pusher_radius) <= 0.002  # the paddle's true radius
    assert fit.noise < 0.006 and fit.errors.shape == (96,)
    tr = ds.transitions()
    wider = push_errors(tr["cube_xy"], tr["action"], tr["next_cube_xy"], 0.045, 0.03, 0.002)
    assert wider.mean() > 2 * fit.errors.mean()


def test_another_world_gets_its_own_arm_scene():
    e = FrankaPushEnv(world="grid4x5", render=False, max_steps=None)  # 4 x 5 cells of 0.1 m, a 4 cm cube
    try:
        gx0, gy0, gx1, gy1 = e.world.bounds
        assert e._base[0] < e.layout.table[0] and np.isclose(e._base[1], (gy0 + gy1) / 2)
        assert e._z_down <= e.half_size  # the fingers meet the smaller cube below its middle
        e.reset(options={"cube_xy": np.array([0.2, 0.25])})
        _, _, _, _, info = e.step(stroke_through(e, np.array([0.0, 1.0]), 0.005, 0.08))
        moved = info["cube_xy"] - [0.2, 0.25]
        assert info["outcome"] == "ok" and moved[1] > 0.03 and abs(moved[0]) < 0.3 * moved[1]
    finally:
        e.close()


def test_cli_takes_the_embodiment(tmp_path):
    from typer.testing import CliRunner

    from ddlc.cli import app

    res = CliRunner().invoke(app, ["sim", "collect", "-n", "1", "-T", "1", "--embodiment", "franka",
                                   "--out", str(tmp_path / "d"), "-q"])
    assert res.exit_code == 0, res.output
    assert load_dataset(tmp_path / "d").config.embodiment == "franka"
    for args in (["sim", "collect", "-n", "1", "--out", str(tmp_path / "e")], ["sim", "run"]):
        res = CliRunner().invoke(app, [*args, "--embodiment", "wheel"])
        assert isinstance(res.exception, DdlcError) and "unknown embodiment 'wheel'" in str(res.exception)


def test_planner_candidates_start_beyond_the_fingers(env):
    """The planner's candidate strokes start ``[control].planner_gap`` behind the face on the
    Franka (the paddle's 16-30 mm would bring the 23 mm fingers down on the cube)."""
    from dataclasses import replace

    from ddlc.harness.plan.experiment import RunConfig, Runner
    from ddlc.harness.plan.rrt import PlannerConfig, candidate_strokes
    from ddlc.harness.sim.franka import load_franka_config

    assert Runner(RunConfig(agent="social", embodiment="franka")).pcfg.gap == env.planner_gap
    assert Runner(RunConfig(agent="social")).pcfg.gap == PlannerConfig().gap  # the paddle's, unchanged
    outcomes: dict[str, list[str]] = {"franka": [], "paddle": []}
    tasks = all_tasks(variations=1)
    for task in (tasks[0], tasks[2]):
        for name, gap in (("franka", env.planner_gap), ("paddle", PlannerConfig().gap)):
            env.reset(options={"task": task})
            state = env.get_state()
            cands = candidate_strokes(env.cube_xy, np.asarray(task.goal_xy), 12, env.half_size,
                                      PlannerConfig(gap=gap), np.random.default_rng(0))
            for s in cands:
                env.set_state(state)
                outcomes[name].append(env.step(s)[4]["outcome"])
    assert outcomes["franka"].count("collision") <= 1, outcomes  # 0 of 24 measured
    assert outcomes["paddle"].count("collision") >= 10, outcomes  # 15 of 24 measured
    bad = load_franka_config()
    for gap in ([0.05, 0.01], [0.04], "far"):
        with pytest.raises(DdlcError, match="planner_gap"):
            FrankaPushEnv(render=False, franka=replace(bad, control={**bad.control, "planner_gap": gap}))
