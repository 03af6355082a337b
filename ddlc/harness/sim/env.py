"""The pusher environment: one planar stroke per step, a ``gymnasium.Env``, cloneable state.

A stroke ``[x_start, y_start, dx, dy]`` (metres) moves the paddle (a kinematic capsule) above the
start point, lowers it, drives it at constant speed along ``(dx, dy)``, lifts it and waits for the
cube to come to rest.  If the lowered paddle would overlap the cube at the start point the paddle
cannot come down: it makes the stroke at hover height and the cube stays put (``info["blocked"]``).

The cube slides on two joints (x, y): rotation is locked by construction, and the table is
modelled by joint damping (viscous drag) plus friction loss, so the only contact in the scene is
paddle-cube.  A stroke without rendering costs about a hundred ``mj_step`` calls.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from ddlc.errors import DdlcError
from ddlc.harness.sim.gl import import_mujoco
from ddlc.harness.sim.render import classify_sign, make_renderer, project
from ddlc.harness.sim.scene import (
    MAX_IMAGE,
    MIN_IMAGE,
    SIGN_COLOURS,
    SceneConfig,
    build_model,
    layout,
    load_config,
    resolve_world,
)

mujoco = import_mujoco()  # after ddlc.harness.sim.gl has chosen MUJOCO_GL



@dataclass(frozen=True)
class SimState:
    """A snapshot of everything that evolves: physics, paddle, sign, step counter, task."""

    qpos: np.ndarray
    qvel: np.ndarray
    qacc_warmstart: np.ndarray
    time: float
    sign: str
    steps: int
    task: Any = None


@dataclass(frozen=True)
class StrokeResult:
    """What :meth:`PusherEnv.simulate_strokes` returns for N candidate strokes.

    ``cube_xy`` (N,2) final cube centres; ``traces`` N arrays (K_i,2) of the centre during each
    stroke (``None`` unless asked); ``states`` the :class:`SimState` after each stroke (``None``
    unless asked); ``blocked`` (N,) strokes whose paddle could not come down.
    """

    cube_xy: np.ndarray
    blocked: np.ndarray
    traces: list[np.ndarray] | None = None
    states: list[SimState] | None = None


@dataclass
class _Stroke:
    trace: np.ndarray
    blocked: bool
    touched: bool
    sim_time: float
    extra: dict[str, Any] = field(default_factory=dict)


def stroke_array(action: Any) -> np.ndarray:
    """A stroke as a (4,) float array, or a :class:`DdlcError` for anything but 4 finite numbers."""
    a = np.asarray(action, dtype=float).reshape(-1)
    if a.shape != (4,) or not np.all(np.isfinite(a)):
        raise DdlcError(f"a stroke is 4 finite numbers [x_start, y_start, dx, dy], got {a!r}")
    return a


#: Longest sign colour name (the ``sign`` observation is a :class:`gymnasium.spaces.Text`).
_SIGN_TEXT = spaces.Text(
    max_length=max(map(len, SIGN_COLOURS)),
    min_length=min(map(len, SIGN_COLOURS)),
    charset="".join(sorted(set("".join(SIGN_COLOURS)))),
)


class PusherEnv(gymnasium.Env):
    """The MuJoCo pusher world (see the module docstring and ``docs/simulator.md``).

    ``world``: a :class:`ddlc.lower.world.World`, a world file or a shipped name (default: the paper's
    3x3 world).  ``scenario``: a scenario -- an object with ``world`` and optionally
    ``initial_sign`` (or ``sign``), ``tasks`` (a list of tasks, or a task set with ``pairs``,
    ``variations``, ``seed``, ``margin``) and ``max_steps``; or a name/file that
    ``ddlc.harness.scenario.load_scenario`` loads.  It gives the world (unless ``world`` is given), the
    initial sign, the horizon, and the tasks ``reset`` draws from when no task is given.
    ``render`` (or ``render_mode="rgb_array"``): produce ``obs["image"]`` (RGB uint8,
    ``image_size`` square, 32..224 px) through EGL/OSMesa/GLFW; ``False`` for physics only.
    ``max_steps``: ``truncated`` becomes true after that many strokes (``None``: never;
    default: the scenario's ``max_steps``, else 12).
    ``trace_every``: keep every n-th physics sub-step in the trace.
    ``frames_in_obs`` (attribute, default ``True``): ``False`` leaves ``image`` out of what
    ``reset``/``step`` return, for a caller that renders only the frames it uses (``render()``).

    ``action_space``: ``Box`` of strokes ``[x_start, y_start, dx, dy]``: the start on the table
    (the world's grid plus ``table_margin``), ``|dx|, |dy|`` up to the table's larger side.
    ``observation_space``: ``Dict`` of ``image`` (with rendering), ``proprio`` (paddle x, y, z),
    ``cube_xy`` (the true cube centre) and ``sign`` (the colour shown, a ``Text``).
    Registered with gymnasium as ``ddlc/Pusher-v0`` (``import ddlc.harness.sim`` first).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}
    embodiment = "paddle"  # ddlc.harness.sim.scene.EMBODIMENTS

    def __init__(
        self,
        world: Any = None,
        render: bool = True,
        image_size: int = 64,
        max_steps: int | None | str = "scenario",
        config: SceneConfig | None = None,
        camera: str = "main",
        trace_every: int = 1,
        scenario: Any = None,
        render_mode: str | None = None,
    ) -> None:
        if not MIN_IMAGE <= int(image_size) <= MAX_IMAGE:
            raise DdlcError(f"image_size must be {MIN_IMAGE}..{MAX_IMAGE} px, got {image_size}")
        if render_mode is not None:
            if render_mode not in self.metadata["render_modes"]:
                modes = self.metadata["render_modes"]
                raise DdlcError(f"render_mode must be one of {modes}, not {render_mode!r}")
            render = True
        self.render_mode = "rgb_array" if render else None
        self.scenario = _resolve_scenario(scenario)
        if world is None and self.scenario is not None:
            world = getattr(self.scenario, "world", None)
        self.world = resolve_world(world)
        self.config = config or load_config()
        self.image_size = int(image_size)
        if max_steps == "scenario":  # the scenario's horizon, else 12 strokes
            max_steps = int(getattr(self.scenario, "max_steps", None) or 12)
        self.max_steps = max_steps
        self.camera = camera
        self.trace_every = max(1, int(trace_every))
        self.model = self._build_model()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._sign_gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "sign")
        self._cube_bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "cube")
        self._origin = m.body_pos[self._cube_bid, :2].copy()  # slide joints measure from here
        # qpos/qvel layout: cube x, y (0:2), paddle x, y, z (2:5)
        self._p = slice(2, 5)
        self.half_size = float(self.world.half_size)
        pd = self.config.paddle
        self.pusher_radius = float(pd["radius"])
        self._z_down = float(pd["push_height"]) + self.pusher_radius
        self._z_up = 2 * self.half_size + float(pd["hover"]) + self.pusher_radius
        self.layout = layout(self.world, self.config)
        self._home = np.array([*self.layout.home_xy, self._z_up], dtype=float)
        self._speed = float(pd["speed"])
        self._decel = float(pd["decel_distance"])
        self._profiles: dict[float, np.ndarray] = {}
        self._settle_max = int(math.ceil(float(pd["settle_max"]) / m.opt.timestep))
        self._settle_speed = float(pd["settle_speed"])
        self._clearance = float(pd["clearance"])
        self._renderer: Any = None
        self.frames_in_obs = True
        if render:
            self._renderer = make_renderer(m, self.image_size)
        self.np_random = np.random.default_rng()
        self.task: Any = None
        self.steps = 0
        self._sign = "white"
        sc = self.scenario
        self._initial_sign = str(getattr(sc, "initial_sign", None) or getattr(sc, "sign", None) or "white")
        if self._initial_sign not in SIGN_COLOURS:
            raise DdlcError(f"scenario sign {self._initial_sign!r}: expected one of {SIGN_COLOURS}")
        self._tasks = _task_source(getattr(sc, "tasks", None), self.world) if sc is not None else None
        x0, y0, x1, y1 = self.world.bounds
        self._reset_physics(np.array([(x0 + x1) / 2, (y0 + y1) / 2]))
        self.action_space, self.observation_space = self._spaces()

    # -- gymnasium API ------------------------------------------------------------------------
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode.  ``options``: ``task`` (a :class:`~ddlc.harness.sim.tasks.Task`: cube at
        ``task.start_xy``), or ``cube_xy``; ``sign`` (default: the scenario's, else ``"white"``).
        Without either the cube starts on a task drawn from the scenario's tasks, or (no
        scenario) at a random pose fully inside the grid, drawn from the env's RNG."""
        super().reset(seed=seed)  # seeds self.np_random (PCG64 of SeedSequence(seed))
        options = dict(options or {})
        self.task = options.get("task")
        if self.task is None and options.get("cube_xy") is None and self._tasks is not None:
            self.task = self._tasks(self.np_random)
        if self.task is not None:
            xy = np.asarray(self.task.start_xy, dtype=float)
        elif options.get("cube_xy") is not None:
            xy = np.asarray(options["cube_xy"], dtype=float).reshape(2)
        else:
            x0, y0, x1, y1 = self.world.bounds
            h = self.half_size
            xy = self.np_random.uniform([x0 + h, y0 + h], [x1 - h, y1 - h])
        self._reset_physics(xy)
        self.steps = 0
        self.set_sign(options.get("sign", self._initial_sign))
        trace = self.cube_xy[None, :].copy()
        return self._obs(), self._info(trace, blocked=False, touched=False)

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Execute one stroke; returns ``(obs, reward, terminated, truncated, info)``.

        ``reward`` is minus the cube's distance to the task's goal point (0 without a task);
        ``terminated`` is true when the cube centre is in the task's goal cell; ``truncated``
        when ``max_steps`` strokes have been made.
        """
        s = self._stroke(action, keep_trace=True)
        self.steps += 1
        info = self._info(s.trace, blocked=s.blocked, touched=s.touched)
        info.update(s.extra)  # what an embodiment adds (the Franka's outcome, tracking error)
        reward, terminated = 0.0, False
        if self.task is not None:
            reward = -float(np.linalg.norm(info["cube_xy"] - np.asarray(self.task.goal_xy)))
            terminated = bool(info["cell"] == int(self.task.goal_cell))
        truncated = self.max_steps is not None and self.steps >= self.max_steps
        return self._obs(), reward, terminated, bool(truncated), info

    def render(self) -> np.ndarray:  # type: ignore[override]
        """The camera's RGB frame (``image_size`` square, uint8)."""
        if self._renderer is None:
            raise DdlcError("this PusherEnv was made with render=False: no images")
        self._renderer.update_scene(self.data, camera=self.camera)
        return self._renderer.render()

    def project(self, points: Any) -> np.ndarray:
        """Pixel ``(col, row)`` (N,2) of world points (N,3) in this env's frames."""
        return project(self.model, self.data, points, self.image_size, self.camera)

    def sign_pixels(self) -> np.ndarray:
        """Pixel ``(col, row)`` (1,2) of the rule sign's centre."""
        return self.project(self.data.geom_xpos[self._sign_gid][None, :])

    def read_sign(self, image: np.ndarray) -> str:
        """The sign colour seen in ``image`` (a 3x3 patch around the sign's centre)."""
        c, r = np.round(self.sign_pixels()[0]).astype(int)
        patch = image[max(r - 1, 0) : r + 2, max(c - 1, 0) : c + 2]
        return classify_sign(patch, self.config)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> PusherEnv:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- sign ---------------------------------------------------------------------------------
    @property
    def sign(self) -> str:
        return self._sign

    def set_sign(self, colour: str) -> None:
        """Show ``colour`` (white, yellow, green, red) on the rule sign."""
        if colour not in SIGN_COLOURS:
            raise DdlcError(f"unknown sign colour {colour!r}; expected one of {SIGN_COLOURS}")
        self._sign = colour
        self.model.geom_rgba[self._sign_gid, :3] = self.config.sign_rgb(colour)

    # -- state --------------------------------------------------------------------------------
    @property
    def cube_xy(self) -> np.ndarray:
        """Ground-truth cube centre (2,)."""
        return self._origin + self.data.qpos[:2]

    def cube_xy_of(self, state: SimState) -> np.ndarray:
        """The cube centre (2,) recorded in a saved state (without restoring it)."""
        return self._origin + np.asarray(state.qpos[:2], dtype=float)

    @property
    def paddle_pos(self) -> np.ndarray:
        """Paddle position (x, y, z of the capsule's lower centre) (3,)."""
        return self.data.qpos[self._p].copy()

    def get_state(self) -> SimState:
        """A cheap snapshot (a few small array copies) to restore with :meth:`set_state`."""
        d = self.data
        return SimState(
            qpos=d.qpos.copy(),
            qvel=d.qvel.copy(),
            qacc_warmstart=d.qacc_warmstart.copy(),
            time=float(d.time),
            sign=self._sign,
            steps=self.steps,
            task=self.task,
        )

    def set_state(self, state: SimState) -> None:
        """Restore a :meth:`get_state` snapshot exactly (physics, paddle, sign, counters)."""
        d = self.data
        d.qpos[:] = state.qpos
        d.qvel[:] = state.qvel
        d.qacc_warmstart[:] = state.qacc_warmstart
        d.time = state.time
        self.steps = state.steps
        self.task = state.task
        if state.sign != self._sign:
            self.set_sign(state.sign)
        mujoco.mj_forward(self.model, d)

    def simulate_strokes(
        self,
        state: SimState | None,
        strokes: Any,
        traces: bool = False,
        states: bool = False,
    ) -> StrokeResult:
        """Roll each stroke of ``strokes`` (N,4) from ``state`` (default: the current state),
        without rendering, and put the env back where it was.  The oracle's physics model."""
        arr = np.asarray(strokes, dtype=float).reshape(-1, 4)
        saved = self.get_state()
        start = saved if state is None else state
        xy = np.empty((len(arr), 2))
        blocked = np.zeros(len(arr), dtype=bool)
        out_traces: list[np.ndarray] | None = [] if traces else None
        out_states: list[SimState] | None = [] if states else None
        try:
            for i, a in enumerate(arr):
                self.set_state(start)
                s = self._stroke(a, keep_trace=traces)
                xy[i] = self.cube_xy
                blocked[i] = s.blocked
                if out_traces is not None:
                    out_traces.append(s.trace)
                if out_states is not None:
                    self.steps += 1
                    out_states.append(self.get_state())
        finally:
            self.set_state(saved)
        return StrokeResult(cube_xy=xy, blocked=blocked, traces=out_traces, states=out_states)

    # -- internals ----------------------------------------------------------------------------
    def _build_model(self) -> Any:
        """The scene's ``MjModel`` (an embodiment other than the paddle overrides this)."""
        return build_model(self.world, self.config, self.image_size)

    def _reset_physics(self, xy: np.ndarray) -> None:
        d = self.data
        mujoco.mj_resetData(self.model, d)
        d.qpos[:2] = np.asarray(xy, dtype=float) - self._origin
        d.qpos[self._p] = self._home
        mujoco.mj_forward(self.model, d)

    def _profile(self, length: float) -> np.ndarray:
        """Fraction of the stroke done at each step boundary (0 ... 1): cruise at ``speed``,
        then brake uniformly over the last ``decel_distance`` so the cube stops with the paddle
        instead of coasting on."""
        key = round(length, 9)
        prof = self._profiles.get(key)
        if prof is not None:
            return prof
        if length <= 0:
            prof = np.zeros(1)
        else:
            v, dt = self._speed, self.model.opt.timestep
            brake = min(self._decel, length / 2)
            t_cruise = (length - brake) / v
            total = t_cruise + 2 * brake / v
            t = np.arange(1, math.ceil(total / dt) + 1) * dt
            t[-1] = total
            tb = np.clip(t - t_cruise, 0.0, None)
            s = np.minimum(t, t_cruise) * v + v * tb - 0.5 * (v * v / (2 * brake)) * tb**2
            prof = np.concatenate([[0.0], np.minimum(s / length, 1.0)])
        if len(self._profiles) < 4096:
            self._profiles[key] = prof
        return prof

    @property
    def clearance(self) -> float:
        """How far (m) beyond its radius the lowered paddle must stay from the cube at a stroke's start."""
        return self._clearance

    def _clear_of_cube(self, p: np.ndarray) -> bool:
        """Whether the lowered paddle at ``p`` (2,) keeps ``clearance`` from the cube."""
        q = np.abs(p - self.cube_xy) - self.half_size
        dist = float(np.linalg.norm(np.maximum(q, 0.0))) + min(float(q.max()), 0.0)
        return dist > self.pusher_radius + self._clearance

    def _stroke(self, action: Any, keep_trace: bool) -> _Stroke:
        a = stroke_array(action)
        m, d = self.model, self.data
        p0, delta = a[:2], a[2:]
        length = float(np.hypot(*delta))
        t0 = float(d.time)
        trace = [self.cube_xy.copy()] if keep_trace else []
        qpos, qvel, p = d.qpos, d.qvel, self._p
        qvel[p] = 0.0
        qpos[p] = (p0[0], p0[1], self._z_up)  # travel to above the start point
        mujoco.mj_step(m, d)
        blocked = not self._clear_of_cube(p0)
        z = self._z_up if blocked else self._z_down
        qpos[p] = (p0[0], p0[1], z)  # lower (kinematic: one step)
        qvel[p] = 0.0
        mujoco.mj_step(m, d)
        touched = False
        frac = self._profile(length)  # stroke fraction at each step boundary
        n = len(frac) - 1
        dt = m.opt.timestep
        every = self.trace_every
        for i in range(n):
            # Pose at the start of this step, velocity over it: what the contact solver sees.
            f, df = frac[i], (frac[i + 1] - frac[i]) / dt
            qpos[2] = p0[0] + f * delta[0]
            qpos[3] = p0[1] + f * delta[1]
            qpos[4] = z
            qvel[2], qvel[3], qvel[4] = df * delta[0], df * delta[1], 0.0
            mujoco.mj_step(m, d)
            if d.ncon:
                touched = True
            if keep_trace and ((i + 1) % every == 0 or i + 1 == n):
                trace.append(self.cube_xy.copy())
        end = p0 + delta
        qpos[p] = (end[0], end[1], self._z_up)  # lift
        qvel[p] = 0.0
        chunk = 5
        for _ in range(0, self._settle_max, chunk):
            mujoco.mj_step(m, d, nstep=chunk)
            if keep_trace:
                trace.append(self.cube_xy.copy())
            if abs(qvel[0]) < self._settle_speed and abs(qvel[1]) < self._settle_speed:
                break
        # At rest: drop the residual creep below settle_speed, park the paddle exactly.
        qvel[:] = 0.0
        qpos[p] = (end[0], end[1], self._z_up)
        mujoco.mj_forward(m, d)
        tr = np.asarray(trace) if keep_trace else self.cube_xy[None, :].copy()
        return _Stroke(trace=tr, blocked=blocked, touched=touched, sim_time=float(d.time) - t0)

    def _spaces(self) -> tuple[spaces.Box, spaces.Dict]:
        tx0, ty0, tx1, ty1 = self.layout.table
        reach = max(tx1 - tx0, ty1 - ty0)
        action = spaces.Box(
            low=np.array([tx0, ty0, -reach, -reach]),
            high=np.array([tx1, ty1, reach, reach]),
            dtype=np.float64,
        )
        obs: dict[str, spaces.Space[Any]] = {}
        if self._renderer is not None:
            obs["image"] = spaces.Box(0, 255, (self.image_size, self.image_size, 3), dtype=np.uint8)
        # The paddle ends where a stroke from the action space can take it; the cube stays on the
        # table (its slide joints' range; the slack covers the soft joint limit).
        obs["proprio"] = spaces.Box(
            low=np.array([tx0 - reach, ty0 - reach, 0.0], dtype=np.float32),
            high=np.array([tx1 + reach, ty1 + reach, 2 * self._z_up], dtype=np.float32),
            dtype=np.float32,
        )
        h = self.half_size
        obs["cube_xy"] = spaces.Box(
            low=np.array([tx0, ty0]) - h, high=np.array([tx1, ty1]) + h, dtype=np.float64
        )
        obs["sign"] = _SIGN_TEXT
        return action, spaces.Dict(obs)

    def _obs(self) -> dict[str, Any]:
        obs: dict[str, Any] = {}
        if self._renderer is not None and self.frames_in_obs:
            obs["image"] = self.render()
        obs["proprio"] = self.data.qpos[self._p].astype(np.float32)
        obs["cube_xy"] = self.cube_xy.copy()
        obs["sign"] = self._sign
        return obs

    def _info(self, trace: np.ndarray, blocked: bool, touched: bool) -> dict[str, Any]:
        xy = self.cube_xy.copy()
        cell = int(self.world.cell_of(xy[None, :])[0])
        return {
            "cube_xy": xy,
            "cell": cell,
            "off_grid": cell < 0,
            "trace": trace,
            "sign": self._sign,
            "step": self.steps,
            "blocked": blocked,
            "touched": touched,
            "time": float(self.data.time),
        }


def _task_source(tasks: Any, world: Any) -> Any:
    """A function ``rng -> Task`` drawing from a scenario's tasks: a list of tasks, or a task set
    (``pairs``, ``variations``, ``seed``, ``margin``: a pair and a variation are drawn, the task
    is made as ``ddlc.harness.sim.tasks.make_task`` makes it); None when there are none."""
    if tasks is None:
        return None
    if hasattr(tasks, "pairs"):
        from ddlc.harness.sim.tasks import make_task

        pairs = list(tasks.pairs)
        nv = int(getattr(tasks, "variations", 1) or 1)
        if not pairs:
            return None

        def draw(rng: np.random.Generator) -> Any:
            i, v = int(rng.integers(len(pairs))), int(rng.integers(nv))
            s, g = pairs[i]
            return make_task(world, s, g, v, i, seed=int(getattr(tasks, "seed", 0)),
                             margin=float(getattr(tasks, "margin", 0.002)))

        return draw
    listed = list(tasks)
    if not listed:
        return None
    return lambda rng: listed[int(rng.integers(len(listed)))]


def _resolve_scenario(scenario: Any) -> Any:
    """A scenario object as given, or one loaded by name/path through ``ddlc.harness.scenario``."""
    if scenario is None or not isinstance(scenario, str | os.PathLike):
        return scenario
    try:
        from ddlc.harness.scenario import load_scenario  # type: ignore[import-not-found, attr-defined]
    except ImportError:
        raise DdlcError(
            f"scenario {str(scenario)!r}: scenario files need ddlc.harness.scenario, which this install lacks"
        ) from None
    return load_scenario(scenario)


_PHYSICS: dict[int, PusherEnv] = {}


def physics_env(world: Any = None) -> PusherEnv:
    """A cached render-free env for ``world`` (one per world object per process)."""
    key = id(world)
    env = _PHYSICS.get(key)
    if env is None:
        env = _PHYSICS[key] = PusherEnv(world=world, render=False, max_steps=None)
    return env


def simulate_strokes(
    state: SimState | None,
    strokes: Any,
    traces: bool = False,
    states: bool = False,
    env: PusherEnv | None = None,
) -> StrokeResult:
    """Where each stroke (N,4) leaves the cube from ``state``: the planner's physics model.

    Uses ``env`` (default: a cached render-free env of the default world; ``state`` must come
    from an env of the same world) and leaves its state unchanged.
    """
    return (env or physics_env()).simulate_strokes(state, strokes, traces=traces, states=states)
