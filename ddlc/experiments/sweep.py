"""Sweeps: a grid of ``sim run`` units, run on a local process pool or on Ray, resumable.

A spec (TOML) holds one or more ``[[grid]]`` tables; each is the cross product of its
list-valued axes (agent, scenario or experiment, world, lawset, model, wm checkpoint, interp,
cushion, noise, lambda, seed, history body and timing) and its scalar settings (tasks, variations,
samples, strokes, max_steps, horizon, engine).  Every point of the product is a *unit*: one run configuration,
whose run identity (``RunConfig.run_spec()``, the ``RunSpec`` every episode logs and every
analysis groups by) names its log ``DIR/<agent>-<experiment>[-key].jsonl`` (``RunSpec.file_name``).
Units of different grids with the same spec share the log (their episodes are united, never
duplicated); two different specs with one log name are an error.

Execution: the episodes not yet in a unit's log, in variation-major order (v000 of every task,
then v001, ...), are cut into batches of ``batch`` episodes of one unit; one task per batch, the
units' batches interleaved round-robin, so that a sweep stopped at any point has balanced arms.
The driver alone writes the logs (workers need no shared disk), in batch order per log, so the
same spec gives the same file on every executor; an episode is a pure function of its
configuration and seeds, so ``local`` and ``ray`` give identical episodes (wall-time fields
aside).  A failed task (an exception, a dead worker) is retried ``retries`` times; a killed
sweep loses at most the batches in flight and resumes where it stopped.

The one place that knows the planner's API is the *adapter* section below
(:func:`unit_config`, :func:`episode_specs`, :func:`run_batch`).
"""

from __future__ import annotations

import itertools
import math
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ddlc.errors import DdlcError
from ddlc.files import append_line

EXECUTORS = ("local", "ray")
#: Axis keys of a grid (a list is an axis, a scalar a fixed value); spec name -> adapter name.
AXES = {
    "agent": "agent",
    "scenario": "scenario",
    "experiment": "experiment",
    "world": "world",
    "lawset": "lawset",
    "model": "model",
    "wm": "wm",
    "interp": "interp",
    "cushion": "cushion", "margin": "margin",
    "noise": "noise",
    "perception_noise": "perception_noise",
    "lambda": "lam",
    "seed": "seed",
    "history": "history",
    "embodiment": "embodiment",
    "noise_model": "noise_model",
}
#: The axes whose values are numbers (every other axis takes strings).
NUMERIC_AXES = {"cushion", "margin", "noise", "perception_noise", "lambda", "seed"}
#: Scalar settings of a grid.
#: Bounds of one spec, checked before anything is expanded (a typo must not take minutes).
MAX_UNITS = 10_000
MAX_VARIATIONS = 100_000
MAX_SWEEP_EPISODES = 1_000_000
SETTINGS = {"tasks", "variations", "samples", "strokes", "max_steps", "horizon", "engine", "name"}
SWEEP_KEYS = {"name", "description", "batch", "retries", "tasks", "variations"}
RESOURCE_KEYS = {"num_cpus", "num_gpus", "memory"}
#: Per finished task, under the sweep's folder: its log, episodes, their own seconds (CSV; every
#: sitting appends, so per-arm times survive resuming).  Not ``*.jsonl``: it is not an episode log.
TIMES_FILE = "sweep-times.csv"


# ==================================================================================================
# adapter: the only code that knows ddlc.harness.plan.experiment
# ==================================================================================================
def unit_config(params: dict[str, Any]) -> Any:
    """A unit's run configuration from its grid parameters (adapter names, see :data:`AXES`)."""
    from ddlc.harness.plan.experiment import RunConfig

    p = {k: v for k, v in params.items() if k not in ("tasks", "variations", "name")}
    return RunConfig(**p)


def unit_key(cfg: Any) -> tuple[str, str]:
    """(log file name, run key) of a configuration: its ``RunSpec``'s naming."""
    spec = cfg.run_spec()
    return spec.file_name(), spec.key()


def episode_specs(cfg: Any, tasks: str | None, variations: int | None) -> list[tuple[str, Any]]:
    """(episode id, episode spec) for every task x variation of a unit (``all`` tasks and no
    ``variations``: the scenario's task set)."""
    from ddlc.harness.plan.experiment import make_specs, parse_tasks
    from ddlc.lower.world_file import load_world

    sc = cfg.spec()
    specs = make_specs(parse_tasks(tasks, load_world(sc.world), sc), variations or sc.tasks.variations)
    # variation-major: v000 of every task, then v001, ...; a sweep stopped part-way has every
    # task equally represented (task-major, a stopped arm would hold only its first tasks)
    order = sorted(range(len(specs)), key=lambda i: (specs[i].variation, i))
    return [(specs[i].episode_id(cfg), specs[i]) for i in order]


def finished(path: Path) -> set[str]:
    """Ids of the episodes already logged in ``path``."""
    from ddlc.harness.plan.experiment import finished_ids

    return finished_ids(path)


_RUNNERS: dict[Any, Any] = {}


def run_batch(cfg: Any, specs: Sequence[Any]) -> list[tuple[str, dict[str, Any] | None, str | None, float]]:
    """Run a batch of one unit's episodes in this process: (id, episode JSON, error, seconds).

    The runner (lawsets, world, simulator) is built once per process and configuration.
    """
    from ddlc.harness.plan.experiment import Runner

    out: list[tuple[str, dict[str, Any] | None, str | None, float]] = []
    runner = _RUNNERS.get(cfg)
    if runner is None:
        runner = _RUNNERS[cfg] = Runner(cfg)
    for spec in specs:
        t0 = time.perf_counter()
        eid = spec.episode_id(cfg)
        try:
            ep = runner.run(spec).to_json()
            out.append((eid, ep, None, time.perf_counter() - t0))
        except DdlcError as e:
            out.append((eid, None, str(e), time.perf_counter() - t0))
    return out


# ==================================================================================================
# the spec
# ==================================================================================================
@dataclass
class Unit:
    """One run configuration and the episodes it should have."""

    cfg: Any
    file: str
    key: str
    episodes: dict[str, Any] = field(default_factory=dict)  # id -> episode spec, in order
    resources: dict[str, float] = field(default_factory=dict)
    grid: int = 0


@dataclass
class SweepSpec:
    """A parsed spec: its units (by log file), batch size, retries, and where it came from."""

    name: str
    path: Path
    units: dict[str, Unit]
    batch: int = 4
    retries: int = 2
    description: str = ""

    @property
    def n_episodes(self) -> int:
        return sum(len(u.episodes) for u in self.units.values())


def _err(path: Path, key: str, msg: str) -> DdlcError:
    return DdlcError(f"{key}: {msg}", where=str(path))


def _resolve_file(value: Any, base: Path, suffix: str = ".toml") -> Any:
    """An interpretation (``*.toml``) or checkpoint (``*.pt``) given as a relative path that
    exists next to the spec: resolved relative to the spec (otherwise left as given)."""
    if isinstance(value, str) and value.endswith(suffix) and not Path(value).is_absolute():
        cand = base / value
        if cand.exists():
            return str(cand.resolve())
    return value


def load_spec(path: str | os.PathLike[str], check: bool = True) -> SweepSpec:
    """Read and validate a sweep spec; every error names the file and the key."""
    from ddlc.resources import read_toml

    p = Path(path)
    data = read_toml(p, "sweep spec")
    extra = sorted(set(data) - {"sweep", "grid", "resources"})
    if extra:
        raise _err(p, extra[0], "unknown table; expected [sweep], [[grid]] and [resources]")
    sw = data.get("sweep", {})
    if not isinstance(sw, dict):
        raise _err(p, "sweep", "expected a table")
    for k in sorted(set(sw) - SWEEP_KEYS):
        raise _err(p, f"sweep.{k}", f"unknown key; expected one of: {', '.join(sorted(SWEEP_KEYS))}")
    batch, retries = sw.get("batch", 4), sw.get("retries", 2)
    for k, v, lo in (("batch", batch, 1), ("retries", retries, 0)):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise _err(p, f"sweep.{k}", f"expected an integer >= {lo}, got {v!r}")
    resources = _resources(p, data.get("resources", {}))
    grids = data.get("grid")
    if not isinstance(grids, list) or not grids:
        raise _err(p, "grid", "expected at least one [[grid]] table")
    units: dict[str, Unit] = {}
    total = 0
    for gi, g in enumerate(grids):
        for params in _expand(p, gi, g, sw):
            where = f"grid[{gi}]"
            try:
                cfg = unit_config(params)
                if check:
                    cfg.check()
            except DdlcError as e:
                raise _err(p, f"{where} ({_describe(params)})", e.message) from None
            except TypeError as e:
                raise _err(p, where, str(e)) from None
            file, key = unit_key(cfg)  # one safe file name (RunSpec.stem)
            try:
                eps = episode_specs(cfg, params.get("tasks"), params["variations"])
            except DdlcError as e:
                raise _err(p, f"{where}.tasks", e.message) from None
            total += len(eps)
            if total > MAX_SWEEP_EPISODES:
                raise _err(p, where, f"more than {MAX_SWEEP_EPISODES:,} episodes in all; the limit of "
                           "one sweep (split it into several specs)")
            u = units.get(file)
            if u is None:
                u = units[file] = Unit(cfg, file, key, grid=gi,
                                       resources=_unit_resources(resources, cfg))
            elif u.cfg != cfg:
                raise _err(p, where, f"two configurations share the log {file}: {u.cfg} and {cfg}")
            for eid, s in eps:
                u.episodes.setdefault(eid, s)
    return SweepSpec(str(sw.get("name", p.stem)), p, units, batch, retries,
                     str(sw.get("description", "")))


def _describe(params: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in params.items() if k in AXES.values())


def _expand(p: Path, gi: int, g: Any, sw: dict[str, Any]) -> Iterator[dict[str, Any]]:
    where = f"grid[{gi}]"
    if not isinstance(g, dict):
        raise _err(p, where, "expected a table")
    known = set(AXES) | SETTINGS
    for k in sorted(set(g) - known):
        raise _err(p, f"{where}.{k}", f"unknown key; expected one of: {', '.join(sorted(known))}")
    if "scenario" in g and "experiment" in g:
        raise _err(p, f"{where}.scenario", "give scenario or experiment, not both")
    if "agent" not in g:
        raise _err(p, f"{where}.agent", "missing: every grid names its agent(s)")
    axes: list[tuple[str, list[Any]]] = []
    for k in AXES:
        if k not in g:
            continue
        v = g[k]
        vals = v if isinstance(v, list) else [v]
        if not vals:
            raise _err(p, f"{where}.{k}", "empty axis: give at least one value")
        kind = (int, float) if k in NUMERIC_AXES else str
        if any(isinstance(x, bool) or not isinstance(x, kind) for x in vals):
            raise _err(p, f"{where}.{k}", f"expected {'a number' if k in NUMERIC_AXES else 'a string'} or a "
                       f"list of them, got {v!r}"[:200])
        if k in ("interp", "wm"):
            vals = [_resolve_file(x, p.parent, ".toml" if k == "interp" else ".pt") for x in vals]
        axes.append((AXES[k], vals))
    fixed: dict[str, Any] = {}
    for k in sorted(SETTINGS & set(g)):
        if isinstance(g[k], list) and k != "tasks":
            raise _err(p, f"{where}.{k}", "a setting, not an axis: give one value")
        fixed[k] = g[k]
    tasks = fixed.get("tasks", sw.get("tasks", "all"))
    if isinstance(tasks, list):
        if not tasks:
            raise _err(p, f"{where}.tasks", "empty axis: give at least one task")
        tasks = ",".join(str(t) for t in tasks)
    fixed["tasks"] = str(tasks)
    var = fixed.get("variations", sw.get("variations"))
    if var is not None and (isinstance(var, bool) or not isinstance(var, int)
                            or not 1 <= var <= MAX_VARIATIONS):
        raise _err(p, f"{where}.variations",
                   f"expected an integer >= 1 and <= {MAX_VARIATIONS:,}, got {var!r}")
    fixed["variations"] = var
    n_units = math.prod(len(vals) for _, vals in axes)
    if n_units > MAX_UNITS:  # refused before one configuration is built
        raise _err(p, where, f"{n_units:,} combinations of its axes; the limit is {MAX_UNITS:,} units")
    fixed.pop("name", None)
    names = [a for a, _ in axes]
    for combo in itertools.product(*(vals for _, vals in axes)):
        params = dict(zip(names, combo, strict=True))
        if params.get("cushion") == 0:
            params["cushion"] = None  # δ = 0 is the default: the same run key
        yield {**fixed, **params}


def _resources(p: Path, r: Any) -> dict[str, Any]:
    if not isinstance(r, dict):
        raise _err(p, "resources", "expected a table")
    out: dict[str, Any] = {"default": {"num_cpus": 1}}
    for k, v in r.items():
        if isinstance(v, dict):
            for kk in sorted(set(v) - RESOURCE_KEYS):
                raise _err(p, f"resources.{k}.{kk}", f"unknown key; expected {sorted(RESOURCE_KEYS)}")
            out[k] = dict(v)
        elif k in RESOURCE_KEYS:
            out["default"][k] = v
        else:
            raise _err(p, f"resources.{k}", f"unknown key; expected {sorted(RESOURCE_KEYS)} or a "
                       "table per model (resources.physics)")
    for name, table in out.items():
        for kk, v in table.items():
            if isinstance(v, bool) or not isinstance(v, int | float) or v < 0:
                raise _err(p, f"resources.{name}.{kk}", f"expected a number >= 0, got {v!r}")
    return out


def _unit_resources(resources: dict[str, Any], cfg: Any) -> dict[str, float]:
    res = dict(resources["default"])
    res.update(resources.get(getattr(cfg, "model_used", cfg.model), {}))
    return res


# ==================================================================================================
# running
# ==================================================================================================
@dataclass
class Task:
    """One batch of one unit's episodes."""

    unit: Unit
    index: int  # position among the unit's batches (the write order)
    ids: list[str]
    attempts: int = 0

    @property
    def specs(self) -> list[Any]:
        return [self.unit.episodes[i] for i in self.ids]


@dataclass
class SweepResult:
    written: int = 0
    skipped: int = 0
    failed: list[tuple[str, str]] = field(default_factory=list)
    retried: int = 0
    files: list[Path] = field(default_factory=list)
    seconds: float = 0.0
    episode_seconds: list[float] = field(default_factory=list)  # each episode's own time
    task_seconds: list[float] = field(default_factory=list)  # submit -> result, per task
    unit_seconds: dict[str, float] = field(default_factory=dict)  # log -> sum of episode times


def plan_tasks(spec: SweepSpec, out: Path) -> tuple[list[Task], int]:
    """The batches still to run under ``out`` and the number of episodes already logged."""
    per_unit: list[list[Task]] = []
    skipped = 0
    for u in spec.units.values():
        done = finished(out / u.file)
        todo = [i for i in u.episodes if i not in done]
        skipped += len(u.episodes) - len(todo)
        per_unit.append([Task(u, j // spec.batch, todo[j:j + spec.batch])
                         for j in range(0, len(todo), spec.batch)])
    # round-robin over the units: every arm grows together, so a sweep stopped at any point
    # has comparable, balanced arms (each unit's own batches stay in order)
    tasks = [t for group in itertools.zip_longest(*per_unit) for t in group if t is not None]
    return tasks, skipped


class _OrderedWriter:
    """Writes each log's batches in batch order (later batches wait for earlier ones)."""

    def __init__(self, out: Path, fsync: bool) -> None:
        self.out, self.fsync = out, fsync
        self.next: dict[str, int] = {}
        self.pending: dict[str, dict[int, list[dict[str, Any]]]] = {}
        self.writers: dict[str, Any] = {}

    def put(self, task: Task, episodes: list[dict[str, Any]]) -> None:
        f = task.unit.file
        self.pending.setdefault(f, {})[task.index] = episodes
        self._drain(f)

    def skip(self, task: Task) -> None:
        """A batch that finally failed: later batches need not wait for it."""
        self.put(task, [])

    def _drain(self, f: str) -> None:
        from ddlc.episodes import EpisodeWriter

        pend = self.pending[f]
        nxt = self.next.get(f, 0)
        while nxt in pend:
            eps = pend.pop(nxt)
            if eps:
                if f not in self.writers:
                    self.writers[f] = EpisodeWriter(self.out / f, fsync=self.fsync)
                for ep in eps:
                    self.writers[f].write(ep)
            nxt += 1
        self.next[f] = nxt

    def close(self) -> None:
        for f in list(self.pending):  # out of order leftovers (only after a final failure)
            for i in sorted(self.pending[f]):
                self.next[f] = i
                self._drain(f)
        for w in self.writers.values():
            w.close()


def _task_fn(cfg: Any, specs: list[Any]) -> tuple[list[Any], float]:
    t0 = time.perf_counter()
    res = run_batch(cfg, specs)
    return res, time.perf_counter() - t0


def _init_worker(driver: int | None = None) -> None:
    """A pool worker's set-up: one thread, EGL; it ends with the driver ``driver`` even when
    the driver is SIGKILLed (the collector's lifecycle: :func:`die_with_parent`)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MUJOCO_GL", "egl")
    if driver is not None:
        from ddlc.harness.sim.collect import die_with_parent

        die_with_parent(driver)


class LocalExecutor:
    """A pool of ``jobs`` spawned processes (a worker that dies is replaced; its task retried)."""

    name = "local"

    def __init__(self, jobs: int = 2) -> None:
        self.jobs = max(1, jobs)
        self.pool: Any = None

    def __enter__(self) -> LocalExecutor:
        self._new_pool()
        return self

    def _new_pool(self) -> None:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(self.jobs, mp_context=mp.get_context("spawn"),
                                        initializer=_init_worker, initargs=(os.getpid(),))

    def submit(self, task: Task) -> Any:
        from concurrent.futures.process import BrokenProcessPool

        try:
            return self.pool.submit(_task_fn, task.unit.cfg, task.specs)
        except BrokenProcessPool:
            self._new_pool()
            return self.pool.submit(_task_fn, task.unit.cfg, task.specs)

    def wait(self, futures: list[Any]) -> list[tuple[Any, Any, BaseException | None]]:
        from concurrent.futures import FIRST_COMPLETED
        from concurrent.futures import wait as fwait

        done, _ = fwait(futures, return_when=FIRST_COMPLETED)
        out = []
        for f in done:
            e = f.exception()
            out.append((f, None if e else f.result(), e))
        return out

    def __exit__(self, exc_type: Any, *exc: Any) -> None:
        if self.pool is None:
            return
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
            # Ctrl-C (or SIGTERM, see ddlc.cli.main): stop now, not after the batches in flight
            procs = list((getattr(self.pool, "_processes", None) or {}).values())
            self.pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()
            for proc in procs:
                proc.join(5)
        else:
            self.pool.shutdown(wait=True, cancel_futures=True)
        self.pool = None


def ray_available() -> str | None:
    """None if Ray can be imported, else why not."""
    try:
        import ray  # noqa: F401
    except ImportError as e:
        return f"ray is not installed ({e}); pip install 'ddlc[cluster]'"
    return None


class RayExecutor:
    """Ray tasks: ``address`` joins a running cluster (``ray start --head``), else a local Ray
    is started with ``num_cpus`` CPUs.  Resources are declared per task from the spec."""

    name = "ray"

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        why = ray_available()
        if why:
            raise DdlcError(f"--executor ray: {why}")
        self.address, self.num_cpus = address, num_cpus
        self.started = False
        self.remote: Any = None

    def __enter__(self) -> RayExecutor:
        import ray

        if not ray.is_initialized():
            kw: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                  "logging_level": "ERROR"}
            env = {"env_vars": {"OMP_NUM_THREADS": "1",
                                "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}}
            try:
                if self.address:
                    ray.init(address=self.address, runtime_env=env, **kw)
                else:
                    ray.init(num_cpus=self.num_cpus, runtime_env=env, **kw)
            except Exception as e:  # noqa: BLE001 -- a connection failure is a user error
                raise DdlcError(f"--executor ray: cannot start or join Ray ({e})") from None
            self.started = True
        self.remote = ray.remote(_task_fn)
        self.ray = ray
        return self

    def submit(self, task: Task) -> Any:
        r = task.unit.resources
        opts: dict[str, Any] = {"num_cpus": r.get("num_cpus", 1), "max_retries": 0}
        if r.get("num_gpus"):
            opts["num_gpus"] = r["num_gpus"]
        if r.get("memory"):
            opts["memory"] = r["memory"]
        return self.remote.options(**opts).remote(task.unit.cfg, task.specs)

    def wait(self, futures: list[Any]) -> list[tuple[Any, Any, BaseException | None]]:
        ready, _ = self.ray.wait(futures, num_returns=1)
        out = []
        for f in ready:
            try:
                out.append((f, self.ray.get(f), None))
            except Exception as e:  # noqa: BLE001 -- a task error or a dead worker: retried
                out.append((f, None, e))
        return out

    def __exit__(self, *exc: Any) -> None:
        if self.started:
            self.ray.shutdown()


def make_executor(name: str, jobs: int = 2, address: str | None = None) -> Any:
    if name == "local":
        if address:
            raise DdlcError("--address needs --executor ray")
        return LocalExecutor(jobs)
    if name == "ray":
        return RayExecutor(address, num_cpus=None if address else jobs)
    raise DdlcError(f"--executor: expected one of {', '.join(EXECUTORS)}, got {name!r}")


def run_sweep(
    spec: SweepSpec,
    out: str | os.PathLike[str],
    executor: Any,
    on_progress: Callable[[int, int], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_failed: Callable[[str, str], None] | None = None,
    fsync: bool = True,
) -> SweepResult:
    """Run every episode of ``spec`` not yet logged under ``out``.

    ``on_start(todo, skipped)`` once; ``on_progress(n_done, n_failed)`` per finished task;
    ``on_failed(episode id, error)`` per episode that failed for good.
    """
    t0 = time.perf_counter()
    outp = Path(out)
    outp.mkdir(parents=True, exist_ok=True)
    tasks, skipped = plan_tasks(spec, outp)
    res = SweepResult(skipped=skipped, files=[outp / u.file for u in spec.units.values()])
    if on_start:
        on_start(sum(len(t.ids) for t in tasks), skipped)
    writer = _OrderedWriter(outp, fsync)
    times = os.open(outp / TIMES_FILE, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)  # whole lines
    if os.fstat(times).st_size == 0:
        append_line(times, "log,episodes,seconds,executor,finished_utc\n", TIMES_FILE)
    try:
        with executor as ex:
            inflight: dict[Any, tuple[Task, float]] = {}
            queue = list(tasks)
            limit = max(2 * getattr(ex, "jobs", 0), 64)
            while queue or inflight:
                while queue and len(inflight) < limit:
                    t = queue.pop(0)
                    t.attempts += 1
                    inflight[ex.submit(t)] = (t, time.perf_counter())
                for fut, value, exc in ex.wait(list(inflight)):
                    task, ts = inflight.pop(fut)
                    if exc is not None:
                        if task.attempts <= spec.retries:
                            res.retried += 1
                            queue.insert(0, task)
                            if isinstance(ex, LocalExecutor):
                                _heal(ex)
                            continue
                        for eid in task.ids:
                            res.failed.append((eid, f"{type(exc).__name__}: {exc}"))
                            if on_failed:
                                on_failed(eid, str(exc))
                        writer.skip(task)
                        if on_progress:
                            on_progress(0, len(task.ids))
                        continue
                    results, secs = value
                    res.task_seconds.append(time.perf_counter() - ts)
                    good = [ep for _, ep, err, _ in results if err is None and ep is not None]
                    bad = [(eid, err) for eid, ep, err, _ in results if err is not None]
                    res.episode_seconds += [s for _, _, err, s in results if err is None]
                    f = task.unit.file
                    own = sum(s for *_, s in results)
                    res.unit_seconds[f] = res.unit_seconds.get(f, 0.0) + own
                    append_line(times, f"{f},{len(good)},{own:.3f},{getattr(ex, 'name', '?')},"
                                f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}\n", TIMES_FILE)
                    if bad and task.attempts <= spec.retries:
                        # keep the good ones; rerun the failed episodes as part of this batch
                        res.retried += 1
                        task.ids = [eid for eid, _ in bad]
                        queue.insert(0, _Retry(task, good))
                        if on_progress:
                            on_progress(len(good), 0)
                        res.written += len(good)
                        continue
                    prior = task.good if isinstance(task, _Retry) else []
                    writer.put(task, prior + good)
                    res.written += len(good)
                    for eid, err in bad:
                        res.failed.append((eid, err or "unknown error"))
                        if on_failed:
                            on_failed(eid, err or "unknown error")
                    if on_progress:
                        on_progress(len(good), len(bad))
    finally:
        writer.close()
        os.close(times)
    res.seconds = time.perf_counter() - t0
    return res


class _Retry(Task):
    """A batch rerun for its failed episodes; ``good`` holds the episodes that already ran."""

    def __init__(self, task: Task, good: list[dict[str, Any]]) -> None:
        super().__init__(task.unit, task.index, task.ids, task.attempts)
        self.good = (task.good if isinstance(task, _Retry) else []) + good


def _heal(ex: LocalExecutor) -> None:
    """Replace a broken pool (a worker died) so the retried task can run."""
    from concurrent.futures.process import BrokenProcessPool

    try:
        ex.pool.submit(int, 0).result()
    except BrokenProcessPool:
        ex._new_pool()


# ==================================================================================================
# comparing logs
# ==================================================================================================
#: Wall-time fields: the only parts of an episode that differ between two runs of the same seeds.
TIME_KEYS = {"reasoning_ms", "planning_ms", "seconds", "timings"}


def canonical(ep: Any) -> Any:
    """An episode's JSON without its wall-time fields (for comparing runs)."""
    if isinstance(ep, dict):
        return {k: canonical(v) for k, v in ep.items() if k not in TIME_KEYS}
    if isinstance(ep, list):
        return [canonical(v) for v in ep]
    return ep


def arm_seconds(out: str | os.PathLike[str]) -> dict[str, tuple[int, float]]:
    """Per log under ``out``: (episodes, sum of their own seconds) over every sitting recorded in
    :data:`TIMES_FILE` (empty when none was)."""
    import csv

    path = Path(out) / TIMES_FILE
    acc: dict[str, tuple[int, float]] = {}
    if not path.exists():
        return acc
    with path.open(encoding="utf-8", newline="") as fh:
        for row in csv.DictReader(fh):
            try:
                n, sec = int(row["episodes"]), float(row["seconds"])
            except (KeyError, TypeError, ValueError):
                continue  # a torn last line of a killed sitting
            k, t = acc.get(row["log"], (0, 0.0))
            acc[row["log"]] = (k + n, t + sec)
    return acc
