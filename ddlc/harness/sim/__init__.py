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


#: The episode cap the ids are registered with: the paper's 12 decisions (``gymnasium.make(...,
#: max_episode_steps=N)`` sets another; the env also truncates at its scenario's own cap).
MAX_EPISODE_STEPS = 12
_VECTOR = {"paddle": "ddlc.harness.sim.vector:PusherVectorEnv",
           "franka": "ddlc.harness.sim.vector:franka_vector_env"}


def _register() -> None:
    """Register :data:`ENV_ID` and :data:`FRANKA_ENV_ID` with gymnasium (lazily: MuJoCo loads
    only on ``make``).  gymnasium 1.x has no plugin entry points: without ``import ddlc``, name
    the module in the id, ``gymnasium.make("ddlc.harness.sim:ddlc/Pusher-v0")``."""
    try:
        import gymnasium
    except ImportError:  # the sim extra is not installed: nothing to register
        return
    for env_id, kind in ((ENV_ID, "paddle"), (FRANKA_ENV_ID, "franka")):
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=_ENTRY[kind], vector_entry_point=_VECTOR[kind],
                               max_episode_steps=MAX_EPISODE_STEPS)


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
