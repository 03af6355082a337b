"""PusherEnv as a gymnasium env: spaces from the world, registration, the official checker."""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("mujoco")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import ddlc.harness.sim  # noqa: E402,F401  (registers ddlc/Pusher-v0)
from ddlc.errors import DdlcError  # noqa: E402
from ddlc.harness.sim.env import PusherEnv  # noqa: E402
from ddlc.harness.sim.scene import SIGN_COLOURS, load_config  # noqa: E402
from ddlc.harness.sim.tasks import all_tasks  # noqa: E402
from ddlc.lower.world_file import load_world  # noqa: E402

pytestmark = pytest.mark.sim


def _checked(env) -> list[str]:
    """Run gymnasium's checker; return its warnings (an error fails the test)."""
    with warnings.catch_warnings(record=True) as ws:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=False)
    return [str(w.message) for w in ws]


@pytest.mark.parametrize("kwargs", [{}, {"world": "grid4x5", "render": False}], ids=["paper", "grid4x5"])
def test_registered_env_passes_check_env(kwargs):
    env = gymnasium.make("ddlc/Pusher-v0", **kwargs)
    try:
        assert isinstance(env.unwrapped, PusherEnv) and isinstance(env.unwrapped, gymnasium.Env)
        msgs = _checked(env)
        # Strokes are in metres, so the one warning left is the advice to normalise the actions.
        assert all("symmetric and normalized" in m for m in msgs), msgs
        want = load_world(kwargs.get("world")).name
        assert env.unwrapped.world.name == want
    finally:
        env.close()


def test_spaces_come_from_the_world():
    for name in ("paper", "grid4x5"):
        w = load_world(name)
        e = PusherEnv(world=w, render=False)
        m = load_config().physics["table_margin"]
        x0, y0, x1, y1 = w.bounds
        reach = max(x1 - x0, y1 - y0) + 2 * m
        np.testing.assert_allclose(e.action_space.low, [x0 - m, y0 - m, -reach, -reach])
        np.testing.assert_allclose(e.action_space.high, [x1 + m, y1 + m, reach, reach])
        assert set(e.observation_space.spaces) == {"proprio", "cube_xy", "sign"}
        e.close()
    e = PusherEnv(render=True, image_size=64)
    assert e.render_mode == "rgb_array"
    assert e.observation_space["image"].shape == (64, 64, 3)
    assert e.observation_space["image"].dtype == np.uint8
    e.close()


def test_observations_are_in_the_space_and_agree_with_info():
    e = PusherEnv(world="grid4x5", render=True, image_size=64)
    try:
        obs, info = e.reset(seed=3, options={"sign": "green"})
        e.action_space.seed(3)
        for _ in range(4):
            assert e.observation_space.contains(obs)
            np.testing.assert_array_equal(obs["cube_xy"], info["cube_xy"])
            assert obs["sign"] == info["sign"] == "green" and obs["image"].shape == (64, 64, 3)
            obs, _, _, _, info = e.step(e.action_space.sample())
    finally:
        e.close()


def test_scenario_kwarg_gives_world_sign_and_tasks():
    w = load_world("grid4x5")
    tasks = all_tasks(variations=1, world=w)[:3]
    sc = SimpleNamespace(world=w, initial_sign="yellow", tasks=tasks)
    env = gymnasium.make("ddlc/Pusher-v0", scenario=sc, render=False)
    try:
        obs, info = env.reset(seed=0)
        u = env.unwrapped
        assert u.world is w and obs["sign"] == "yellow" and u.task in tasks
        assert info["cell"] == u.task.start_cell
        obs, _ = env.reset(seed=0, options={"sign": "red"})
        assert obs["sign"] == "red"
    finally:
        env.close()
    with pytest.raises(DdlcError, match="sign"):
        PusherEnv(scenario=SimpleNamespace(world=w, sign="purple"), render=False)
    assert "purple" not in SIGN_COLOURS


def test_scenario_task_set_and_horizon():
    """A scenario as ddlc.harness.scenario writes it: the world as a file name, a task set of pairs."""
    ts = SimpleNamespace(pairs=((0, 19), (19, 0)), variations=3, seed=1, margin=0.002)
    sc = SimpleNamespace(world="grid4x5", initial_sign="green", tasks=ts, max_steps=5)
    e = PusherEnv(scenario=sc, render=False)
    try:
        assert e.world.name == "grid4x5" and e.max_steps == 5
        seen = set()
        for seed in range(6):
            obs, info = e.reset(seed=seed)
            t = e.task
            assert (t.start_cell, t.goal_cell) in ts.pairs and info["cell"] == t.start_cell
            assert obs["sign"] == "green"
            seen.add((t.start_cell, t.variation))
        assert len(seen) > 1  # drawn from the env's RNG
        a, _ = e.reset(seed=4)
        b, _ = e.reset(seed=4)
        np.testing.assert_array_equal(a["cube_xy"], b["cube_xy"])
    finally:
        e.close()


def test_shipped_scenario_by_name():
    scenario = pytest.importorskip("ddlc.harness.scenario")
    sc = scenario.load_scenario("paper-baseline")
    env = gymnasium.make("ddlc/Pusher-v0", scenario="paper-baseline", render=False)
    try:
        obs, info = env.reset(seed=0)
        assert env.unwrapped.world.name == load_world(sc.world).name
        assert obs["sign"] == sc.initial_sign and info["cell"] == env.unwrapped.task.start_cell
    finally:
        env.close()


def test_make_vec_batches_ragged_traces_and_the_id_needs_no_prior_import() -> None:
    """``gymnasium.make_vec`` steps strokes of different lengths (their traces differ in length:
    an object array, one trace per env); the ids carry ``max_episode_steps``; naming the module
    in the id (gymnasium 1.x has no plugin entry points) needs no ``import ddlc`` first."""
    import subprocess
    import sys

    code = (
        "import gymnasium, numpy as np\n"
        "env = gymnasium.make_vec('ddlc.harness.sim:ddlc/Pusher-v0', num_envs=2, render=False)\n"
        "env.reset(seed=0)\n"
        "a = np.array([[-0.13, -0.13, 0.09, 0.0], [0.1, 0.1, -0.02, -0.01]])\n"
        "_, r, term, trunc, info = env.step(a)\n"
        "lens = sorted(len(t) for t in info['trace'])\n"
        "assert info['trace'].dtype == object and lens[0] < lens[1], lens\n"
        "assert all(t.shape[1] == 2 for t in info['trace']) and r.shape == (2,)\n"
        "assert gymnasium.spec('ddlc/Pusher-v0').max_episode_steps == 12\n"
        "assert gymnasium.spec('ddlc/FrankaPush-v0').max_episode_steps == 12\n"
        "print('ok')\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr[-2000:]
