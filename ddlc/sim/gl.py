"""Headless OpenGL: choose the MuJoCo GL back end before ``mujoco`` is first imported.

On Linux the default is EGL (``MUJOCO_GL=egl``; Mesa EGL renders without a display).  A value
the user already set (``osmesa``, ``glfw``) is respected.  Import this module before ``mujoco``.
"""

from __future__ import annotations

import os
import sys

if sys.platform.startswith("linux"):
    os.environ.setdefault("MUJOCO_GL", "egl")
    if os.environ.get("MUJOCO_GL") == "egl":
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


def backend() -> str:
    """The GL back end MuJoCo will use (``MUJOCO_GL``), or ``default``."""
    return os.environ.get("MUJOCO_GL", "default")
