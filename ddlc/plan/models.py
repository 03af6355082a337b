"""World models the planner rolls candidate strokes through.

A model answers one question, batched over candidate strokes: from this state, where does each
stroke ``[x_start, y_start, dx, dy]`` leave the cube?  :meth:`Model.predict` returns a
:class:`Prediction` (next cube centres, optional traces along the stroke, and the model states
the tree keeps extending from); :meth:`Model.read_atoms` is the probe: it reads the facts the
lawset takes from perception (``in_cell(k)``) off predicted positions, through ``World.cell_of``.

Two implementations:

* :class:`AnalyticPushModel` -- numpy, vectorised: a stroke whose path passes through the cube's
  footprint pushes it along the stroke by the remaining push length, a miss leaves it, and
  configurable Gaussian noise on every prediction stands in for a learned model's error (the
  grounding gap).
* :class:`PhysicsModel` -- the MuJoCo simulator itself (``ddlc.sim.simulate_strokes``): ground
  truth, used by the oracle agent.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

#: Object half side (m) when no world is given: the paper's 0.09 m cube.
DEFAULT_HALF_SIZE = 0.045


@dataclass(frozen=True)
class Prediction:
    """The model's answer for N strokes from one state.

    ``xy`` (N,2): predicted cube centres after each stroke.  ``trace`` (N,K,2) or ``None``: the
    centre along each stroke.  ``states``: the model state after each stroke (what the tree
    extends from); ``None`` when the state is the position itself (the analytic model).
    """

    xy: np.ndarray
    trace: np.ndarray | None = None
    states: Sequence[Any] | None = None

    def state(self, i: int) -> Any:
        """The model state after stroke ``i``."""
        return self.xy[i].copy() if self.states is None else self.states[i]


class Model(Protocol):
    """What the planner needs from a world model."""

    name: str

    def root(self, observation: Any) -> Any:
        """The model state to plan from, given the simulator's current observation/state."""
        ...

    def position(self, state: Any) -> np.ndarray:
        """The cube centre (2,) the model believes for ``state``."""
        ...

    def predict(self, state: Any, strokes: np.ndarray, traces: bool = False) -> Prediction:
        """Roll each stroke of ``strokes`` (N,4) from ``state``; batched."""
        ...

    def read_atoms(self, xy: np.ndarray) -> list[list[str]]:
        """Per row of ``xy`` (N,2), the perception facts a probe reads (``in_cell(k)``)."""
        ...


def _cells(world: Any, xy: np.ndarray) -> np.ndarray:
    return np.asarray(world.cell_of(np.asarray(xy, dtype=float).reshape(-1, 2)), dtype=int)


def read_cells_as_atoms(world: Any, xy: np.ndarray) -> list[list[str]]:
    """``in_cell(k)`` for each predicted position (no atom off the grid)."""
    return [[f"in_cell({k})"] if k >= 0 else [] for k in _cells(world, xy)]


def push_box(
    centre: np.ndarray,
    strokes: np.ndarray,
    half_size: float,
    pusher_radius: float = 0.0,
    clearance: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Where each stroke pushes an axis-aligned square of ``half_size`` centred at ``centre``.

    The pusher point travels ``start + s*u`` for ``s`` in ``[0, L]``; the first ``s*`` at which
    it meets the (radius-dilated) square is found by the slab method.  A hit moves the centre by
    ``(L - s*) * u``; a miss moves nothing.  A stroke whose start point lies within
    ``pusher_radius + clearance`` of the square is blocked and moves nothing, the simulator's
    rule (the paddle cannot come down onto the cube).  Returns ``(new_centres (N,2), push (N,))``.
    """
    strokes = np.asarray(strokes, dtype=float).reshape(-1, 4)
    c = np.broadcast_to(np.asarray(centre, dtype=float), (strokes.shape[0], 2))
    p0 = strokes[:, :2]
    d = strokes[:, 2:]
    length = np.linalg.norm(d, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(length[:, None] > 0, d / length[:, None], 0.0)
        h = half_size + pusher_radius
        lo = c - h - p0
        hi = c + h - p0
        inv = np.where(np.abs(u) > 1e-12, 1.0 / np.where(u == 0, 1.0, u), np.inf)
        t1 = lo * inv
        t2 = hi * inv
        # An axis the pusher does not move along: inside the slab (always) or outside (never).
        still = np.abs(u) <= 1e-12
        inside = (lo <= 0) & (hi >= 0)
        tmin = np.where(still, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
        tmax = np.where(still, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    t_enter = tmin.max(axis=1)
    t_exit = tmax.min(axis=1)
    q = np.abs(p0 - c) - half_size  # distance from the start point to the square (as the sim)
    dist = np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)
    blocked = dist <= pusher_radius + clearance
    hit = ~blocked & (t_enter <= t_exit) & (t_exit >= 0) & (t_enter <= length) & (length > 0)
    push = np.where(hit, length - np.maximum(t_enter, 0.0), 0.0)
    return c + push[:, None] * u, push


class AnalyticPushModel:
    """A fast, vectorised push model with configurable Gaussian noise (the grounding gap).

    ``noise`` is the standard deviation (m) of isotropic noise added to every predicted
    position; ``noise_per_metre`` adds noise proportional to the push length.  ``rng`` (or
    ``seed``) makes predictions reproducible.
    """

    name = "analytic"

    def __init__(
        self,
        world: Any = None,
        noise: float = 0.0,
        noise_per_metre: float = 0.0,
        pusher_radius: float = 0.0,
        clearance: float = 0.0,
        trace_points: int = 8,
        seed: int | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.world = world
        self.half_size = float(world.half_size) if world is not None else DEFAULT_HALF_SIZE
        self.noise = float(noise)
        self.noise_per_metre = float(noise_per_metre)
        self.pusher_radius = float(pusher_radius)
        self.clearance = float(clearance)
        self.trace_points = int(trace_points)
        self.rng = rng if rng is not None else np.random.default_rng(seed)

    def root(self, observation: Any) -> np.ndarray:
        """The state is the cube centre: from an array, or a dict with ``cube_xy``."""
        if isinstance(observation, dict):
            observation = observation["cube_xy"]
        return np.asarray(observation, dtype=float).reshape(2).copy()

    def position(self, state: np.ndarray) -> np.ndarray:
        return np.asarray(state, dtype=float).reshape(2)

    def predict(self, state: np.ndarray, strokes: np.ndarray, traces: bool = False) -> Prediction:
        c0 = self.position(state)
        xy, push = push_box(c0, strokes, self.half_size, self.pusher_radius, self.clearance)
        xy = self._noisy(xy, push)
        trace = None
        if traces:
            s = np.linspace(0.0, 1.0, self.trace_points)[None, :, None]
            trace = c0[None, None, :] + s * (xy - c0)[:, None, :]
        return Prediction(xy=xy, trace=trace)

    def predict_from(self, xy0: np.ndarray, strokes: np.ndarray) -> np.ndarray:
        """Batched over start states too: row i of ``strokes`` pushes a cube at ``xy0[i]``.

        The planner uses this to roll a whole round of extensions in one call.
        """
        xy, push = push_box(np.asarray(xy0, dtype=float).reshape(-1, 2), strokes,
                            self.half_size, self.pusher_radius, self.clearance)
        return self._noisy(xy, push)

    def _noisy(self, xy: np.ndarray, push: np.ndarray) -> np.ndarray:
        if self.noise > 0 or self.noise_per_metre > 0:
            sd = self.noise + self.noise_per_metre * push
            xy = xy + self.rng.normal(size=xy.shape) * sd[:, None]
        return xy

    def read_atoms(self, xy: np.ndarray) -> list[list[str]]:
        if self.world is None:
            raise ValueError("read_atoms needs a World (AnalyticPushModel(world=...))")
        return read_cells_as_atoms(self.world, xy)


class PhysicsModel:
    """Ground truth as a model: every prediction is a MuJoCo rollout from a cloned state.

    ``env`` is a :class:`ddlc.sim.PusherEnv` (ideally ``render=False``) used only for
    ``simulate_strokes``, which restores the env afterwards; states are its ``SimState``.
    """

    name = "physics"

    def __init__(self, env: Any) -> None:
        self.env = env
        self.world = env.world
        self.half_size = float(env.half_size)
        self.pusher_radius = float(env.pusher_radius)

    def root(self, observation: Any) -> Any:
        """The state to plan from: a ``SimState`` (``None``: the env's current state)."""
        return self.env.get_state() if observation is None else observation

    def position(self, state: Any) -> np.ndarray:
        return self.env.cube_xy_of(state)

    def predict(self, state: Any, strokes: np.ndarray, traces: bool = False) -> Prediction:
        r = self.env.simulate_strokes(state, strokes, traces=traces, states=True)
        trace = None
        if traces and r.traces is not None:
            k = max(len(t) for t in r.traces)
            trace = np.stack([np.concatenate([t, np.repeat(t[-1:], k - len(t), 0)]) for t in r.traces])
        return Prediction(xy=np.asarray(r.cube_xy, dtype=float), trace=trace, states=r.states)

    def read_atoms(self, xy: np.ndarray) -> list[list[str]]:
        return read_cells_as_atoms(self.world, xy)
