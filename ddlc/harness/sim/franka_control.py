"""The Panda's push controller: damped-least-squares IK on the fingertip, joint position servos.

A stroke ``[x_start, y_start, dx, dy]`` becomes five moves of the fingertip (closed fingers
pointing straight down, a fixed yaw): a joint-space move from the parking posture to above the
start point, a straight descent to push height, the push along ``(dx, dy)`` with the paddle's
speed profile, a straight lift, and a joint-space move back to the parking posture (out of the
camera's view of the grid).  Cartesian moves are tracked by one damped-least-squares step per
physics step (6-D: position and orientation, with a pull towards the parking posture in the
arm's null space); every joint target is kept ``limit_margin`` inside the joint's range.  The
targets drive the model's own position actuators (``kp`` 870/120, joint damping 100/10), with a
velocity feed-forward ``q_ref + (b / kp) q_ref'`` that cancels the damping's lag.

Before moving, the controller solves the three waypoints (above the start, the start, the end):
if the fingertip cannot reach one within ``ik_tolerance`` the stroke is ``unreachable`` and the arm
does not move.  If the hand touches the cube on the way down the stroke is a ``collision``: the arm
lifts and goes back without pushing.  Both are outcomes, not errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ddlc.harness.sim.franka import ARM_JOINTS, PREFIX, TIP_SITE, FrankaConfig
from ddlc.harness.sim.gl import import_mujoco

mujoco = import_mujoco()

try:  # the LAPACK gufunc np.linalg.solve calls: the same bits without its per-call checks
    from numpy.linalg import _umath_linalg

    def _solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return _umath_linalg.solve(a, b, signature="dd->d")  # type: ignore[no-any-return]
except (ImportError, AttributeError):  # pragma: no cover -- another numpy layout
    _solve = np.linalg.solve


def down_rotation(yaw: float) -> np.ndarray:
    """The fingertip frame pointing straight down (its z = world -z), turned ``yaw`` about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    x = np.array([c, s, 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return np.stack([x, np.cross(z, x), z], axis=1)


class ArmKinematics:
    """Forward kinematics, Jacobians and DLS inverse kinematics of the arm's fingertip site, on a
    scratch ``MjData`` (the simulation's own data is never touched)."""

    def __init__(self, model: Any, cfg: FrankaConfig) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, PREFIX + j) for j in ARM_JOINTS]
        self.qadr = np.array([model.jnt_qposadr[j] for j in jid])
        self.dadr = np.array([model.jnt_dofadr[j] for j in jid])
        margin = float(cfg.control["limit_margin"])
        self.lo = model.jnt_range[jid, 0] + margin
        self.hi = model.jnt_range[jid, 1] - margin
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, PREFIX + TIP_SITE)
        c = cfg.control
        self.damping = float(c["ik_damping"])
        self.iterations = int(c["ik_iterations"])
        self.tolerance = float(c["ik_tolerance"])
        self.null_gain = float(c["nullspace_gain"])
        self.q_rest: np.ndarray = np.zeros(7)  # the posture the null space pulls towards
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._jac = np.zeros((6, 7))
        self._rhs = np.zeros((6, 8))  # [e | J]: one solve gives (JJ^T + lam)^-1 of both
        self._lam = self.damping**2 * np.eye(6)

    def clip(self, q: np.ndarray) -> np.ndarray:
        return np.clip(q, self.lo, self.hi)

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fingertip position (3,) and rotation (3,3) at arm posture ``q``."""
        d = self.data
        d.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, d)
        return d.site_xpos[self.site].copy(), d.site_xmat[self.site].reshape(3, 3).copy()

    def _error(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The 6-D pose error and the 6x7 Jacobian at ``q`` (kinematics updated on the scratch data)."""
        m, d = self.model, self.data
        d.qpos[self.qadr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        s = rot @ d.site_xmat[self.site].reshape(3, 3).T  # the rotation still to go
        e = np.empty(6)
        e[:3] = pos - d.site_xpos[self.site]
        # 0.5 * sum_i cur_i x rot_i, the vee of the skew part of (rot cur^T)
        e[3] = 0.5 * (s[2, 1] - s[1, 2])
        e[4] = 0.5 * (s[0, 2] - s[2, 0])
        e[5] = 0.5 * (s[1, 0] - s[0, 1])
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.site)
        jac = self._jac
        jac[:3] = self._jacp[:, self.dadr]
        jac[3:] = self._jacr[:, self.dadr]
        return e, jac

    def dls_step(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, float]:
        """One damped-least-squares step towards the pose; returns the new posture (inside the
        limits) and the 6-D error norm (position m + 0.1 x orientation rad) before the step."""
        e, jac = self._error(q, pos, rot)
        jjt = jac @ jac.T + self._lam
        if self.null_gain:
            rhs = self._rhs
            rhs[:, 0] = e
            rhs[:, 1:] = jac
            sol = _solve(jjt, rhs)
            dq = jac.T @ sol[:, 0]
            z = self.null_gain * (self.q_rest - q)
            dq += z - jac.T @ (sol[:, 1:] @ z)
        else:
            dq = jac.T @ np.linalg.solve(jjt, e)
        err = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        err += 0.1 * math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
        return np.minimum(np.maximum(q + dq, self.lo), self.hi), err

    def solve(self, q0: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, float]:
        """Iterate :meth:`dls_step` from ``q0`` (at most ``ik_iterations``): the posture and its
        final error (position m + 0.1 x orientation rad)."""
        q = self.clip(np.asarray(q0, dtype=float))
        err = math.inf
        for _ in range(self.iterations):
            q_new, err = self.dls_step(q, pos, rot)
            if err < 0.25 * self.tolerance:
                break
            q = q_new
        return q, err


def min_jerk(n: int) -> np.ndarray:
    """Fractions 0..1 of a minimum-jerk move sampled at ``n + 1`` instants."""
    s = np.linspace(0.0, 1.0, n + 1)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


@dataclass
class StrokeLog:
    """What one executed stroke did (besides moving the cube)."""

    outcome: str = "ok"  # or "unreachable", "collision" (info["outcome"])
    touched: bool = False
    tracking_error: float = 0.0  # largest fingertip distance from its Cartesian reference (m)
    steps: int = 0
