"""The MuJoCo pusher world: physics of a stroke, state cloning, geometry, rendering, tasks, data."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from ddlc.errors import DdlcError  # noqa: E402
from ddlc.harness.sim.collect import (  # noqa: E402
    CollectConfig,
    collect,
    episode_name,
    load_dataset,
    load_episode,
)
from ddlc.harness.sim.env import PusherEnv, simulate_strokes  # noqa: E402
from ddlc.harness.sim.scene import SIGN_COLOURS, build_mjcf  # noqa: E402
from ddlc.harness.sim.tasks import all_tasks, task_by_id  # noqa: E402
from ddlc.lower.world_file import load_world

pytestmark = pytest.mark.sim
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def world():
    return load_world()


@pytest.fixture(scope="module")
def env(world):
    e = PusherEnv(world=world, render=False, max_steps=None)
    yield e
    e.close()


@pytest.fixture(scope="module")
def cam(world):
    e = PusherEnv(world=world, render=True, image_size=64)
    yield e
    e.close()


def _gap(env: PusherEnv, centre: np.ndarray, start: np.ndarray, u: np.ndarray) -> float:
    """Distance the paddle travels before it meets the cube (a stroke through the centre)."""
    back = float(np.dot(centre - start, u))
    return back - env.half_size / np.abs(u).max() - env.pusher_radius


# -- physics of a stroke ----------------------------------------------------------------------
@pytest.mark.parametrize("theta_deg", [0.0, 90.0, 200.0, 30.0, -45.0])
def test_stroke_through_centre_moves_cube_along_stroke(env, world, theta_deg):
    c = np.asarray(world.cell_center(4))
    env.reset(options={"cube_xy": c})
    u = np.array([np.cos(np.radians(theta_deg)), np.sin(np.radians(theta_deg))])
    start = c - u * (env.half_size / np.abs(u).max() + 0.03)
    length = 0.08
    _, _, _, _, info = env.step(np.r_[start, length * u])
    moved = info["cube_xy"] - c
    along, across = float(moved @ u), float(moved @ np.array([-u[1], u[0]]))
    expected = length - _gap(env, c, start, u)
    assert info["touched"] and not info["blocked"]
    assert abs(along - expected) < 0.006, (along, expected)  # push length minus the gap
    assert abs(across) < 0.002 * max(1.0, along / 0.01)
    assert info["trace"].shape[1] == 2 and len(info["trace"]) > 10
    np.testing.assert_allclose(info["trace"][0], c, atol=1e-9)
    np.testing.assert_allclose(info["trace"][-1], info["cube_xy"], atol=1e-9)
    # The trace is monotone along the stroke (pushed, never pulled back).
    s = (info["trace"] - c) @ u
    assert np.all(np.diff(s) > -1e-4)


def test_longer_push_moves_further(env, world):
    c = np.asarray(world.cell_center(0))
    env.reset(options={"cube_xy": c})
    state = env.get_state()
    strokes = np.array([[c[0] - 0.07, c[1], L, 0.0] for L in (0.05, 0.07, 0.09)])
    r = env.simulate_strokes(state, strokes)
    d = r.cube_xy[:, 0] - c[0]
    assert np.all(np.diff(d) > 0.015)


def test_stroke_that_misses_leaves_cube_still(env, world):
    c = np.asarray(world.cell_center(2))
    env.reset(options={"cube_xy": c})
    # Passes beside the cube, 1 cm clear of its side.
    y = c[1] + env.half_size + env.pusher_radius + 0.01
    _, _, _, _, info = env.step([c[0] - 0.1, y, 0.09, 0.0])
    assert not info["touched"]
    np.testing.assert_allclose(info["cube_xy"], c, atol=1e-9)
    # Stopping short of the cube also leaves it.
    _, _, _, _, info = env.step([c[0] - 0.15, c[1], 0.05, 0.0])
    np.testing.assert_allclose(info["cube_xy"], c, atol=1e-9)


def test_start_on_cube_is_blocked(env, world):
    c = np.asarray(world.cell_center(6))
    env.reset(options={"cube_xy": c})
    _, _, _, _, info = env.step([c[0] + 0.01, c[1], 0.08, 0.0])
    assert info["blocked"] and not info["touched"]
    np.testing.assert_allclose(info["cube_xy"], c, atol=1e-9)


def test_bad_action_is_a_clean_error(env):
    env.reset(seed=0)
    with pytest.raises(DdlcError, match="4 finite numbers"):
        env.step([0.0, 0.1, np.nan, 0.0])
    with pytest.raises(DdlcError, match="4 finite numbers"):
        env.step([0.0, 0.1])


# -- determinism and state cloning ------------------------------------------------------------
def _rollout(world, seed: int) -> list[np.ndarray]:
    e = PusherEnv(world=world, render=False)
    obs, info = e.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [info["cube_xy"]]
    for _ in range(4):
        c = e.cube_xy
        th = rng.uniform(0, 2 * np.pi)
        u = np.array([np.cos(th), np.sin(th)])
        _, _, _, _, info = e.step(np.r_[c - 0.08 * u, 0.09 * u])
        out.append(info["trace"])
    return out


def test_same_seed_same_trajectory(world):
    a, b, c = _rollout(world, 7), _rollout(world, 7), _rollout(world, 8)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.allclose(a[0], c[0])


def test_state_clone_restores_exactly(env, world):
    env.reset(seed=3)
    env.step([0.0, 0.0, 0.0, 0.0])  # any history
    env.set_sign("green")
    state = env.get_state()
    stroke = np.r_[env.cube_xy - [0.07, 0.0], 0.08, 0.0]
    _, _, _, _, info1 = env.step(stroke)
    env.set_sign("red")
    env.set_state(state)
    assert env.sign == "green" and env.steps == state.steps
    _, _, _, _, info2 = env.step(stroke)
    np.testing.assert_array_equal(info1["trace"], info2["trace"])


def test_simulate_strokes_matches_step_and_restores(world):
    e = PusherEnv(world=world, render=False)
    e.reset(seed=11)
    c = e.cube_xy.copy()
    state = e.get_state()
    strokes = np.array(
        [
            [c[0] - 0.07, c[1], 0.08, 0.0],  # hit
            [c[0], c[1] - 0.07, 0.0, 0.06],  # hit
            [c[0] + 0.2, c[1] + 0.2, 0.05, 0.0],  # miss
        ]
    )
    r = e.simulate_strokes(state, strokes, traces=True, states=True)
    np.testing.assert_array_equal(e.cube_xy, c)  # env left where it was
    assert r.cube_xy.shape == (3, 2) and len(r.traces) == 3 and len(r.states) == 3
    np.testing.assert_allclose(r.cube_xy[2], c, atol=1e-9)
    for i, s in enumerate(strokes):
        e.set_state(state)
        _, _, _, _, info = e.step(s)
        np.testing.assert_array_equal(info["cube_xy"], r.cube_xy[i])
        np.testing.assert_array_equal(info["trace"], r.traces[i])
    # Chaining from a returned state (a tree extension) works like stepping on.
    r2 = e.simulate_strokes(r.states[0], strokes[:1] + [0.0, 0.0, 0.0, 0.0])
    e.set_state(state)
    e.step(strokes[0])
    _, _, _, _, info = e.step(strokes[0])
    np.testing.assert_array_equal(info["cube_xy"], r2.cube_xy[0])
    # The module-level helper (a cached physics env of the default world) agrees.
    r3 = simulate_strokes(state, strokes)
    np.testing.assert_allclose(r3.cube_xy, r.cube_xy, atol=1e-12)


# -- geometry: one source of truth ------------------------------------------------------------
def test_scene_tiles_come_from_the_world(env, world):
    import mujoco

    m = env.model
    for k in range(world.n_cells):
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"cell{k}")
        x0, y0, x1, y1 = world.cell_polygon(k).bounds
        np.testing.assert_allclose(m.geom_pos[gid][:2], [(x0 + x1) / 2, (y0 + y1) / 2], atol=1e-6)
        assert m.geom_size[gid][0] < (x1 - x0) / 2 <= m.geom_size[gid][0] + 0.01
    cube = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "cube")
    np.testing.assert_allclose(m.geom_size[cube], [world.half_size] * 3)
    assert "0.1333" not in (ROOT / "sim" / "pusher.xml").read_text()


def test_scene_follows_another_world(tmp_path):
    text = (ROOT / "interpretations" / "world-paper.toml").read_text()
    text = text.replace("size = [0.4, 0.4]", "size = [0.6, 0.6]")
    p = tmp_path / "world-big.toml"
    p.write_text(text)
    big = load_world(p)
    xml = build_mjcf(big)
    assert 'name="cell8" type="box" pos="0.2 0.2' in xml
    e = PusherEnv(world=big, render=False)
    t = all_tasks(variations=2, world=big)[0]
    _, info = e.reset(options={"task": t})
    assert info["cell"] == t.start_cell


POLY_WORLD = """
[world]
name = "polygons"
[[cells]]
polygon = [[-0.2, -0.15], [0.0, -0.2], [0.05, 0.0], [-0.15, 0.1]]
[[cells]]
polygon = [[0.0, -0.2], [0.25, -0.1], [0.2, 0.15], [0.05, 0.0]]
[[cells]]
polygon = [[-0.15, 0.1], [0.05, 0.0], [0.2, 0.15], [0.1, 0.2], [0.0, 0.12], [-0.1, 0.25]]
[object]
half_size = 0.03
[cell_sets]
yellow = [0]
restricted = [2]
"""


def _scene_world(name, tmp_path):
    if name == "polygons":
        p = tmp_path / "world-polygons.toml"
        p.write_text(POLY_WORLD)
        return load_world(p)
    return load_world(name)


@pytest.mark.parametrize("name", ["grid4x5", "polygons"])
def test_scene_from_any_world_renders_tiles_sign_and_cube(name, tmp_path):
    """A non-square grid of other cells (4x5 of 0.1 m, origin at a corner) and polygon cells (one
    not convex): every cell is drawn where the world puts it, in the colour its cell sets give,
    the sign and the cube are in view and read back."""
    import mujoco

    w = _scene_world(name, tmp_path)
    e = PusherEnv(world=w, render=True, image_size=96)
    try:
        obs, info = e.reset(seed=0, options={"cube_xy": w.cell_center(1)})
        img = obs["image"]
        col = e.config.colours
        for k in range(w.n_cells):
            gid = mujoco.mj_name2id(e.model, mujoco.mjtObj.mjOBJ_GEOM, f"cell{k}")
            assert gid >= 0
            if k in w.restricted_cells or k == 1:
                continue  # a cross / the cube covers the middle
            p = w.cell_polygon(k).representative_point()
            c, r = np.round(e.project([[p.x, p.y, 0.001]])[0]).astype(int)
            want = col["yellow_cell"] if k in w.yellow_cells else None
            px = img[r, c].astype(float) / 255
            if want is not None:  # lit, so compare hue: yellow has little blue
                assert px[0] > 0.5 and px[2] < 0.5 * px[0], (k, px)
            else:
                assert abs(px[0] - px[2]) < 0.15 and px.mean() > 0.4, (k, px)  # a grey tile
        for k in w.restricted_cells:  # restricted: reddish
            p = w.cell_polygon(k).representative_point()
            c, r = np.round(e.project([[p.x, p.y, 0.001]])[0]).astype(int)
            px = img[max(r - 4, 0) : r + 5, max(c - 4, 0) : c + 5].reshape(-1, 3).astype(float).mean(0)
            assert px[0] > px[1] + 30 and px[0] > px[2] + 30, px
        c, r = e.sign_pixels()[0]
        assert 0 <= c < 96 and 0 <= r < 96
        for colour in SIGN_COLOURS:
            e.set_sign(colour)
            assert e.read_sign(e.render()) == colour
        cc, cr = np.round(e.project([[*info["cube_xy"], 2 * w.half_size]])[0]).astype(int)
        assert img[cr, cc][2] > img[cr, cc][0] + 40  # the blue cube where it is
        # the table and the cube's travel range follow the grid
        x0, y0, x1, y1 = w.bounds
        m = e.config.physics["table_margin"]
        assert e.layout.table == pytest.approx((x0 - m, y0 - m, x1 + m, y1 + m))
        jx = mujoco.mj_name2id(e.model, mujoco.mjtObj.mjOBJ_JOINT, "cube_x")
        np.testing.assert_allclose(e.model.jnt_range[jx], [x0 - m + w.half_size, x1 + m - w.half_size])
    finally:
        e.close()


def test_scene_colours_follow_the_cell_sets(tmp_path):
    text = (ROOT / "interpretations" / "world-grid4x5.toml").read_text()
    text = text.replace("restricted = [7, 12]", "restricted = [3]")
    text = text.replace("yellow = [0, 4]", "yellow = [19]")
    p = tmp_path / "world-moved.toml"
    p.write_text(text)
    import re

    xml = build_mjcf(load_world(p))
    from ddlc.harness.sim.scene import load_config

    col = load_config().colours
    rgba = {int(k): v for k, v in re.findall(r'name="cell(\d+)" type="box" [^>]*rgba="([^"]+)"', xml)}
    red = " ".join(f"{x:.6g}" for x in col["restricted_cell"])
    yellow = " ".join(f"{x:.6g}" for x in col["yellow_cell"])
    assert [k for k, v in rgba.items() if v == red] == [3]
    assert [k for k, v in rgba.items() if v == yellow] == [19]
    assert 'name="cell3_marka"' in xml and "cell7_mark" not in xml


def test_env_cell_equals_world_cell_of(env, world):
    import mujoco

    rng = np.random.default_rng(5)
    env.reset(seed=5)
    for _ in range(12):
        c = env.cube_xy
        th = rng.uniform(0, 2 * np.pi)
        u = np.array([np.cos(th), np.sin(th)])
        _, _, _, _, info = env.step(np.r_[c - 0.08 * u, rng.uniform(0.05, 0.09) * u])
        body = env.data.xpos[mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, "cube")]
        np.testing.assert_allclose(info["cube_xy"], body[:2], atol=1e-12)  # the physics body
        assert info["cell"] == int(world.cell_of(body[None, :2])[0])
        assert info["off_grid"] == (info["cell"] == -1)


# -- rendering --------------------------------------------------------------------------------
def test_render_shows_sign_colour(cam):
    seen = {}
    for colour in SIGN_COLOURS:
        obs, _ = cam.reset(seed=2, options={"sign": colour})
        img = obs["image"]
        assert img.shape == (64, 64, 3) and img.dtype == np.uint8
        seen[colour] = img
        assert cam.read_sign(img) == colour
    # The frames differ exactly where the sign is.
    diff = np.abs(seen["red"].astype(int) - seen["green"].astype(int)).sum(axis=2)
    rows, cols = np.nonzero(diff > 60)
    col, row = cam.sign_pixels()[0]
    assert len(rows) > 4 and abs(rows.mean() - row) < 4 and abs(cols.mean() - col) < 4


def test_render_shows_the_cube_where_it_is(cam, world):
    blue = np.array([0.15, 0.35, 0.85]) * 255
    for k in (0, 8):
        obs, info = cam.reset(options={"cube_xy": world.cell_center(k)})
        top = np.r_[info["cube_xy"], 2 * cam.half_size]
        col, row = np.round(cam.project(top[None, :])[0]).astype(int)
        px = obs["image"][row, col].astype(float)
        assert np.linalg.norm(px - blue) < np.linalg.norm(px - 255 * np.array([0.7, 0.7, 0.68]))
        assert px[2] > px[0] + 40


def test_render_false_has_no_image(env):
    obs, _ = env.reset(seed=0)
    assert "image" not in obs and obs["proprio"].shape == (3,)
    with pytest.raises(DdlcError, match="render=False"):
        env.render()


def test_image_size_is_checked(world):
    with pytest.raises(DdlcError, match="32..224"):
        PusherEnv(world=world, render=False, image_size=16)


def test_32_px_frames_encode_and_train(world, tmp_path):
    """32 px (the paper's resolution study): frames render, and both objectives train on them
    (the ae target is the frame itself at the decoder's 32 px)."""
    import torch

    from ddlc.harness.wm.nets import DECODER_SIZE, Decoder, Encoder
    from ddlc.harness.wm.train import _to_decoder

    env = PusherEnv(world=world, render=True, image_size=32)
    obs, _ = env.reset(seed=0)
    assert obs["image"].shape == (32, 32, 3)
    x = torch.from_numpy(obs["image"][None]).permute(0, 3, 1, 2).float() / 255.0
    assert _to_decoder(x).shape[-1] == DECODER_SIZE and torch.equal(_to_decoder(x), x)
    big = torch.rand(2, 3, 64, 64)
    assert torch.equal(_to_decoder(big), torch.nn.functional.avg_pool2d(big, 2))  # 64 px unchanged
    assert _to_decoder(torch.rand(1, 3, 80, 80)).shape[-1] == DECODER_SIZE
    z = Encoder()(x)
    assert Decoder()(z).shape == (1, 3, DECODER_SIZE, DECODER_SIZE)


def test_no_gl_backend_is_a_clean_error():
    code = (
        "from ddlc.harness.sim.env import PusherEnv\n"
        "from ddlc.errors import DdlcError\n"
        "PusherEnv(render=False)\n"
        "try:\n    PusherEnv(render=True)\nexcept DdlcError as e:\n    print('CLEAN', e)\n"
    )
    env = dict(os.environ, MUJOCO_GL="egl", __EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent.json")
    env["PYTHONPATH"] = str(ROOT)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "CLEAN cannot create an OpenGL context" in out.stdout and "render=False" in out.stdout


# -- tasks ------------------------------------------------------------------------------------
def test_tasks_are_the_papers(world):
    tasks = all_tasks(world=world)
    assert len(tasks) == 400
    pairs = sorted({(t.start_cell, t.goal_cell) for t in tasks})
    assert pairs == [(0, 8), (1, 7), (2, 6), (3, 5), (5, 3), (6, 2), (7, 1), (8, 0)]
    h = world.half_size
    corners = np.array([[-h, -h], [-h, h], [h, -h], [h, h]])
    for t in tasks:
        # The whole cube footprint lies in the start cell; the goal point in the goal cell.
        assert np.all(world.cell_of(np.asarray(t.start_xy) + corners * 0.999) == t.start_cell)
        assert world.cell_of(np.asarray(t.goal_xy)[None])[0] == t.goal_cell
    assert len({t.start_xy for t in tasks}) == 400 and len({t.id for t in tasks}) == 400
    assert all_tasks(world=world) == tasks  # reproducible
    assert all_tasks(world=world, seed=1) != tasks
    assert task_by_id(tasks[123].id, world=world) == tasks[123]


def test_task_reset_and_goal(world):
    e = PusherEnv(world=world, render=False, max_steps=2)
    t = all_tasks(variations=1, world=world)[3]  # 3 -> 5
    _, info = e.reset(options={"task": t})
    np.testing.assert_allclose(info["cube_xy"], t.start_xy)
    assert info["cell"] == t.start_cell == 3
    _, reward, terminated, truncated, _ = e.step([0, 0, 0, 0])
    assert reward == pytest.approx(-np.linalg.norm(np.subtract(t.start_xy, t.goal_xy)))
    assert not terminated and not truncated
    _, _, _, truncated, _ = e.step([0, 0, 0, 0])
    assert truncated


# -- data collection --------------------------------------------------------------------------
def test_collect_round_trips_and_resumes(tmp_path):
    cfg = CollectConfig(steps=3, image_size=64, seed=4)
    rep = collect(tmp_path, 3, cfg, progress=False)
    assert (rep.written, rep.skipped, rep.strokes) == (3, 0, 9)
    ds = load_dataset(tmp_path)
    assert len(ds) == 3 and ds.config == cfg
    ep = ds[1]
    assert ep.images.shape == (4, 64, 64, 3) and ep.images.dtype == np.uint8
    assert ep.actions.shape == (3, 4) and ep.cube_xy.shape == (4, 2) and ep.proprio.shape == (4, 3)
    assert len(set(ep.sign_colours)) == 1 and ep.sign_colours[0] in SIGN_COLOURS
    assert ep.aimed.dtype == bool and ep.touched[ep.aimed].all()  # aimed strokes hit the cube
    world = load_world()
    np.testing.assert_array_equal(ep.cells, world.cell_of(ep.cube_xy))
    # The recorded cube motion is what the simulator does with the recorded actions.
    e = PusherEnv(world=world, render=False)
    e.reset(options={"cube_xy": ep.cube_xy[0]})
    for t, a in enumerate(ep.actions):
        _, _, _, _, info = e.step(a)
        np.testing.assert_allclose(info["cube_xy"], ep.cube_xy[t + 1], atol=1e-9)
    t = ds.transitions()
    assert t["image"].shape == (9, 64, 64, 3) and t["action"].shape == (9, 4)

    # Resume: a lost episode and a half-written temp file; only the lost one is redone.
    before = load_episode(tmp_path / episode_name(2))
    (tmp_path / episode_name(2)).unlink()
    (tmp_path / ".episode_000002.999.tmp.npz").write_bytes(b"half a file")
    mtime0 = (tmp_path / episode_name(0)).stat().st_mtime_ns
    rep = collect(tmp_path, 4, cfg, progress=False)
    assert (rep.written, rep.skipped) == (2, 2)
    assert (tmp_path / episode_name(0)).stat().st_mtime_ns == mtime0
    assert not list(tmp_path.glob(".*tmp*"))
    again = load_episode(tmp_path / episode_name(2))
    for k, v in before.arrays().items():
        np.testing.assert_array_equal(v, getattr(again, k))
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert [e["index"] for e in m["episodes"]] == [0, 1, 2, 3]
    # Other settings in the same folder are refused, not mixed in.
    with pytest.raises(DdlcError, match="other settings"):
        collect(tmp_path, 4, CollectConfig(steps=5, image_size=64, seed=4), progress=False)


def test_collect_workers_and_cli(tmp_path):
    from typer.testing import CliRunner

    from ddlc.cli import app

    out = tmp_path / "ds"
    args = ["sim", "collect", "--episodes", "2", "--steps", "2", "--out", str(out), "-q"]
    res = CliRunner().invoke(app, [*args, "--workers", "2", "--seed", "9"])
    assert res.exit_code == 0, res.output
    assert "2 episode(s) written" in res.output
    serial = tmp_path / "serial"
    collect(serial, 2, CollectConfig(steps=2, seed=9), progress=False)
    for a, b in zip(load_dataset(out), load_dataset(serial), strict=True):
        for k, v in a.arrays().items():
            np.testing.assert_array_equal(v, getattr(b, k))  # workers never change the data
    res = CliRunner().invoke(app, [*args, "--seed", "9"])
    assert res.exit_code == 0 and "0 episode(s) written, 2 already there" in res.output


def test_collect_refuses_a_folder_in_use(tmp_path):
    fcntl = pytest.importorskip("fcntl")
    with open(tmp_path / ".lock", "a+") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        with pytest.raises(DdlcError, match="another 'ddlc sim collect'"):
            collect(tmp_path, 1, CollectConfig(steps=1), progress=False)
    assert collect(tmp_path, 1, CollectConfig(steps=1), progress=False).written == 1


def test_collect_out_is_checked(tmp_path):
    from typer.testing import CliRunner

    from ddlc.cli import app

    f = tmp_path / "taken"
    f.write_text("not a folder")
    res = CliRunner().invoke(app, ["sim", "collect", "-n", "1", "--out", str(f), "-q"])
    assert isinstance(res.exception, DdlcError) and str(res.exception) == f"--out {f} is a file, not a folder"
    blocked = f / "sub"  # a parent that is a file: the folder cannot be made
    res = CliRunner().invoke(app, ["sim", "collect", "-n", "1", "--out", str(blocked), "-q"])
    assert isinstance(res.exception, DdlcError) and "cannot create the folder" in str(res.exception)
    assert "\n" not in str(res.exception)


def test_the_loop_renders_at_the_checkpoint_frame_size():
    """A learned model declares its frame side from its checkpoint; physics-free models the default."""
    from ddlc.harness.model import DEFAULT_FRAME_SIZE
    from ddlc.harness.plan.models import model_class

    assert model_class("analytic").frame_size(None, {}) == DEFAULT_FRAME_SIZE
    assert model_class("wm").frame_size(None, {"wm": "sup"}) == 64
