"""``FrankaPushEnv``: the pusher world with a Franka Panda making the strokes (``ddlc/FrankaPush-v0``).

The same interface as :class:`ddlc.harness.sim.env.PusherEnv` -- one stroke
``[x_start, y_start, dx, dy]`` per step, the same action and observation spaces, ``info`` keys,
state cloning and ``simulate_strokes`` -- but the stroke is executed by the arm's controller
(``ddlc.harness.sim.franka_control``) on a free cube that slides and turns by contact.  ``proprio``
is the fingertip position; ``info`` adds ``outcome`` (``ok``, ``unreachable``, ``collision``) and
``tracking_error``; ``blocked`` is true for a failed approach (either of the last two).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from ddlc.errors import DdlcError
from ddlc.harness.sim.env import PusherEnv, SimState, _Stroke, stroke_array
from ddlc.harness.sim.franka import PREFIX, TOUCH_SENSOR, FrankaConfig, build_franka_model, load_franka_config
from ddlc.harness.sim.franka_control import ArmKinematics, StrokeLog, down_rotation, min_jerk
from ddlc.harness.sim.gl import import_mujoco

mujoco = import_mujoco()

#: Cartesian moves solve IK every KNOT-th physics step and interpolate the joints in between.
KNOT = 5
#: Joint posture the home IK starts from (the Panda's "ready" pose in this model's joint offsets).
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 0.0, 0.0])


def _gap(value: Any, where: str) -> tuple[float, float]:
    """``[control].planner_gap`` as (low, high) metres, 0 <= low <= high <= 1."""
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise DdlcError(f"[control].planner_gap: expected [low, high] in metres, got {value!r}"[:200],
                        where=where) from None
    if not 0.0 <= lo <= hi <= 1.0:
        raise DdlcError(f"[control].planner_gap: expected 0 <= low <= high <= 1 m, got {[lo, hi]}",
                        where=where)
    return lo, hi


class FrankaPushEnv(PusherEnv):
    """The pusher world with the Panda as the embodiment (see the module docstring).

    Takes :class:`PusherEnv`'s arguments, plus ``franka`` (a :class:`FrankaConfig`; default the
    shipped ``sim/franka.toml``).
    """

    embodiment = "franka"

    def __init__(self, *args: Any, franka: FrankaConfig | None = None, **kwargs: Any) -> None:
        self.franka = franka or load_franka_config()
        self._arm: ArmKinematics | None = None
        super().__init__(*args, **kwargs)
        c = self.franka.control
        self.pusher_radius = float(c["pusher_radius"])
        self._clearance = float(c["clearance"])
        #: where the planner's candidate strokes start behind the cube's face (PlannerConfig.gap)
        self.planner_gap = _gap(c.get("planner_gap"), str(self.franka.path))
        self._speed = float(c["speed"])
        self._decel = float(c["decel_distance"])
        self._settle_max = int(math.ceil(float(c["settle_max"]) / self.model.opt.timestep))
        self._settle_speed = float(c["settle_speed"])
        self._profiles: dict[float, np.ndarray] = {}
        self.action_space, self.observation_space = self._spaces()

    # -- the model ----------------------------------------------------------------------------
    def _build_model(self) -> Any:
        return build_franka_model(self.world, self.config, self.image_size, self.franka)

    @property
    def arm(self) -> ArmKinematics:
        """The arm's kinematics (built with the model; the parking posture solved once)."""
        if self._arm is None:
            self._setup_arm()
        assert self._arm is not None
        return self._arm

    def _setup_arm(self) -> None:
        m, c = self.model, self.franka.control
        arm = ArmKinematics(m, self.franka)
        self._arm = arm
        self._touch_adr = int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, TOUCH_SENSOR)])
        act = mujoco.mjtObj.mjOBJ_ACTUATOR
        aid = [mujoco.mj_name2id(m, act, f"{PREFIX}panda0_joint{i}") for i in range(1, 8)]
        if aid != list(range(aid[0], aid[0] + 7)):
            raise DdlcError("the Panda's arm actuators are not consecutive in the model")
        self._act = np.array(aid)
        self._act_slice = slice(aid[0], aid[0] + 7)
        self._joint_speed = np.asarray(c["joint_speed"], dtype=float)
        # Velocity feed-forward: a position servo kp with joint damping b lags by (b/kp) q'.
        self._lead = m.dof_damping[arm.dadr] / m.actuator_gainprm[self._act, 0]
        self._base = m.body_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "panda/panda0_link0")]
        q_ready = READY.copy()
        pos_ready, rot_ready = arm.fk(q_ready)
        self._yaw = math.atan2(rot_ready[1, 0], rot_ready[0, 0])
        self._rot = down_rotation(self._yaw)
        home = np.asarray(c["home"], dtype=float) + np.array([self._base[0], self._base[1], 0.0])
        arm.q_rest = q_ready
        q_home, err = arm.solve(q_ready, home, self._rot)
        if err > arm.tolerance:
            raise DdlcError(f"[control].home {list(c['home'])} is out of the arm's reach",
                            where=str(self.franka.path))
        arm.q_rest = q_home
        self._q_home = q_home
        self._tip_home = arm.fk(q_home)[0]
        self._z_down = min(float(c["push_height"]), self.half_size)  # at most the cube's mid-height
        self._z_hover = 2 * self.half_size + float(c["hover"])
        self._home = self._tip_home

    def _spaces(self) -> tuple[spaces.Box, spaces.Dict]:
        action, obs = super()._spaces()
        tx0, ty0, tx1, ty1 = self.layout.table
        reach = max(tx1 - tx0, ty1 - ty0)
        lo = np.minimum([tx0 - reach, ty0 - reach, 0.0], self._tip_home - 0.05)
        hi = np.maximum([tx1 + reach, ty1 + reach, 2 * self._z_hover], self._tip_home + 0.05)
        obs.spaces["proprio"] = spaces.Box(low=lo.astype(np.float32), high=hi.astype(np.float32),
                                           dtype=np.float32)
        return action, obs

    # -- state --------------------------------------------------------------------------------
    @property
    def paddle_pos(self) -> np.ndarray:
        """The fingertip position (x, y, z) (3,): what ``proprio`` holds."""
        return self.data.site_xpos[self.arm.site].copy()

    def set_state(self, state: SimState) -> None:
        super().set_state(state)
        self._hold(self._q_home)  # between strokes the arm always rests in its parking posture

    def _obs(self) -> dict[str, Any]:
        obs = super()._obs()
        obs["proprio"] = self.paddle_pos.astype(np.float32)
        return obs

    def _reset_physics(self, xy: np.ndarray) -> None:
        arm, m, d = self.arm, self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:3] = (xy[0], xy[1], self.half_size)
        d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        d.qpos[arm.qadr] = self._q_home
        self._hold(self._q_home)
        mujoco.mj_forward(m, d)

    def _hold(self, q: np.ndarray) -> None:
        self.data.ctrl[:] = 0.0  # fingers closed
        self.data.ctrl[self._act_slice] = q

    # -- a stroke -----------------------------------------------------------------------------
    def _joint_traj(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Joint targets (n,7), one per physics step, of a minimum-jerk move ``q0 -> q1`` whose
        fastest joint peaks at its ``joint_speed``."""
        c = self.franka.control
        t = float(np.max(1.875 * np.abs(q1 - q0) / self._joint_speed))
        n = max(1, math.ceil(max(float(c["min_move_time"]), t) / self.model.opt.timestep))
        return q0 + min_jerk(n)[1:, None] * (q1 - q0)

    def _line_traj(self, q0: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Joint targets (n,7) that put the fingertip on ``points`` (n,3): IK at every
        ``KNOT``-th point (warm-started from the last), joints interpolated in between."""
        arm, rot = self.arm, self._rot
        n = len(points)
        knots = np.unique(np.r_[np.arange(KNOT - 1, n, KNOT), n - 1])
        qk = np.empty((len(knots) + 1, 7))
        qk[0] = q = q0
        for i, k in enumerate(knots):
            for _ in range(4):
                q, err = arm.dls_step(q, points[k], rot)
                if err < 0.25 * arm.tolerance:
                    break
            qk[i + 1] = q
        x = np.r_[-1, knots]
        steps = np.arange(n)
        return np.column_stack([np.interp(steps, x, qk[:, j]) for j in range(7)])

    def _run(self, q_prev: np.ndarray, traj: np.ndarray, log: StrokeLog, trace: list | None,
             stop_on_touch: bool = False, ref: np.ndarray | None = None) -> int | None:
        """Drive the servos through ``traj`` (n,7), one physics step per row, with the velocity
        feed-forward.  Returns the row at which the arm touched the cube if ``stop_on_touch``."""
        m, d = self.model, self.data
        vel = np.diff(np.vstack([q_prev, traj]), axis=0) / m.opt.timestep
        ctrl = traj + self._lead * vel
        act, sens, every = self._act_slice, self._touch_adr, self.trace_every
        site = self.arm.site
        # the MjData arrays are views that live as long as the data: bind them once
        dctrl, qpos, sensordata, site_xpos, origin = d.ctrl, d.qpos, d.sensordata, d.site_xpos, self._origin
        step, steps = mujoco.mj_step, log.steps
        try:
            for i in range(len(traj)):
                dctrl[act] = ctrl[i]
                step(m, d)
                steps += 1
                if trace is not None and steps % every == 0:
                    trace.append(origin + qpos[:2])  # self.cube_xy
                if sensordata[sens] > 0:
                    log.touched = True
                    if stop_on_touch:
                        return i
                if ref is not None and i % KNOT == 0:
                    dev = site_xpos[site] - ref[i]
                    log.tracking_error = max(log.tracking_error, math.sqrt(float(dev @ dev)))
        finally:
            log.steps = steps
        return None

    def _solve(self, q0: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, float]:
        """IK of the fingertip pointing down at ``pos`` from ``q0``; if that ends in a local
        minimum, once more from the parking posture turned (joint 1) towards ``pos``."""
        arm = self.arm
        q, err = arm.solve(q0, pos, self._rot)
        if err > arm.tolerance:
            seed = self._q_home.copy()
            seed[0] = math.atan2(pos[1] - self._base[1], pos[0] - self._base[0])
            q2, err2 = arm.solve(seed, pos, self._rot)
            if err2 < err:
                q, err = q2, err2
        return q, err

    def _vertical(self, xy: np.ndarray, z0: float, z1: float) -> np.ndarray:
        dt, v = self.model.opt.timestep, float(self.franka.control["vertical_speed"])
        n = max(1, math.ceil(1.875 * abs(z1 - z0) / v / dt))
        z = z0 + min_jerk(n)[1:] * (z1 - z0)
        return np.column_stack([np.full(n, xy[0]), np.full(n, xy[1]), z])

    def _stroke(self, action: Any, keep_trace: bool) -> _Stroke:
        a = stroke_array(action)
        d = self.data
        p0, delta = a[:2], a[2:]
        end = p0 + delta
        t0 = float(d.time)
        trace: list | None = [self.cube_xy.copy()] if keep_trace else None
        log = StrokeLog()
        zd, zh = self._z_down, self._z_hover
        q_home = self._q_home
        # The three waypoints first: an unreachable stroke does not move the arm at all.
        qa, ea = self._solve(q_home, np.array([p0[0], p0[1], zh]))
        qb, eb = self._solve(qa, np.array([p0[0], p0[1], zd]))
        _qc, ec = self._solve(qb, np.array([end[0], end[1], zd]))
        if max(ea, eb, ec) > self.arm.tolerance:
            log.outcome = "unreachable"
            return self._finish(log, trace, t0)
        self._run(q_home, self._joint_traj(q_home, qa), log, trace)
        approach_touch, log.touched = log.touched, False
        down = self._line_traj(qa, self._vertical(p0, zh, zd))
        hit = self._run(qa, down, log, trace, stop_on_touch=True)
        if hit is not None:  # collision with the cube on the way down: lift and go back
            log.outcome = "collision"
            q = down[hit]
            here = float(d.site_xpos[self.arm.site][2])
            up = self._line_traj(q, self._vertical(p0, here, zh))
            self._run(q, up, log, trace)
            self._run(up[-1], self._joint_traj(up[-1], q_home), log, trace)
            return self._finish(log, trace, t0)
        frac = self._profile(float(np.hypot(*delta)))[1:]
        ref = np.column_stack([p0[0] + frac * delta[0], p0[1] + frac * delta[1], np.full(len(frac), zd)])
        push = self._line_traj(down[-1], ref)
        self._run(down[-1], push, log, trace, ref=ref)
        lift = self._line_traj(push[-1], self._vertical(end, zd, zh))
        self._run(push[-1], lift, log, trace)
        self._run(lift[-1], self._joint_traj(lift[-1], q_home), log, trace)
        log.touched |= approach_touch
        return self._finish(log, trace, t0)

    def _finish(self, log: StrokeLog, trace: list | None, t0: float) -> _Stroke:
        """Wait for the cube to come to rest, then park the arm exactly in its posture."""
        m, d = self.model, self.data
        cube_v = d.qvel[:2]
        chunk = 5
        for _ in range(0, self._settle_max, chunk):
            if abs(cube_v[0]) < self._settle_speed and abs(cube_v[1]) < self._settle_speed:
                break
            mujoco.mj_step(m, d, nstep=chunk)
            if trace is not None:
                trace.append(self.cube_xy.copy())
        d.qvel[:] = 0.0
        d.qpos[self.arm.qadr] = self._q_home
        self._hold(self._q_home)
        mujoco.mj_forward(m, d)
        if trace is not None:
            trace.append(self.cube_xy.copy())
        tr = np.asarray(trace) if trace is not None else self.cube_xy[None, :].copy()
        blocked = log.outcome != "ok"
        return _Stroke(trace=tr, blocked=blocked, touched=log.touched, sim_time=float(d.time) - t0,
                       extra={"outcome": log.outcome, "tracking_error": log.tracking_error})
