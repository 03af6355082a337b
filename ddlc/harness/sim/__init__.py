"""The MuJoCo pusher world: scene, environment, tasks, state cloning, data collection.

``PusherEnv`` (``env.py``) steps one stroke ``[x_start, y_start, dx, dy]`` at a time; ``tasks.py``
holds the paper's eight diametric tasks; ``collect.py`` writes random-stroke datasets;
``scene.py`` builds the MJCF from the World.  Importing this package sets ``MUJOCO_GL=egl`` (on
Linux, when unset) before MuJoCo is loaded, and registers ``ddlc/Pusher-v0`` and
``ddlc/FrankaPush-v0`` (the Franka Panda embodiment, ``franka.py``, ``franka_env.py``) with gymnasium.
"""

from __future__ import annotations

from typing import Any

from ddlc.harness.sim import gl as _gl  # noqa: F401  (must run before mujoco is imported)

_LAZY = {
    "PusherEnv": "ddlc.harness.sim.env",
    "FrankaPushEnv": "ddlc.harness.sim.franka_env",
    "EMBODIMENTS": "ddlc.harness.sim.scene",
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
#: The same world with a Franka Panda making the strokes (``franka_env.FrankaPushEnv``).
FRANKA_ENV_ID = "ddlc/FrankaPush-v0"

_ENTRY = {"paddle": "ddlc.harness.sim.env:PusherEnv", "franka": "ddlc.harness.sim.franka_env:FrankaPushEnv"}


def _register() -> None:
    """Register :data:`ENV_ID` with gymnasium (lazily: MuJoCo loads only on ``make``)."""
    try:
        import gymnasium
    except ImportError:  # the sim extra is not installed: nothing to register
        return
    for env_id, entry in ((ENV_ID, _ENTRY["paddle"]), (FRANKA_ENV_ID, _ENTRY["franka"])):
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=entry, max_episode_steps=None)


def make_env(embodiment: str = "paddle", *args: Any, **kwargs: Any) -> Any:
    """The pusher env of ``embodiment`` (``paddle``: :class:`PusherEnv`, ``franka``:
    :class:`FrankaPushEnv`), made with ``PusherEnv``'s arguments."""
    import importlib

    from ddlc.harness.sim.scene import check_embodiment

    module, cls = _ENTRY[check_embodiment(embodiment)].split(":")
    return getattr(importlib.import_module(module), cls)(*args, **kwargs)


_register()


def __getattr__(name: str) -> Any:
    # Lazy, so that ``import ddlc.harness.sim.tasks`` does not load MuJoCo.
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(name)


__all__ = sorted([*_LAZY, "make_env", "ENV_ID", "FRANKA_ENV_ID"])
