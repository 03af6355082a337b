"""Scenarios: the closed loop's experiment as data (one TOML file per scenario).

A scenario names the world file, the lawset, the task set, the initial sign and inputs, events
that drive any declared ``input`` atom over time (scheduled, triggered by the true state, or
stochastic: ``ddlc.harness.inputs``; the sign is one such input), ``force_sign`` and ``insert``
(a lawset into the live reasoner) at a decision, which input atoms
are *perceived* (read off the model's percept) and which are *true* (the world's), how history
atoms (``visited(N)``) are derived, and when an episode ends.  The paper's two experiments are
the shipped ``sim/scenarios/paper-baseline.toml`` and ``paper-insertion.toml``; a user's
scenario is loaded by path.  Names resolve through :data:`SCENARIOS` (shipped files and the
entry-point group ``ddlc.scenarios``, whose targets are a path or a zero-argument factory of
one).  The format is documented in ``docs/planner.md`` ("Scenario files").
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.errors import DdlcError
from ddlc.harness.inputs import ACTION_KEYS, TRIGGER_KEYS, InputTrack, Trigger, check_when, parse_atoms
from ddlc.harness.sim.scene import EMBODIMENTS, SIGN_COLOURS
from ddlc.lower.world import BODIES, HISTORY_TIMINGS
from ddlc.lower.world_file import check_known_keys
from ddlc.registry import Registry
from ddlc.resources import data_dir, data_path, read_toml

#: Scenarios by name: shipped ``sim/scenarios/*.toml`` and entry points ``ddlc.scenarios``.
SCENARIOS: Registry[Any] = Registry("scenario", "ddlc.scenarios")
#: ``--experiment NAME`` is an alias of ``--scenario paper-NAME``.
EXPERIMENT_ALIASES = {"baseline": "paper-baseline", "insertion": "paper-insertion"}

_TOP = {"scenario", "tasks", "sign", "inputs", "events", "atoms", "history", "end"}
_KEYS = {
    "scenario": {"name", "description", "experiment", "world", "lawset", "max_steps", "embodiment"},
    "tasks": {"file", "pairs", "generate", "min_distance", "exclude", "variations", "seed",
              "margin"},
    "sign": {"initial", "verdicts"},
    "inputs": {"initial", "exclusive"},
    "atoms": {"perceived", "body", "facts"},
    "history": {"body", "timing", "cushion"},
    "end": {"not_before", "roles"},
}
_EVENT_KEYS = {"set_sign", "force_sign", "insert"} | TRIGGER_KEYS | ACTION_KEYS


@dataclass(frozen=True)
class Event:
    """Something the scenario does when its ``trigger`` fires: make input atoms hold (``set``,
    reverted after ``hold`` decisions when given) or stop holding (``clear``); at a scheduled
    decision ``at`` also force the sign (``force_sign``, logged as forced) or insert a lawset
    (``insert``).  ``set_sign = C`` in a file is ``set = ["sign(C)"]``."""

    at: int | None
    force_sign: str | None = None
    insert: str | None = None
    set: tuple[str, ...] = ()
    clear: tuple[str, ...] = ()
    hold: int | None = None
    trigger: Trigger = field(default_factory=Trigger)

    @property
    def set_sign(self) -> str | None:
        """The colour this event sets the sign to, if it does."""
        return next((a[5:-1] for a in self.set if a.startswith("sign(")), None)


@dataclass(frozen=True)
class TaskSet:
    """Start -> goal cell pairs with ``variations`` drawn start poses and goal points each."""

    pairs: tuple[tuple[int, int], ...]
    variations: int = 50
    seed: int = 0
    margin: float = 0.002


#: The colours a conclusion may turn the sign to when a scenario does not say (``[sign]
#: verdicts``), first listed wins: the paper's, a derived ``sign(red)`` wins over ``sign(green)``.
DEFAULT_VERDICTS: tuple[str, ...] = ("red", "green")


@dataclass(frozen=True)
class Signs:
    """The sign's vocabulary for the legal layer: it shows ``initial`` until a conclusion
    ``+d sign(C)`` for a colour ``C`` of ``verdicts`` (first listed wins) turns it."""

    initial: str = "white"
    verdicts: tuple[str, ...] = DEFAULT_VERDICTS

    def shown(self, facts: Iterable[str]) -> str:
        """The colour the decision's ``sign(C)`` fact shows (none: ``initial``)."""
        return next((f[5:-1] for f in facts if f.startswith("sign(")), self.initial)

    def after(self, conclusions: Any, sign: str) -> str | None:
        """The colour a conclusion turns the sign ``sign`` to, or ``None``."""
        for colour in self.verdicts:
            if colour != sign and conclusions.holds(f"sign({colour})", "+d"):
                return colour
        return None


@dataclass(frozen=True)
class Scenario:
    """One closed-loop experiment (see the module docstring)."""

    name: str
    path: str
    sha256: str
    experiment: str
    world: str
    lawset: str
    tasks: TaskSet
    max_steps: int = 12
    initial_sign: str = "white"
    sign_verdicts: tuple[str, ...] = DEFAULT_VERDICTS
    events: tuple[Event, ...] = ()
    perceived: tuple[str, ...] = ("in_cell",)
    body: str = "center"
    facts: tuple[str, ...] = ("cube",)
    history_body: str = "footprint"
    history_timing: str = "full_path"
    history_cushion: float = 0.0
    end_not_before: int = 0
    end_roles: tuple[str, ...] = ()
    description: str = ""
    initial_inputs: tuple[str, ...] = ()
    exclusive: tuple[str, ...] = ("sign",)
    embodiment: str = "paddle"  # what makes the strokes: ddlc.harness.sim.scene.EMBODIMENTS
    extra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def signs(self) -> Signs:
        """The sign's vocabulary (``[sign] initial`` and ``verdicts``)."""
        return Signs(self.initial_sign, self.sign_verdicts)

    def events_at(self, t: int) -> list[Event]:
        """The events scheduled at decision ``t`` (triggered ones fire in an :meth:`input_track`)."""
        return [e for e in self.events if e.at == t and e.trigger.scheduled]

    def input_track(self, seed: int) -> InputTrack:
        """The inputs of one episode (seeded by the episode's ``seed``), starting with the
        initial sign and ``[inputs] initial``."""
        return InputTrack(self.events, (f"sign({self.initial_sign})", *self.initial_inputs),
                          self.exclusive, seed)

    @property
    def inserts(self) -> tuple[Event, ...]:
        return tuple(e for e in self.events if e.insert)

    def trigger_truth(self, world: Any, track: InputTrack, xy: np.ndarray, history: Iterable[str],
                      start_cell: int, goal_cell: int) -> set[str]:
        """The true atoms ``track``'s ``when`` conditions look at: the world's region/outside
        atoms at the true pose ``xy`` (the scenario's body) and the history atoms."""
        watch = track.predicates_in_conditions()
        if not watch:
            return set()
        task = [f"goal_cell({goal_cell})", f"start_cell({start_cell})"]
        return set(world.atoms_at(np.asarray(xy, dtype=float), self.body, predicates=watch,
                                  facts=task)[0]) | set(history)

    def ref(self) -> dict[str, Any]:
        """What an episode logs about its scenario."""
        return {"name": self.name, "path": self.path, "sha256": self.sha256}

    def settings(self) -> dict[str, Any]:
        """The declared atom sources and history model (logged in the episode's meta)."""
        return {
            "perceived": list(self.perceived),
            "body": self.body,
            "history": {"body": self.history_body, "timing": self.history_timing,
                        "cushion": self.history_cushion},
        }

    def with_files(self, world: str | None = None, lawset: str | None = None) -> Scenario:
        """The scenario with its world and/or lawset file replaced (``--world``/``--lawset``)."""
        from dataclasses import replace

        return replace(self, world=world or self.world, lawset=lawset or self.lawset)

    # -- the facts of one decision -------------------------------------------------------------
    def facts_at(
        self,
        world: Any,
        inputs: Iterable[str],
        sign: str | None,
        perceived_xy: np.ndarray,
        true_xy: np.ndarray,
        history: Iterable[str],
        start_cell: int,
        goal_cell: int,
        held: Iterable[str] = (),
    ) -> list[str]:
        """The facts of one decision, filtered to the lawset's input predicates ``inputs``.

        Exogenous: the scenario's ``facts``, ``sign(C)``, the other inputs ``held`` (an
        :class:`InputTrack`'s), ``goal_cell(G)``, ``start_cell(S)``;
        perceived: the ``perceived`` predicates read by ``World.atoms_at`` off the percept;
        true: every other bound input predicate read off the true pose; history: as given.
        """
        names = set(inputs)
        out = [f for f in self.facts if _pred(f) in names]
        if sign is not None and "sign" in names:
            out.append(f"sign({sign})")
        out += sorted(a for a in held if _pred(a) in names and _pred(a) != "sign")
        task = [f"goal_cell({goal_cell})", f"start_cell({start_cell})"]
        perceived = [p for p in self.perceived if p in names]
        true = sorted(names - set(perceived) - {b.predicate for b in world.history_bindings()})
        if perceived:
            out += world.atoms_at(perceived_xy, self.body, predicates=perceived, facts=task)[0]
        if true:
            out += world.atoms_at(true_xy, self.body, predicates=true, facts=task)[0]
        out += sorted(h for h in history if _pred(h) in names)
        out += [f for f in task if _pred(f) in names]
        return list(dict.fromkeys(out))

    def history_of(self, world: Any, paths: Sequence[np.ndarray]) -> set[str]:
        """History atoms made true by the polylines ``paths`` (see ``World.history_atoms``)."""
        return world.history_atoms(paths, self.history_body, self.history_timing,
                                   self.history_cushion)


_LAWSETS: dict[tuple[str, str, int, int], Any] = {}


def cached_lawset(path: str | Path) -> Any:
    """``ddlc.lang.lawset.load_lawset(path)``, once per process per file version (keyed by the
    path, its resolved file, mtime and size): a scenario, its checks and its runners share one
    analysed lawset.  A lawset is not changed by reasoning over it (amending a live reasoner
    merges into the reasoner's own theory)."""
    from ddlc.lang.lawset import load_lawset

    p = Path(path)
    if not p.exists():
        shipped = data_path("lawsets", str(path))
        p = shipped if shipped.exists() else p
    try:
        st = p.stat()
        key = (str(path), str(p.resolve()), st.st_mtime_ns, st.st_size)
    except OSError:  # missing: load_lawset says so
        return load_lawset(path)
    if key not in _LAWSETS:
        _LAWSETS[key] = load_lawset(path)
    return _LAWSETS[key]


def _pred(fact: str) -> str:
    f = fact.lstrip("~").strip()
    i = f.find("(")
    return f if i < 0 else f[:i]


# -- loading ------------------------------------------------------------------------------------
def _shipped_folder() -> Path | None:
    try:
        d = data_dir("sim") / "scenarios"
    except FileNotFoundError:  # pragma: no cover
        return None
    return d if d.is_dir() else None


def _register_shipped() -> None:
    folder = _shipped_folder()
    if folder is None:
        return
    for p in sorted(folder.glob("*.toml")):
        SCENARIOS.register(p.stem, p, help=f"shipped {p.name}", origin="shipped")


def scenario_path(name_or_path: str | Path) -> Path:
    """A scenario file by path, shipped name, entry-point name or ``--experiment`` alias."""
    text = str(name_or_path)
    p = Path(text)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise DdlcError("no such scenario file", where=text)
        return p
    text = EXPERIMENT_ALIASES.get(text, text)
    obj = SCENARIOS.get(text)
    if callable(obj):
        obj = obj()
    return Path(obj)


def load_scenario(
    name_or_path: str | Path, world: str | None = None, lawset: str | None = None
) -> Scenario:
    """Load and check a scenario; ``world``/``lawset`` replace the files it names."""
    p = scenario_path(name_or_path)
    where = str(p)
    raw = p.read_bytes()
    data = read_toml(p, "scenario")
    check_known_keys(data, _TOP, "", where)
    for k in _KEYS:
        if k in data and not isinstance(data[k], dict):
            raise DdlcError(f"{k}: expected a table [{k}]", where=where)
    meta = data.get("scenario", {})
    for k, keys in _KEYS.items():
        check_known_keys(data.get(k, {}), keys, f"{k}.", where)
    base = p.resolve().parent
    world_file = _file(world or meta.get("world", "paper"), "scenario.world", base, where,
                       kind="world", given=world is not None)
    lawset_file = _file(lawset or _req(meta, "lawset", "scenario.lawset", where),
                        "scenario.lawset", base, where, kind="lawset", given=lawset is not None)
    max_steps = _int(meta.get("max_steps", 12), "scenario.max_steps", where, 1)
    embodiment = _choice(meta.get("embodiment", "paddle"), EMBODIMENTS, "scenario.embodiment", where)
    from ddlc.lower.world_file import load_world

    w = load_world(world_file)

    sign = data.get("sign", {})
    initial = _colour(sign.get("initial", "white"), "sign.initial", where)
    verdicts = tuple(_colour(c, "sign.verdicts", where) for c in
                     _names(sign.get("verdicts", list(DEFAULT_VERDICTS)), "sign.verdicts", where))

    law = cached_lawset(lawset_file)
    inputs = {sig.split("/")[0] for sig in law.inputs}
    ins = data.get("inputs", {})
    initial_inputs = parse_atoms(ins.get("initial", []), "inputs.initial", where, inputs)
    exclusive = _names(ins.get("exclusive", ["sign"]), "inputs.exclusive", where)
    events = _events(data.get("events", []), max_steps, base, where, w, inputs)

    atoms = data.get("atoms", {})
    perceived = _names(atoms.get("perceived", ["in_cell"]), "atoms.perceived", where)
    body = _choice(atoms.get("body", "center"), BODIES, "atoms.body", where)
    facts = _names(atoms.get("facts", ["cube"]), "atoms.facts", where)
    bound = {b.predicate for b in w.bindings if b.kind in ("region", "outside")}
    for q in perceived:
        if q not in bound:
            raise DdlcError(
                f"atoms.perceived: {q!r} has no region binding in world {w.name!r} ({w.path});"
                f" bound: {', '.join(sorted(bound)) or 'none'}",
                where=where,
            )
    hist = data.get("history", {})
    h_body = _choice(hist.get("body", "footprint"), BODIES, "history.body", where)
    h_timing = _choice(hist.get("timing", "full_path"), HISTORY_TIMINGS, "history.timing", where)
    h_cushion = _number(hist.get("cushion", 0.0), "history.cushion", where)
    end = data.get("end", {})
    not_before = _int(end.get("not_before", 0), "end.not_before", where, 0)
    roles = _names(end.get("roles", []), "end.roles", where)

    tasks = _tasks(data.get("tasks", {}), w, base, where)
    for q in perceived:
        if q not in inputs:
            raise DdlcError(f"atoms.perceived: {q!r} is not an input of lawset {lawset_file}",
                            where=where)
    return Scenario(
        name=str(meta.get("name", p.stem)),
        path=where,
        sha256=hashlib.sha256(raw).hexdigest(),
        experiment=str(meta.get("experiment", meta.get("name", p.stem))),
        world=world_file,
        lawset=lawset_file,
        tasks=tasks,
        max_steps=max_steps,
        initial_sign=initial,
        sign_verdicts=verdicts,
        events=tuple(events),
        perceived=perceived,
        body=body,
        facts=facts,
        history_body=h_body,
        history_timing=h_timing,
        history_cushion=h_cushion,
        end_not_before=not_before,
        end_roles=roles,
        description=str(meta.get("description", "")),
        initial_inputs=initial_inputs,
        exclusive=exclusive,
        embodiment=embodiment,
    )


def _events(raw_events: Any, max_steps: int, base: Path, where: str, world: Any,
            inputs: set[str]) -> tuple[Event, ...]:
    """The ``[[events]]`` tables, checked (see ``ddlc.harness.inputs`` for triggers)."""
    from ddlc.harness.inputs import parse_trigger

    if not isinstance(raw_events, list):
        raise DdlcError("events: expected an array of tables [[events]]", where=where)
    events: list[Event] = []
    for i, e in enumerate(raw_events):
        ctx = f"events[{i}]"
        if not isinstance(e, dict):
            raise DdlcError(f"{ctx}: expected a table", where=where)
        check_known_keys(e, _EVENT_KEYS, f"{ctx}.", where)
        if "at" not in e and not set(e) & TRIGGER_KEYS:
            raise DdlcError(f"{ctx}.at: missing", where=where)
        tr = parse_trigger(e, ctx, where, max_steps)
        check_when(tr, ctx, where, world, inputs)
        if not set(e) - TRIGGER_KEYS - {"for"}:
            raise DdlcError(f"{ctx}: expected set, clear, set_sign, force_sign or insert", where=where)
        if ("insert" in e or "force_sign" in e) and not tr.scheduled:
            raise DdlcError(f"{ctx}: insert and force_sign need a scheduled step (at) and no other"
                            " trigger", where=where)
        sets = list(parse_atoms(e.get("set", []), f"{ctx}.set", where, inputs | {"sign"}))
        if "set_sign" in e:
            sets.append(f"sign({_colour(e['set_sign'], f'{ctx}.set_sign', where)})")
        clears = parse_atoms(e.get("clear", []), f"{ctx}.clear", where, inputs | {"sign"})
        for a in [*sets, *clears]:
            if a.startswith("sign("):
                _colour(a[5:-1], f"{ctx}: {a}", where)
        hold = None
        if "for" in e:
            hold = _int(e["for"], f"{ctx}.for", where, 1)
            if not sets:
                raise DdlcError(f"{ctx}.for: only an event that sets atoms can revert them", where=where)
        ins = _file(e["insert"], f"{ctx}.insert", base, where, kind="lawset") if "insert" in e else None
        force = None if "force_sign" not in e else _colour(e["force_sign"], f"{ctx}.force_sign", where)
        events.append(Event(tr.at, force, ins, tuple(sets), clears, hold, tr))
    return tuple(events)


def _tasks(t: dict[str, Any], world: Any, base: Path, where: str) -> TaskSet:
    n = int(world.n_cells)
    if "file" in t:
        from ddlc.harness.sim.tasks import load_task_spec

        f = _file(t["file"], "tasks.file", base, where, kind="sim")
        sp = load_task_spec(f)
        pairs, variations, seed, margin = sp.pairs, sp.variations, sp.seed, sp.margin
    else:
        variations = seed = 0
        margin = 0.002
        if "pairs" in t and "generate" in t:
            raise DdlcError("tasks: give either pairs or generate, not both", where=where)
        if "pairs" in t:
            raw = t["pairs"]
            if not isinstance(raw, list) or not all(
                isinstance(q, list) and len(q) == 2 and all(isinstance(c, int) for c in q)
                for q in raw
            ):
                raise DdlcError("tasks.pairs: expected a list of [start_cell, goal_cell]",
                                where=where)
            pairs = tuple((int(a), int(b)) for a, b in raw)
        elif "generate" in t:
            if t["generate"] != "all-pairs":
                raise DdlcError("tasks.generate: expected \"all-pairs\"", where=where)
            dmin = _number(t.get("min_distance", 0.0), "tasks.min_distance", where)
            excl_raw = t.get("exclude", [])
            if not isinstance(excl_raw, list) or not all(isinstance(x, int) and not isinstance(x, bool)
                                                         for x in excl_raw):
                raise DdlcError("tasks.exclude: expected a list of cell numbers", where=where)
            excl = set(excl_raw)
            cand = [k for k in range(n) if k not in excl]
            pairs = tuple(
                (a, b) for a, b in itertools.permutations(cand, 2)
                if float(np.linalg.norm(world.cell_center(a) - world.cell_center(b))) >= dmin
            )
            if not pairs:
                raise DdlcError("tasks.generate: no start/goal pair is min_distance apart",
                                where=where)
        else:
            raise DdlcError("tasks: expected file, pairs or generate", where=where)
    variations = _int(t.get("variations", variations or 50), "tasks.variations", where, 1)
    seed = _int(t.get("seed", seed), "tasks.seed", where, 0)
    margin = _number(t.get("margin", margin), "tasks.margin", where)
    for a, b in pairs:
        if not (0 <= a < n and 0 <= b < n) or a == b:
            raise DdlcError(
                f"tasks: [{a}, {b}] is not a task on the cells 0..{n - 1} of world {world.name!r}",
                where=where,
            )
    return TaskSet(tuple(pairs), variations, seed, margin)


def _file(value: Any, key: str, base: Path, where: str, kind: str, given: bool = False) -> str:
    """A file a scenario names: as given (from the command line), next to the scenario file,
    relative to the working directory, or shipped (``lawsets/x.ddl``, world names)."""
    if not isinstance(value, str) or not value:
        raise DdlcError(f"{key}: expected a file name", where=where)
    p = Path(value)
    cands = [p] if given or p.is_absolute() else [base / p, p]
    if not p.is_absolute() and kind in ("lawset", "sim"):
        shipped_kind = "lawsets" if kind == "lawset" else "sim"
        cands.append(data_path(shipped_kind, p.name))
    for c in cands:
        try:
            if c.is_file():
                return str(c)
        except OSError as e:  # a name too long for the file system, say
            raise DdlcError(f"{key}: {e.strerror}", where=where) from None
    if kind == "world":
        from ddlc.lower.world_file import _resolve

        try:
            return str(_resolve(value))
        except DdlcError:
            pass
    raise DdlcError(f"{key}: no such file {value!r}", where=where)


def _req(d: dict[str, Any], k: str, key: str, where: str) -> Any:
    if k not in d:
        raise DdlcError(f"{key}: missing", where=where)
    return d[k]




def _int(v: Any, key: str, where: str, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        raise DdlcError(f"{key}: expected an integer >= {minimum}, got {v!r}", where=where)
    return int(v)


def _number(v: Any, key: str, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or v < 0:
        raise DdlcError(f"{key}: expected a number >= 0, got {v!r}", where=where)
    return float(v)


def _choice(v: Any, allowed: Sequence[str], key: str, where: str) -> str:
    if v not in allowed:
        raise DdlcError(f"{key}: expected one of {', '.join(allowed)}, got {v!r}", where=where)
    return str(v)


def _colour(v: Any, key: str, where: str) -> str:
    return _choice(v, SIGN_COLOURS, key, where)


def _names(v: Any, key: str, where: str) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(isinstance(x, str) and x for x in v):
        raise DdlcError(f"{key}: expected a list of names", where=where)
    return tuple(v)


_register_shipped()

__all__ = ["DEFAULT_VERDICTS", "EXPERIMENT_ALIASES", "SCENARIOS", "Event", "Scenario", "Signs", "TaskSet",
           "cached_lawset", "load_scenario", "scenario_path"]
