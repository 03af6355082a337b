"""Headless OpenGL: choose the MuJoCo GL back end before ``mujoco`` is first imported.

On Linux the default is EGL (``MUJOCO_GL=egl``; Mesa EGL renders without a display).  A value
the user already set (``osmesa``, ``glfw``) is respected.  Import this module before ``mujoco``.
Mesa's software rasteriser renders on the calling thread (``LP_NUM_THREADS=0``, unless set):
the same pixels, and for the small frames the learned model reads (64 px) less CPU than with
its worker threads (``benchmarks/bench_plan.py --render``).
"""

from __future__ import annotations

import os
import sys
from typing import Any

from ddlc.errors import DdlcError

if sys.platform.startswith("linux"):
    os.environ.setdefault("MUJOCO_GL", "egl")
    if os.environ.get("MUJOCO_GL") == "egl":
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    os.environ.setdefault("LP_NUM_THREADS", "0")


def backend() -> str:
    """The GL back end MuJoCo will use (``MUJOCO_GL``), or ``default``."""
    return os.environ.get("MUJOCO_GL", "default")


def import_mujoco() -> Any:
    """``import mujoco``, turning a bad ``MUJOCO_GL`` or a missing install into a DdlcError."""
    try:
        import mujoco
    except ImportError as e:
        raise DdlcError(
            f"the simulator needs MuJoCo ({e}); install the sim extra: pip install 'ddlc[sim]'"
        ) from None
    except RuntimeError as e:  # raised for an unusable MUJOCO_GL value
        raise DdlcError(f"MuJoCo cannot start its GL back end: {e} (try MUJOCO_GL=egl)") from None
    return mujoco
