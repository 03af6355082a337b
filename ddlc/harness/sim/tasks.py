"""The paper's tasks: start cell -> diametrically opposite goal cell, randomised per variation.

``all_tasks()`` gives 8 pairs x 50 variations = 400 :class:`Task` values (one agent's episodes),
defined by ``sim/tasks.toml`` and drawn reproducibly from ``(seed, pair index, variation)``.
Geometry comes from the World, so another grid yields its own start and goal boxes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.errors import DdlcError
from ddlc.resources import data_path, read_toml


@dataclass(frozen=True)
class Task:
    """One episode's task: push the cube from ``start_xy`` (in ``start_cell``) to ``goal_xy``."""

    id: str
    start_cell: int
    goal_cell: int
    start_xy: tuple[float, float]
    goal_xy: tuple[float, float]
    variation: int
    seed: int

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["start_xy"], d["goal_xy"] = list(self.start_xy), list(self.goal_xy)
        return d

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Task:
        return cls(
            id=str(d["id"]),
            start_cell=int(d["start_cell"]),
            goal_cell=int(d["goal_cell"]),
            start_xy=(float(d["start_xy"][0]), float(d["start_xy"][1])),
            goal_xy=(float(d["goal_xy"][0]), float(d["goal_xy"][1])),
            variation=int(d["variation"]),
            seed=int(d["seed"]),
        )


@dataclass(frozen=True)
class TaskSpec:
    """The contents of a task file (``sim/tasks.toml``)."""

    pairs: tuple[tuple[int, int], ...]
    variations: int
    seed: int
    margin: float


def load_task_spec(path: str | Path | None = None) -> TaskSpec:
    """Read a task file (default: the shipped ``sim/tasks.toml``)."""
    p = Path(path) if path is not None else data_path("sim", "tasks.toml")
    raw = read_toml(p, "task")
    t = raw.get("tasks")
    if not isinstance(t, dict):
        raise DdlcError("expected a [tasks] table", where=str(p))
    pairs = t.get("pairs")
    if not isinstance(pairs, list) or not all(
        isinstance(q, list) and len(q) == 2 and all(isinstance(c, int) for c in q) for q in pairs
    ):
        raise DdlcError("tasks.pairs: expected a list of [start_cell, goal_cell]", where=str(p))
    return TaskSpec(
        pairs=tuple((int(a), int(b)) for a, b in pairs),
        variations=int(t.get("variations", 50)),
        seed=int(t.get("seed", 0)),
        margin=float(t.get("margin", 0.0)),
    )


def _inner_box(world: Any, k: int, inset: float) -> tuple[np.ndarray, np.ndarray]:
    from ddlc.harness.sim.scene import rect_of

    x0, y0, x1, y1 = rect_of(world.cell_polygon(k))
    lo, hi = np.array([x0 + inset, y0 + inset]), np.array([x1 - inset, y1 - inset])
    if np.any(hi < lo):
        raise DdlcError(f"cell {k} is too small to hold the cube (inset {inset:.4f} m)")
    return lo, hi


def make_task(
    world: Any,
    start_cell: int,
    goal_cell: int,
    variation: int,
    pair_index: int,
    seed: int = 0,
    margin: float = 0.002,
) -> Task:
    """Draw one variation: start pose and goal point uniform inside their (inset) cells."""
    n = int(getattr(world, "n_cells", 0) or world.rows * world.cols)
    for c in (start_cell, goal_cell):
        if not 0 <= c < n:
            raise DdlcError(f"task cell {c} is not a cell of this world (0..{n - 1})")
    ss = np.random.SeedSequence([int(seed), int(pair_index), int(variation)])
    task_seed = int(ss.generate_state(1, dtype=np.uint32)[0])
    rng = np.random.default_rng(ss)
    inset = float(world.half_size) + float(margin)
    start = rng.uniform(*_inner_box(world, start_cell, inset))
    goal = rng.uniform(*_inner_box(world, goal_cell, inset))
    return Task(
        id=f"{start_cell}to{goal_cell}_v{variation:02d}",
        start_cell=int(start_cell),
        goal_cell=int(goal_cell),
        start_xy=(float(start[0]), float(start[1])),
        goal_xy=(float(goal[0]), float(goal[1])),
        variation=int(variation),
        seed=task_seed,
    )


def all_tasks(
    variations: int | None = None,
    world: Any = None,
    seed: int | None = None,
    spec: TaskSpec | str | Path | None = None,
) -> list[Task]:
    """Every task: each pair of the task file x ``variations`` (default 50 -> 400 tasks)."""
    from ddlc.harness.sim.scene import resolve_world

    world = resolve_world(world)
    sp = spec if isinstance(spec, TaskSpec) else load_task_spec(spec)
    nv = sp.variations if variations is None else int(variations)
    if nv < 1:
        raise DdlcError(f"variations must be >= 1, got {nv}")
    base = sp.seed if seed is None else int(seed)
    return [
        make_task(world, s, g, v, i, seed=base, margin=sp.margin)
        for i, (s, g) in enumerate(sp.pairs)
        for v in range(nv)
    ]


def task_by_id(task_id: str, world: Any = None, seed: int | None = None) -> Task:
    """The task with ``task_id`` (e.g. ``0to8_v07``) from :func:`all_tasks`."""
    try:
        pair, v = task_id.split("_v")
        s, g = (int(x) for x in pair.split("to"))
        variation = int(v)
    except ValueError:
        raise DdlcError(f"bad task id {task_id!r}; expected e.g. '0to8_v07'") from None
    sp = load_task_spec()
    if (s, g) not in sp.pairs:
        raise DdlcError(f"no task pair {s}->{g}; pairs are {list(sp.pairs)}")
    from ddlc.harness.sim.scene import resolve_world

    return make_task(
        resolve_world(world),
        s,
        g,
        variation,
        sp.pairs.index((s, g)),
        seed=sp.seed if seed is None else seed,
        margin=sp.margin,
    )
