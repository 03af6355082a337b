"""What every world model is to the planner: the :class:`Model` base class (its capabilities
declared as class attributes with defaults), what it predicts (:class:`Prediction`), what it
perceives (:class:`Percept`), and what a factory may use (:class:`ModelContext`).

This module sits below both ``ddlc.harness.plan`` (which rolls candidates through a model) and
``ddlc.harness.wm`` (the learned model), so neither imports the other for these types.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

#: The frame side (px) the loop renders for a model that perceives frames and names none.
DEFAULT_FRAME_SIZE = 64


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


class Model(ABC):
    """The base of every world model the planner rolls candidates through.

    A subclass implements :meth:`root`, :meth:`position` and :meth:`predict`, and declares what
    it is by overriding the class attributes below (the loop reads them off the registered
    class before it builds a model, as a dialect base class declares a dialect's features):

    * ``needs_frames`` -- it perceives rendered frames: the loop runs a rendering simulator and
      puts the current frame in the observation (``observation["image"]``);
    * ``uses_noise`` -- the run's analytic error settings (prediction ``noise``, its
      ``noise_model``, ``perception_noise``) apply to it, so they are part of the run's name;
    * ``ground_truth`` -- its predictions are the simulator's own (the oracle's physics): the
      loop logs no prediction and the model perceives the true pose;
    * ``default_samples`` / ``default_strokes`` -- the RRT's samples per step and strokes per
      extension when the run does not set them (expensive models default to fewer).
    * :meth:`frame_size` -- the side (px) of the frames a ``needs_frames`` model perceives (the
      loop renders at it; a learned model reads it off its checkpoint).

    :meth:`perceive` (what the model believes of an observation) and :meth:`predict_blocks`
    (one batched call per RRT round) have defaults a model may override.
    """

    name: ClassVar[str] = "model"
    needs_frames: ClassVar[bool] = False
    uses_noise: ClassVar[bool] = False
    ground_truth: ClassVar[bool] = False
    default_samples: ClassVar[int] = 512
    default_strokes: ClassVar[int] = 64

    @classmethod
    def frame_size(cls, world: Any, options: Mapping[str, Any]) -> int:
        """The frame side (px) this model perceives, given the run's model ``options``."""
        return DEFAULT_FRAME_SIZE

    @classmethod
    def from_context(cls, ctx: ModelContext) -> Model:
        """The model for ``ctx`` (default: ``cls(ctx)``)."""
        return cls(ctx)  # type: ignore[call-arg]

    @abstractmethod
    def root(self, observation: Any) -> Any:
        """The model state to plan from, given the simulator's current observation/state."""

    @abstractmethod
    def position(self, state: Any) -> np.ndarray:
        """The cube centre (2,) the model believes for ``state``."""

    @abstractmethod
    def predict(self, state: Any, strokes: np.ndarray, traces: bool = False) -> Prediction:
        """Roll each stroke of ``strokes`` (N,4) from ``state``; batched."""

    def predict_blocks(self, states: Sequence[Any], strokes: np.ndarray) -> Prediction:
        """Block ``j`` of ``strokes`` (B,K,4) from ``states[j]``: xy (B*K,2) and the states after
        each stroke (``None``: the state is the centre).  Default: one :meth:`predict` per block."""
        xs: list[np.ndarray] = []
        out: list[Any] = []
        for s, block in zip(states, strokes, strict=True):
            pr = self.predict(s, block)
            xs.append(pr.xy)
            out.extend(pr.state(i) for i in range(len(pr.xy)))
        return Prediction(xy=np.concatenate(xs).reshape(-1, 2), states=out)

    def perceive(self, observation: Mapping[str, Any]) -> Percept:
        """What the model perceives of ``observation`` (keys: ``cube_xy`` the true centre,
        ``sign``, ``state``, ``predicted_xy`` the model's prediction for the stroke just executed
        or ``None`` at the first decision, ``image`` for a model that ``needs_frames``).

        Default: a ground-truth model perceives the true pose; any other model perceives what it
        predicted for the last stroke (the probe on the predicted latent), the true pose before
        its first stroke.  The sign is left to the world (``None``).
        """
        predicted = observation.get("predicted_xy")
        xy = observation["cube_xy"] if predicted is None or self.ground_truth else predicted
        return Percept(xy=np.asarray(xy, dtype=float).reshape(2).copy())


@dataclass(frozen=True)
class ModelContext:
    """What a model factory may use: the world, the executing simulator's pusher geometry, a
    seed, the analytic prediction ``noise`` (sd, m) and ``perception_noise`` (sd, m, of the
    error of a perceived pose; ``None``: the model perceives its own last prediction), a factory
    of fresh (non-rendering) simulators for models that roll out physics, and free-form
    ``options`` (e.g. a checkpoint path for a learned model)."""

    world: Any
    seed: int = 0
    noise: float = 0.015
    perception_noise: float | None = None
    pusher_radius: float = 0.0
    clearance: float = 0.0
    make_env: Callable[[], Any] | None = None
    options: Mapping[str, Any] = field(default_factory=dict)
