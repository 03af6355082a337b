"""World models the planner rolls candidate strokes through.

A model answers one question, batched over candidate strokes: from this state, where does each
stroke ``[x_start, y_start, dx, dy]`` leave the cube?  :meth:`Model.predict` returns a
:class:`Prediction` (next cube centres, optional traces along the stroke, and the model states
the tree keeps extending from).  A model may also perceive: :meth:`Model.perceive` turns the
simulator's observation into a :class:`Percept` (where it believes the cube is, and the sign); the
loop reads the perceived atoms off that pose with ``World.atoms_at``.  The base's default
perceives what the model predicted for the last stroke (the probe on the predicted latent).

Every model derives from :class:`ddlc.harness.model.Model`, whose class attributes declare what
it needs (``needs_frames``, ``uses_noise``, ``ground_truth``, its planner defaults).  Models are
registered by name in :data:`MODELS` (entry-point group ``ddlc.models``); the loop builds one with
:func:`make_model` from a :class:`ModelContext`.  A third-party world model is one ``Model``
subclass (``from_context(ctx)``, by default ``cls(ctx)``), registered by an entry point.
Built-ins:

* :class:`AnalyticPushModel` -- numpy, vectorised: a stroke whose path passes through the cube's
  footprint pushes it along the stroke by the remaining push length, a miss leaves it, and
  configurable noise on every prediction stands in for a learned model's error (the grounding
  gap); with ``perception_noise`` it perceives the true pose plus its own, separately drawn
  perception error.
* :class:`PhysicsModel` -- the MuJoCo simulator itself (``ddlc.harness.sim.simulate_strokes``): ground
  truth, used by the oracle agent.
* ``wm`` and ``wm-state`` -- the learned models of ``ddlc.harness.wm.model`` (torch is imported
  when one is built).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from ddlc.errors import DdlcError
from ddlc.harness.model import Model, ModelContext, Percept, Prediction
from ddlc.harness.wm.model import LatentWorldModel, StateWorldModel
from ddlc.registry import Registry

#: Object half side (m) when no world is given: the paper's 0.09 m cube.
DEFAULT_HALF_SIZE = 0.045

#: World models by name; third-party models join through the entry-point group ``ddlc.models``.
MODELS: Registry[type[Model]] = Registry("model", "ddlc.models")


def model_class(name: str) -> type[Model]:
    """The :class:`Model` subclass registered as ``name`` (its declared capabilities are read
    off the class before a model is built)."""
    cls = MODELS.get(name)
    if not (isinstance(cls, type) and issubclass(cls, Model)):
        raise DdlcError(f"model {name!r} ({MODELS.entry(name).origin}) is not a subclass of "
                        "ddlc.harness.model.Model")
    return cls


def make_model(name: str, ctx: ModelContext) -> Model:
    """Build the model registered as ``name`` for ``ctx``."""
    return model_class(name).from_context(ctx)


def planner_defaults(name: str) -> tuple[int, int]:
    """A model's default RRT samples per step and strokes per extension (expensive models,
    such as real rollouts, default to fewer)."""
    cls = model_class(name)
    return int(cls.default_samples), int(cls.default_strokes)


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


#: Shapes of the analytic model's prediction noise (``--noise-model``).
NOISE_MODELS = ("gauss", "t", "mixture")
NOISE_T_DF = 2.0
NOISE_MIX_P = 0.1
NOISE_MIX_RATIO = 6.0
#: The perception error's random stream: ``default_rng((seed, PERCEPTION_STREAM))``, independent
#: of the prediction noise's ``default_rng(seed + 7)``.
PERCEPTION_STREAM = 2


class AnalyticPushModel(Model):
    """A fast, vectorised push model with configurable Gaussian noise (the grounding gap).

    ``noise`` is the standard deviation (m) of isotropic noise added to every predicted
    position; ``noise_per_metre`` adds noise proportional to the push length.  ``noise_model``
    shapes it (:data:`NOISE_MODELS`): ``gauss``; ``t``, a bivariate Student-t with
    ``NOISE_T_DF`` = 2 degrees of freedom and scale ``noise`` (heavy-tailed: radial p99/median
    about 9.8, as the paper's measured 0.190/0.019; Gaussian gives 2.6); ``mixture``, Gaussian
    with probability 0.9 and ``NOISE_MIX_RATIO`` = 6 times wider otherwise (p99/median about
    10, p90/median 2.3).  ``rng`` (or ``seed``) makes predictions reproducible.

    ``perception_noise`` (sd, m): the model perceives the true pose plus isotropic Gaussian
    error of that sd, drawn from its own stream (``perception_rng``, or ``seed`` with
    :data:`PERCEPTION_STREAM`), so a perceived cell can differ from the true one (R10's false
    positives) independently of the prediction noise.  ``None``: it perceives its own last
    prediction (the base's default).
    """

    name = "analytic"
    uses_noise: ClassVar[bool] = True  # the context's ``noise`` applies (file names show it)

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
        noise_model: str = "gauss",
        perception_noise: float | None = None,
        perception_rng: np.random.Generator | None = None,
    ) -> None:
        if noise_model not in NOISE_MODELS:
            raise DdlcError(f"unknown noise model {noise_model!r}; expected one of {', '.join(NOISE_MODELS)}")
        self.noise_model = noise_model
        self.world = world
        self.half_size = float(world.half_size) if world is not None else DEFAULT_HALF_SIZE
        self.noise = float(noise)
        self.noise_per_metre = float(noise_per_metre)
        self.pusher_radius = float(pusher_radius)
        self.clearance = float(clearance)
        self.trace_points = int(trace_points)
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        if perception_noise is not None and not perception_noise >= 0:
            raise DdlcError(f"perception noise must be >= 0 (m), got {perception_noise}")
        self.perception_noise = None if perception_noise is None else float(perception_noise)
        self.perception_rng = (perception_rng if perception_rng is not None else
                               np.random.default_rng((0 if seed is None else int(seed), PERCEPTION_STREAM)))

    @classmethod
    def from_context(cls, ctx: ModelContext) -> AnalyticPushModel:
        return cls(ctx.world, noise=ctx.noise, pusher_radius=ctx.pusher_radius,
                   clearance=ctx.clearance, seed=ctx.seed + 7,
                   noise_model=str(ctx.options.get("noise_model") or "gauss"),
                   perception_noise=ctx.perception_noise,
                   perception_rng=np.random.default_rng((int(ctx.seed), PERCEPTION_STREAM)))

    def perceive(self, observation: Mapping[str, Any]) -> Percept:
        """The true pose plus the perception error (``perception_noise`` set); else the base's
        default (the last prediction)."""
        if self.perception_noise is None:
            return super().perceive(observation)
        xy = np.asarray(observation["cube_xy"], dtype=float).reshape(2)
        return Percept(xy=xy + self.perception_rng.normal(0.0, self.perception_noise, 2))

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

    def predict_blocks(self, states: Sequence[Any], strokes: np.ndarray) -> Prediction:
        """A whole RRT round in one call: block ``j`` of ``strokes`` (B,K,4) from centre ``states[j]``."""
        b, k = strokes.shape[:2]
        xy0 = np.repeat(np.asarray(states, dtype=float).reshape(b, 2), k, axis=0)
        return Prediction(xy=self.predict_from(xy0, strokes.reshape(-1, 4)))

    def _noisy(self, xy: np.ndarray, push: np.ndarray) -> np.ndarray:
        if self.noise > 0 or self.noise_per_metre > 0:
            sd = self.noise + self.noise_per_metre * push
            z = self.rng.normal(size=xy.shape)
            if self.noise_model == "t":  # bivariate t: one chi-square scale for both axes
                z = z / np.sqrt(self.rng.chisquare(NOISE_T_DF, len(z)) / NOISE_T_DF)[:, None]
            elif self.noise_model == "mixture":
                z = z * np.where(self.rng.random(len(z)) < NOISE_MIX_P, NOISE_MIX_RATIO, 1.0)[:, None]
            xy = xy + z * sd[:, None]
        return xy


class PhysicsModel(Model):
    """Ground truth as a model: every prediction is a MuJoCo rollout from a cloned state.

    ``env`` is a :class:`ddlc.harness.sim.PusherEnv` (ideally ``render=False``) used only for
    ``simulate_strokes``, which restores the env afterwards; states are its ``SimState``.
    """

    name = "physics"
    default_samples: ClassVar[int] = 128
    default_strokes: ClassVar[int] = 16
    ground_truth: ClassVar[bool] = True

    def __init__(self, env: Any) -> None:
        self.env = env
        self.world = env.world
        self.half_size = float(env.half_size)
        self.pusher_radius = float(env.pusher_radius)

    @classmethod
    def from_context(cls, ctx: ModelContext) -> PhysicsModel:
        if ctx.make_env is None:
            from ddlc.harness.sim.env import PusherEnv

            return cls(PusherEnv(ctx.world, render=False, max_steps=None))
        return cls(ctx.make_env())

    def root(self, observation: Any) -> Any:
        """The state to plan from: a ``SimState``, or an observation dict carrying one under
        ``"state"`` (``None``: the env's current state)."""
        if isinstance(observation, dict):
            observation = observation.get("state")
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


MODELS.register("analytic", AnalyticPushModel, help="vectorised push geometry + Gaussian noise")
MODELS.register("physics", PhysicsModel, help="MuJoCo rollouts from cloned states (ground truth)")
MODELS.register("wm", LatentWorldModel,
                help="learned world model: latent transition + probes (ddlc.harness.wm)")
MODELS.register("wm-state", StateWorldModel, help="ablation: xy probe once, then a learned state MLP")
