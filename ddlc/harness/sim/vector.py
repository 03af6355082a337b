"""Vectorised pusher envs for ``gymnasium.make_vec``: the registered ids' ``vector_entry_point``.

A stroke's ``info["trace"]`` is the cube centre at every physics sub-step, so its length
differs from one env to the next; gymnasium's synchronous vector env batches an array info
value into one array of the first env's shape and fails on the second.  :class:`PusherVectorEnv`
batches the ragged values into an object array instead (one ``(K_i, 2)`` trace per env); every
other info value is batched as gymnasium does.
"""

from __future__ import annotations

from typing import Any

from gymnasium.vector import SyncVectorEnv
from gymnasium.wrappers import TimeLimit

#: Info values whose shape depends on the stroke (batched as object arrays).
RAGGED = ("trace",)


class PusherVectorEnv(SyncVectorEnv):
    """``num_envs`` pusher envs of one embodiment, stepped in turn."""

    def __init__(self, num_envs: int, embodiment: str = "paddle", max_episode_steps: int | None = None,
                 **kwargs: Any) -> None:
        from ddlc.harness.sim import make_env

        def one() -> Any:
            env = make_env(embodiment, **kwargs)
            return TimeLimit(env, max_episode_steps) if max_episode_steps else env

        super().__init__([one for _ in range(num_envs)])

    def _add_info(self, vector_infos: dict[str, Any], env_info: dict[str, Any],
                  env_num: int) -> dict[str, Any]:
        import numpy as np

        for key in RAGGED:
            if key in env_info and key not in vector_infos:
                vector_infos[key] = np.full(self.num_envs, None, dtype=object)
        return super()._add_info(vector_infos, env_info, env_num)


def franka_vector_env(num_envs: int, **kwargs: Any) -> PusherVectorEnv:
    """The vector entry point of ``ddlc/FrankaPush-v0``."""
    return PusherVectorEnv(num_envs, embodiment="franka", **kwargs)
