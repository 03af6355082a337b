"""Headless rendering helpers: the offscreen renderer, camera projection, sign read-back."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ddlc.errors import DdlcError
from ddlc.harness.sim import gl
from ddlc.harness.sim.scene import SIGN_COLOURS, SceneConfig


def make_renderer(model: Any, size: int) -> Any:
    """A ``mujoco.Renderer`` of ``size`` x ``size`` px, or a clear :class:`DdlcError`."""
    mujoco = gl.import_mujoco()
    try:
        return mujoco.Renderer(model, height=size, width=size)
    except Exception as e:  # mujoco raises several types when no GL context can be made
        why = str(e).rstrip(".")
        raise DdlcError(
            f"cannot create an OpenGL context for rendering (MUJOCO_GL={gl.backend()}): {why}. "
            "Install Mesa EGL (e.g. apt install libegl1 libgl1-mesa-dri), try MUJOCO_GL=osmesa, "
            "or use render=False for physics only."
        ) from None


def project(model: Any, data: Any, points: Any, size: int, camera: str = "main") -> np.ndarray:
    """Pixel coordinates ``(col, row)`` (N,2) of world points (N,3) in a square frame."""
    import mujoco

    cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cid < 0:
        raise DdlcError(f"no camera {camera!r} in the scene")
    pos = data.cam_xpos[cid]
    rot = data.cam_xmat[cid].reshape(3, 3)  # columns: camera x (right), y (up), z (backwards)
    rel = (np.asarray(points, dtype=float).reshape(-1, 3) - pos) @ rot
    depth = -rel[:, 2]
    f = (size / 2) / math.tan(math.radians(float(model.cam_fovy[cid])) / 2)
    col = size / 2 + f * rel[:, 0] / depth
    row = size / 2 - f * rel[:, 1] / depth
    return np.stack([col, row], axis=1)


def classify_sign(rgb: Any, config: SceneConfig) -> str:
    """The sign colour whose unlit RGB is nearest to ``rgb`` (0..255, any shape ending in 3)."""
    px = np.asarray(rgb, dtype=float).reshape(-1, 3).mean(axis=0) / 255.0
    refs = np.stack([config.sign_rgb(c) for c in SIGN_COLOURS])
    return SIGN_COLOURS[int(np.argmin(np.linalg.norm(refs - px, axis=1)))]
