"""What every world model is to the planner: the :class:`Model` interface, what it predicts
(:class:`Prediction`), what it perceives (:class:`Percept`), and what a factory may use
(:class:`ModelContext`).

This module sits below both ``ddlc.harness.plan`` (which rolls candidates through a model) and
``ddlc.harness.wm`` (the learned model), so neither imports the other for these types.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np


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


@dataclass(frozen=True)
class Percept:
    """What a model perceives from one observation: the cube centre (2,) and the sign colour
    (``None``: the model does not read the sign; the loop then takes the world's)."""

    xy: np.ndarray
    sign: str | None = None


class Model(Protocol):
    """What the planner needs from a world model.

    Optional: ``perceive(observation) -> Percept``; ``ground_truth = True`` for a model whose
    predictions are the simulator's own (the loop then perceives the true pose).
    """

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


@dataclass(frozen=True)
class ModelContext:
    """What a model factory may use: the world, the executing simulator's pusher geometry, a
    seed, the analytic noise, a factory of fresh (non-rendering) simulators for models that
    roll out physics, and free-form ``options`` (e.g. a checkpoint path for a learned model)."""

    world: Any
    seed: int = 0
    noise: float = 0.015
    pusher_radius: float = 0.0
    clearance: float = 0.0
    make_env: Callable[[], Any] | None = None
    options: Mapping[str, Any] = field(default_factory=dict)
