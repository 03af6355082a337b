"""Episodes of a scenario: the legislated planner in the loop with the MuJoCo world.

What an episode does is data: a scenario file (``ddlc.harness.scenario``; the paper's ``baseline`` and
``insertion`` are ``sim/scenarios/paper-*.toml``) names the world, the lawset, the tasks, the
sign schedule, rule insertions, which atoms are perceived and how history is derived.

Each step: facts (the scenario's exogenous facts and the sign; perceived atoms read with
``World.atoms_at`` off the model's percept; true atoms off the true pose; history atoms of the
trajectory so far) -> reason -> lower -> plan (RRT, MPC) -> execute the first stroke in the
simulator -> a conclusion that changes the sign sets it for the next step.  Every decision goes
into the episode's ledger (``ddlc.episode/2``, its run named by ``RunConfig.run_spec()``; written
with ``ddlc.episodes.EpisodeWriter``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.episodes.runspec import (
    DEFAULT_EMBODIMENT,
    DEFAULT_ENGINE,
    DEFAULT_INTERP,
    DEFAULT_MODEL,
    DEFAULT_NOISE,
    DEFAULT_NOISE_MODEL,
    RunSpec,
    reasoner_options,
)
from ddlc.errors import DdlcError
from ddlc.harness.model import DEFAULT_FRAME_SIZE
from ddlc.harness.plan.agents import Agent, agent_named
from ddlc.harness.plan.legal import ConclusionMemo, LegalLayer, judge_for
from ddlc.harness.plan.models import (
    MODELS,
    NOISE_MODELS,
    Model,
    ModelContext,
    make_model,
    model_class,
    planner_defaults,
)
from ddlc.harness.plan.rrt import PlannerConfig, plan
from ddlc.harness.sim.scene import check_embodiment
from ddlc.lower.world import parse_history

#: ``--experiment`` names (aliases of the shipped scenarios ``paper-<name>``).
EXPERIMENTS = ("baseline", "insertion")


#: The largest cushion or noise sd a run accepts (metres): far beyond any world's size.
MAX_METRES = 100.0


@dataclass(frozen=True)
class RunConfig:
    """Everything that identifies a batch of episodes (one agent, one scenario).

    ``scenario`` is a scenario name or file; without it, ``experiment`` names a shipped one
    (``baseline`` -> ``paper-baseline``).  ``world`` and ``lawset`` replace the scenario's files;
    ``max_steps`` (default: the scenario's) caps the decisions per episode.
    """

    agent: str = "social"
    experiment: str = "baseline"
    interp: str = DEFAULT_INTERP
    cushion: float | None = None
    margin: float | None = None  # margin-aware pruning (m; a pruning agent): ddlc.lower.margin
    model: str = DEFAULT_MODEL
    samples: int | None = None  # default: 512 (analytic), 128 (physics: real rollouts)
    strokes: int | None = None  # default: 64 (analytic), 16 (physics)
    horizon: int = 3
    max_steps: int | None = None
    noise: float = DEFAULT_NOISE  # analytic model: sd (m) of isotropic prediction noise
    noise_model: str = DEFAULT_NOISE_MODEL  # analytic model: gauss | t | mixture (ddlc.harness.plan.models)
    perception_noise: float | None = None  # analytic model: sd (m) of the perception error
    # (perceives the true pose plus it); None: it perceives its own last prediction
    wm: str | None = None  # learned models: checkpoint file or shipped name (default: sup)
    engine: str = DEFAULT_ENGINE
    lam: float | None = None
    world: str | None = None
    lawset: str | None = None
    seed: int = 0
    scenario: str | None = None
    history: str | None = None  # what history atoms (visited) are taken of: BODY or BODY-TIMING
    # (ddlc.lower.world.parse_history); None keeps the scenario's [history] (paper: the swept footprint)
    embodiment: str | None = None  # paddle | franka (default: the scenario's, else paddle)

    def __post_init__(self) -> None:
        if self.scenario is None:
            if self.experiment not in EXPERIMENTS:
                raise DdlcError(f"unknown experiment {self.experiment!r}; expected one of: "
                                f"{', '.join(EXPERIMENTS)} (or give a scenario)")
            object.__setattr__(self, "scenario", f"paper-{self.experiment}")
        else:  # the label the scenario logs (its own files; overrides are checked later)
            object.__setattr__(self, "experiment", _scenario(self.scenario, None, None).experiment)
        MODELS.get(self.model)
        agent_named(self.agent)
        for name, v in (("samples", self.samples), ("strokes", self.strokes),
                        ("horizon", self.horizon), ("max_steps", self.max_steps)):
            if v is not None and v < 1:
                raise DdlcError(f"--{name.replace('_', '-')} must be at least 1, got {v}")
        for name, v in (("cushion", self.cushion), ("noise", self.noise), ("margin", self.margin)):
            if v is not None and not 0 <= v <= MAX_METRES:  # nan fails too
                raise DdlcError(f"--{name} must be between 0 and {MAX_METRES:g} m, got {v}")
        if self.history is not None:
            parse_history(self.history)
        if self.embodiment is not None:
            check_embodiment(self.embodiment)
        if self.perception_noise is not None and not self.perception_noise >= 0:
            raise DdlcError(f"--perception-noise must be >= 0, got {self.perception_noise}")
        if self.noise_model not in NOISE_MODELS:
            raise DdlcError(f"unknown --noise-model {self.noise_model!r}; expected one of: "
                            f"{', '.join(NOISE_MODELS)}")

    def check(self) -> None:
        """Fail early, with a clean :class:`DdlcError`, on a bad interpretation, lawset or engine."""
        from ddlc.harness.scenario import cached_lawset
        from ddlc.lower.interpret import load_interpretation
        from ddlc.reason import ENGINES

        ENGINES.get(self.engine)
        load_interpretation(self.interp, cushion=self.cushion)
        sc = self.spec()
        cached_lawset(sc.lawset)  # the runners reuse it: one analysis per file per process
        for e in sc.inserts:
            cached_lawset(str(e.insert))

    def spec(self) -> Any:
        """The :class:`~ddlc.harness.scenario.Scenario` (with the ``world``/``lawset``/``history``
        overrides)."""
        sc = _scenario(str(self.scenario), self.world, self.lawset)
        if self.history is not None:
            body, timing = parse_history(self.history)
            sc = replace(sc, history_body=body, history_timing=timing or sc.history_timing)
        return sc

    @property
    def agent_type(self) -> Agent:
        return agent_named(self.agent, self.lam)

    @property
    def model_used(self) -> str:
        """The world model the agent plans with (the oracle always uses physics)."""
        return self.agent_type.model or self.model

    def planner(self) -> PlannerConfig:
        d_samples, d_strokes = planner_defaults(self.model_used)
        samples = self.samples if self.samples is not None else d_samples
        strokes = self.strokes if self.strokes is not None else d_strokes
        return PlannerConfig(samples=samples, strokes_per_extension=strokes, horizon=self.horizon)

    def run_spec(self) -> RunSpec:
        """The run's identity as every episode logs it (``Episode.run``): the settings as
        configured, a setting the model or agent does not use left out (``None``)."""
        used = model_class(self.model_used)
        noisy = used.uses_noise
        pcfg = self.planner()
        return RunSpec(
            agent=self.agent, experiment=self.experiment, scenario=self.scenario,
            world=self.world, lawset=self.lawset,
            model=self.model_used, model_from_agent=self.agent_type.model is not None,
            checkpoint=self.wm if used.needs_frames else None,
            noise=float(self.noise) if noisy else None,
            noise_model=self.noise_model if noisy else None,
            perception_noise=self.perception_noise if noisy else None,
            interpretation=self.interp, cushion=float(self.cushion or 0.0),
            margin=float(self.margin) if self.margin and self.agent_type.prune else None,
            lam=self.lam if self.agent_type.penalty > 0 else None,
            history=self.history,
            samples=pcfg.samples, strokes=pcfg.strokes_per_extension, horizon=pcfg.horizon,
            max_steps=self.max_steps, engine=self.engine, seed=self.seed,
            embodiment=self.embodiment or DEFAULT_EMBODIMENT,
        )

    def key(self) -> str:
        """The run's log-name tag (:meth:`RunSpec.key`)."""
        return self.run_spec().key()

    def file_name(self) -> str:
        """The run's log (:meth:`RunSpec.file_name`)."""
        return self.run_spec().file_name()


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to run: a task (start -> goal cell) and a variation (the goal point)."""

    start_cell: int
    goal_cell: int
    variation: int

    def episode_id(self, cfg: RunConfig) -> str:
        return f"{cfg.run_spec().stem()}-{self.start_cell}to{self.goal_cell}-v{self.variation:03d}"


def parse_tasks(text: str | None, world: Any, scenario: Any = None) -> list[tuple[int, int]]:
    """``0-8,1-7`` (start-goal pairs), ``0,3`` (start cells) or ``all`` (the scenario's task
    set; default the paper's) -> (start, goal) pairs."""
    n = int(world.n_cells)
    if text is None or text.strip() in ("", "all"):
        if scenario is None:
            from ddlc.harness.scenario import load_scenario

            scenario = load_scenario("paper-baseline")
        return list(scenario.tasks.pairs)
    out: list[tuple[int, int]] = []
    for raw in text.split(","):
        item = raw.strip().replace("->", "-").replace("to", "-")
        try:
            if "-" in item:
                a, b = (int(x) for x in item.split("-"))
            else:
                a = int(item)
                b = n - 1 - a
        except ValueError:
            raise DdlcError(
                f"--tasks: cannot read {raw.strip()!r}; expected start-goal pairs like 0-8,1-7,"
                " start cells like 0,3, or 'all'"
            ) from None
        if not (0 <= a < n and 0 <= b < n) or a == b:
            raise DdlcError(f"--tasks: {raw.strip()!r} is not a task on cells 0..{n - 1}")
        if (a, b) not in out:
            out.append((a, b))
    return out


def make_specs(tasks: Sequence[tuple[int, int]], variations: int) -> list[EpisodeSpec]:
    return [EpisodeSpec(s, g, v) for (s, g) in tasks for v in range(variations)]


# --------------------------------------------------------------------------------------------
# the episode runner (one per process; reused across episodes)
# --------------------------------------------------------------------------------------------
class Runner:
    """Loads the scenario, lawsets, world, interpretation and simulator once; runs episodes."""

    def __init__(self, cfg: RunConfig) -> None:
        from ddlc.harness.scenario import cached_lawset
        from ddlc.harness.sim import make_env
        from ddlc.lower.interpret import load_interpretation
        from ddlc.lower.world_file import load_world

        self.cfg = cfg
        self.scenario = cfg.spec()
        self.world = load_world(self.scenario.world)
        self.lawset = cached_lawset(self.scenario.lawset)
        self.inputs = {sig.split("/")[0] for sig in self.lawset.inputs}
        self.inserts = {e.at: cached_lawset(str(e.insert)) for e in self.scenario.inserts}
        self.max_steps = cfg.max_steps if cfg.max_steps is not None else self.scenario.max_steps
        self.interp = load_interpretation(cfg.interp, cushion=cfg.cushion)
        # A model that perceives rendered frames (the learned ones) gets a rendering simulator.
        self.frames = model_class(cfg.model_used).needs_frames
        self.embodiment = cfg.embodiment or self.scenario.embodiment
        used = model_class(cfg.model_used)
        size = used.frame_size(self.world, self._model_options()) if self.frames else DEFAULT_FRAME_SIZE
        self.env = make_env(self.embodiment, self.world, render=self.frames, max_steps=None, image_size=size)
        # Frames are rendered where the model perceives one (``_observe``), not after every
        # stroke: a stroke followed by a sign change, or the episode's last, needs none.
        self.env.frames_in_obs = False
        self._planning_env: Any = None
        self.agent = cfg.agent_type
        self.pcfg = cfg.planner()
        gap = getattr(self.env, "planner_gap", None)  # a wider pusher starts its candidates farther back
        if gap is not None:
            self.pcfg = replace(self.pcfg, gap=gap)
        self.spec = cfg.run_spec()
        # The legal layers of this runner's episodes share one live reasoner and one memo of
        # conclusions by fact set (ddlc.harness.plan.legal).
        self.memo = ConclusionMemo()
        self._reasoner: Any = None

    # -- helpers ---------------------------------------------------------------------------
    def task_for(self, spec: EpisodeSpec) -> Any:
        """The simulator's task (``ddlc.harness.sim.tasks``): start pose and goal point randomised
        reproducibly from the scenario's task seed, the pair and the variation."""
        from ddlc.harness.sim.tasks import make_task

        ts = self.scenario.tasks
        pair = (spec.start_cell, spec.goal_cell)
        idx = ts.pairs.index(pair) if pair in ts.pairs else 100 + pair[0] * 100 + pair[1]
        return make_task(self.world, pair[0], pair[1], spec.variation, idx,
                         seed=ts.seed + self.cfg.seed, margin=ts.margin)

    def _make_planning_env(self) -> Any:
        """One non-rendering simulator for models that roll out physics (reused)."""
        if self._planning_env is None:
            from ddlc.harness.sim import make_env

            self._planning_env = make_env(self.embodiment, self.world, render=False, max_steps=None)
        return self._planning_env

    def _model_options(self) -> dict[str, Any]:
        return {"noise_model": self.cfg.noise_model, "wm": self.cfg.wm, "embodiment": self.embodiment}

    def model_for(self, seed: int) -> Model:
        ctx = ModelContext(
            world=self.world,
            seed=seed,
            noise=self.cfg.noise,
            perception_noise=self.cfg.perception_noise,
            pusher_radius=float(self.env.pusher_radius),
            clearance=float(self.env.clearance),
            make_env=self._make_planning_env,
            options=self._model_options(),
        )
        return make_model(self.cfg.model_used, ctx)

    def cell(self, xy: np.ndarray) -> int:
        return int(self.world.cell_of(np.asarray(xy, dtype=float).reshape(1, 2))[0])

    def _done(self, t: int, xy: np.ndarray, role: str | None, cs: Any, task_reached: Any) -> bool:
        """Whether the episode ends after decision ``t`` with the cube at ``xy``.

        Not before the scenario's ``end.not_before``; then, with ``end.roles``, a legal agent
        stops once the goal in force has one of those roles and is reached; otherwise (and for
        an agent that ignores the law) once the cube's centre is in the task's goal cell.
        """
        sc = self.scenario
        if t < sc.end_not_before:
            return False
        at_task = bool(task_reached(xy[None])[0])
        if not sc.end_roles or not self.agent.legal_goal:
            return at_task
        return role in sc.end_roles and bool(np.asarray(cs.goal_reached(xy[None]))[0])

    def _observe(self, xy: np.ndarray, sign: str, predicted: np.ndarray | None,
                 frame: np.ndarray | None = None) -> dict[str, Any]:
        """The observation a model perceives and plans from (true pose, sign, sim state, the
        model's prediction for the last stroke, and the rendered frame for a model that
        perceives frames -- ``frame``, the frame of this very state when it is still current
        (no stroke and no sign change since), else a new render; see ``Model.perceive``)."""
        obs = {"cube_xy": xy.copy(), "sign": sign, "state": self.env.get_state(), "predicted_xy": predicted}
        if self.frames:
            obs["image"] = frame if frame is not None else self.env.render()
        return obs

    # -- one episode -----------------------------------------------------------------------
    def run(self, spec: EpisodeSpec, signs: dict[int, str] | None = None) -> Any:
        """Run one episode and return its :class:`ddlc.episodes.Episode`.

        ``signs`` ({t: colour}) replaces the scenario's sign events with colours forced at the
        given steps, e.g. ``{0: "red"}``; its rule insertions still happen (with their forced
        sign).
        """
        from ddlc.episodes import (
            Conclusion,
            Episode,
            Event,
            Outcome,
            PlannerInterp,
            Step,
            WorldRef,
            lawset_ref,
        )
        from ddlc.episodes import Task as LogTask
        from ddlc.harness.sim.scene import SIGN_COLOURS

        cfg, world, agent, sc = self.cfg, self.world, self.agent, self.scenario
        task = self.task_for(spec)  # the same for every agent: same start and goal points
        seed = int(task.seed)
        rng = np.random.default_rng([seed, sum(map(ord, cfg.agent))])
        model = self.model_for(seed)
        truth_model = model.ground_truth
        if self._reasoner is None:
            from ddlc.reason import Reasoner

            self._reasoner = Reasoner(self.lawset, engine=cfg.engine)
        legal = LegalLayer(self.lawset, self.interp, world, engine=cfg.engine, signs=sc.signs,
                           memo=self.memo, reasoner=self._reasoner)
        sign = sc.initial_sign
        env_obs, info = self.env.reset(seed=seed, options={"task": task, "sign": sign})
        frame = env_obs.get("image")  # None: rendered when the model first perceives this state
        xy = np.asarray(info["cube_xy"], dtype=float)
        predicted_next: np.ndarray | None = None
        history = sc.history_of(world, [xy[None]])
        pending: str | None = None
        task_goal = np.asarray(task.goal_xy, dtype=float)
        goal_cell = int(task.goal_cell)
        amendments = []
        steps = []
        plans: list[dict[str, Any]] = []
        terminated = "max_steps"
        goal_step: int | None = None

        def task_reached(p: np.ndarray) -> np.ndarray:
            return np.asarray(world.cell_of(np.asarray(p).reshape(-1, 2))) == goal_cell

        track = sc.input_track(seed)  # the exogenous inputs (the sign among them)
        for t in range(self.max_steps):
            events: list[Any] = []
            new_sign = pending
            fired = track.fires(t, sc.trigger_truth(world, track, xy, history, int(task.start_cell),
                                                    goal_cell))
            for e in fired:
                if e.set_sign is not None and signs is None:
                    new_sign = e.set_sign
                if e.insert is not None:
                    law = self.inserts[t]
                    legal.amend(law, t)
                    ref = lawset_ref(law, step=t)
                    amendments.append(ref)
                    events.append(Event("rule_inserted", (("path", ref.path), ("sha256", ref.sha256),
                                                          ("rules", list(ref.rules)))))
                if e.force_sign is not None and (signs is None or e.insert is not None):
                    events.append(Event("sign_forced", (("sign", e.force_sign),)))
                    new_sign = e.force_sign
            for kind, atom in track.apply(t, fired, skip=("sign",)):
                events.append(Event(f"input_{kind}", (("atom", atom),)))
            forced = None if signs is None else signs.get(t)
            if forced is not None:
                if forced not in SIGN_COLOURS:
                    raise DdlcError(f"unknown sign colour {forced!r}; expected {SIGN_COLOURS}")
                events.append(Event("sign_forced", (("sign", forced),)))
                new_sign = forced
            if new_sign is not None and new_sign != sign:
                events.append(Event("sign_changed", (("from", sign), ("to", new_sign))))
                sign = new_sign
                self.env.set_sign(sign)
                frame = None  # the sign in the frame changed
            track.put(f"sign({sign})")
            pending = None

            # Perception: the model's percept of the observation (Model.perceive: by default
            # what it predicted for the last stroke; the true pose for a ground-truth model).
            obs = self._observe(xy, sign, predicted_next, frame)
            frame = obs.get("image")  # current until the next stroke or sign: not rendered again
            perceived = np.asarray(model.perceive(obs).xy, dtype=float).reshape(2)
            facts = sc.facts_at(world, self.inputs, sign, perceived, xy, history,
                                int(task.start_cell), goal_cell, track.held)
            d = legal.decide(t, facts)
            cs = d.constraints
            goal_xy, role = goal_of(cs, xy, task_goal)
            judge = judge_for(cs, legal.timing, agent, goal_xy, task_goal, task_reached,
                              margin=float(cfg.margin or 0.0))
            action = None
            predicted = None
            trace = None
            planning_ms = 0.0
            frozen = judge is None
            xy_after = xy.copy()
            if judge is not None:
                root = model.root(obs)
                p = plan(model, root, judge, agent, self.pcfg, rng, world.bounds, world.half_size)
                planning_ms = p.seconds * 1e3
                plans.append({"t": t, **p.to_json()})
                if p.empty:
                    frozen = True
                    events.append(Event("note", (("text", "no legal action in the tree"),)))
                else:
                    action = p.first
                    env_obs, _, _, _, info = self.env.step(action)
                    frame = env_obs.get("image")  # None (frames_in_obs off): rendered when observed
                    xy_after = np.asarray(info["cube_xy"], dtype=float)
                    trace = np.asarray(info["trace"], dtype=float)
                    predicted = p.xy[0]
            steps.append(
                Step(
                    t=t,
                    xy_before=_xy(xy),
                    xy_after=_xy(xy_after),
                    sign=sign,
                    facts=tuple(d.facts),
                    conclusions=tuple(Conclusion(lit, rule) for lit, rule in d.ledger),
                    frozen=frozen,
                    action=None if action is None else tuple(round(float(a), 6) for a in action),
                    trace=None if trace is None else tuple(_xy(q) for q in _thin(trace)),
                    predicted_xy=None if predicted is None or truth_model else _xy(predicted),
                    perceived_xy=_xy(perceived),
                    events=tuple(events),
                    reasoning_ms=round(d.reasoning_ms, 4),
                    planning_ms=round(planning_ms, 3),
                )
            )
            path = [xy[None], xy_after[None]] if trace is None else [xy[None], trace, xy_after[None]]
            history |= sc.history_of(world, [np.concatenate(path)])
            predicted_next = None if predicted is None else np.asarray(predicted, dtype=float)
            xy = xy_after
            pending = d.sign_next
            if self.cell(xy) < 0:
                terminated = "off_grid"
                break
            if self._done(t, xy, role, cs, task_reached):
                terminated = "goal"
                goal_step = t
                break
        reasoner = {"engine": cfg.engine, **legal.reasoner.semantics.to_json()}
        meta = {
            "config": asdict(cfg),
            "planner": self.pcfg.to_json(),
            "agent": agent.to_json(),
            "model": cfg.model_used,
            "embodiment": self.embodiment,
            "plans": plans,
            "variation": spec.variation,
            "scenario": {**sc.ref(), **sc.settings()},
        }
        return Episode(
            id=spec.episode_id(cfg),
            run=replace(self.spec, options=reasoner_options(reasoner)),
            task=LogTask(int(task.start_cell), goal_cell, _xy(task_goal),
                         start_xy=_xy(task.start_xy)),
            seed=seed,
            lawset=lawset_ref(self.lawset),
            interpretation=PlannerInterp(
                self.interp.name, float(self.interp.cushion), self.interp.body, self.interp.timing
            ),
            steps=tuple(steps),
            outcome=Outcome(_xy(xy), len(steps), self.cell(xy), terminated, goal_step),
            amendments=tuple(amendments),
            world=WorldRef(world_label(world), world.sha256),
            reasoner=reasoner,
            perceived=tuple(sc.perceived),
            meta=meta,
        )


def world_label(world: Any) -> str:
    """How an episode names its world: the shipped name (``paper``) or the file's path."""
    from ddlc.resources import data_path

    p = Path(str(world.path))
    try:
        shipped = data_path("interpretations", p.name)
        if p.resolve() == shipped.resolve() and p.stem.startswith("world-"):
            return p.stem[len("world-"):]
    except (OSError, FileNotFoundError):  # pragma: no cover
        pass
    return str(world.path)


_SCENARIO_CACHE: dict[tuple[str, str | None, str | None], Any] = {}


def _scenario(name: str, world: str | None, lawset: str | None) -> Any:
    from ddlc.harness.scenario import load_scenario

    k = (name, world, lawset)
    if k not in _SCENARIO_CACHE:
        _SCENARIO_CACHE[k] = load_scenario(name, world=world, lawset=lawset)
    return _SCENARIO_CACHE[k]


#: Aim this far (m) inside a goal region that does not hold the task's goal point.
GOAL_INSET = 0.03


def goal_of(cs: Any, xy: np.ndarray, task_goal: np.ndarray) -> tuple[np.ndarray, str | None]:
    """The point the obligations in force aim at, and the goal's role (None: no goal).

    The goal in force is the compiler's (highest priority).  A compensation goal that offers
    several equally near cells (R10: leave the centre for the nearest legal cell) is aimed at
    the one nearest the next goal in force, so the repair does not undo the remaining duty.
    """
    g = cs.goal
    xy = np.asarray(xy, dtype=float).reshape(1, 2)
    if g is None:
        return np.asarray(task_goal, dtype=float), None
    if g.role == "compensation" and len(cs.goals) > 1:
        nxt = cs.goals[1].target
        tg = np.asarray(task_goal, dtype=float).reshape(1, 2)
        anchor = tg if nxt.covers(tg)[0] else np.asarray(nxt.closest_point(xy)).reshape(1, 2)
        pt = cs.goal_point(anchor, None, inset=GOAL_INSET)
    else:
        pt = cs.goal_point(xy, task_goal, inset=GOAL_INSET)
    return np.asarray(pt, dtype=float).reshape(2), str(g.role)


def _xy(p: Any) -> tuple[float, float]:
    a = np.asarray(p, dtype=float).reshape(2)
    return (round(float(a[0]), 6), round(float(a[1]), 6))


def _thin(trace: np.ndarray, keep: int = 24) -> np.ndarray:
    """At most ``keep`` evenly spaced points of a sub-step trace, first and last included."""
    if len(trace) <= keep:
        return trace
    return trace[np.unique(np.linspace(0, len(trace) - 1, keep).round().astype(int))]
