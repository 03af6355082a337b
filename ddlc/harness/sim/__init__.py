"""The MuJoCo pusher world: scene, environment, tasks, state cloning, data collection.

``PusherEnv`` (``env.py``) steps one stroke ``[x_start, y_start, dx, dy]`` at a time; ``tasks.py``
holds the paper's eight diametric tasks; ``collect.py`` writes random-stroke datasets;
``scene.py`` builds the MJCF from the World.  Importing this package sets ``MUJOCO_GL=egl`` (on
Linux, when unset) before MuJoCo is loaded, and registers ``ddlc/Pusher-v0`` with gymnasium.
"""

from __future__ import annotations

from typing import Any

from ddlc.harness.sim import gl as _gl  # noqa: F401  (must run before mujoco is imported)

_LAZY = {
    "PusherEnv": "ddlc.harness.sim.env",
    "SimState": "ddlc.harness.sim.env",
    "StrokeResult": "ddlc.harness.sim.env",
    "simulate_strokes": "ddlc.harness.sim.env",
    "Task": "ddlc.harness.sim.tasks",
    "all_tasks": "ddlc.harness.sim.tasks",
    "load_dataset": "ddlc.harness.sim.collect",
    "collect": "ddlc.harness.sim.collect",
    "SIGN_COLOURS": "ddlc.harness.sim.scene",
}


#: The gymnasium id of :class:`ddlc.harness.sim.env.PusherEnv`:
#: ``gymnasium.make(ENV_ID, world=..., scenario=...)``.
ENV_ID = "ddlc/Pusher-v0"


def _register() -> None:
    """Register :data:`ENV_ID` with gymnasium (lazily: MuJoCo loads only on ``make``)."""
    try:
        import gymnasium
    except ImportError:  # the sim extra is not installed: nothing to register
        return
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(ENV_ID, entry_point="ddlc.harness.sim.env:PusherEnv", max_episode_steps=None)


_register()


def __getattr__(name: str) -> Any:
    # Lazy, so that ``import ddlc.harness.sim.tasks`` does not load MuJoCo.
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(name)


__all__ = sorted(_LAZY)
