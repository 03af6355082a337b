"""Log replay: what a logged episode says once it is read against its lawset and world.

Shared by ``rescore`` and ``audit`` (neither imports the other) and by the experiment
summaries, so that each outcome has one definition:

- :class:`WorldBook` resolves the world an episode logged (name or path + sha256);
- :func:`ground_truth_facts` replaces the perceived atoms of a step with the true ones
  (``World.atoms_at`` of the true pose; which predicates were perceived is logged with the
  scenario);
- :class:`LawBook` resolves logged lawset identities and caches reasoners and verdicts;
- :func:`insertion_outcome` is the rule-insertion outcome (the paper's Q3).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.episodes import Episode, LawsetRef, Step, WorldRef
from ddlc.errors import DdlcError
from ddlc.files import confined, file_sha256, is_regular

#: Predicates perceived in logs that do not record their scenario (the paper's: ``in_cell``).
PERCEPTION_PREDICATES = ("in_cell",)


def perceived_of(ep: Episode, default: Sequence[str] = PERCEPTION_PREDICATES) -> tuple[str, ...]:
    """The predicates the episode's scenario declared perceived (``Episode.perceived``)."""
    return ep.perceived if ep.perceived is not None else tuple(default)


def allowed_roots(base_dir: Path | None) -> list[Path | None]:
    """The folders a file named by a log may be read from: the log's own and the shipped data."""
    from ddlc.resources import data_dir

    roots: list[Path | None] = [base_dir]
    for kind in ("lawsets", "interpretations", "sim"):
        try:
            roots.append(data_dir(kind))
        except FileNotFoundError:
            pass
    return roots


class WorldBook:
    """The world of each episode: the logged one (``Episode.world``, found by shipped name or
    path, here or next to the log, and checked against its sha256), the default paper world
    for logs that record none, or ``override`` for every episode (a warning when its hash
    differs from the logged one)."""

    def __init__(self, override: Any = None) -> None:
        from ddlc.lower.world import World
        from ddlc.lower.world_file import load_world

        self.override = None
        if override is not None:
            self.override = override if isinstance(override, World) else load_world(override)
        self._by_ref: dict[tuple[str, str], Any] = {}
        self._default: Any = None
        self._warned: set[tuple[str, str]] = set()

    def world(self, ep: Episode, where: str = "", base_dir: Path | None = None) -> Any:
        ref = ep.world
        if self.override is not None:
            if ref is not None and ref.sha256 and ref.sha256 != self.override.sha256:
                k = (ref.path, ref.sha256)
                if k not in self._warned:
                    self._warned.add(k)
                    warnings.warn(
                        f"{where}: episode world {ref.path!r} (sha256 {ref.sha256[:12]}…) differs"
                        f" from --world {self.override.path} ({self.override.sha256[:12]}…);"
                        " using --world", stacklevel=2)
            return self.override
        if ref is None:
            if self._default is None:
                from ddlc.lower.world_file import load_world

                self._default = load_world()
            return self._default
        k = (ref.path, ref.sha256)
        w = self._by_ref.get(k)
        if w is None:
            w = self._by_ref[k] = self._find(ref, where, base_dir)
        return w

    @staticmethod
    def _find(ref: WorldRef, where: str, base_dir: Path | None) -> Any:
        from ddlc.lower.world_file import load_world

        p = Path(ref.path)
        cands: list[str] = [ref.path]
        if not p.is_absolute() and base_dir is not None:
            cands.append(str(base_dir / p))
        # a path the log names is opened only inside the log's folder or the shipped data (a
        # bare name is a shipped world's); never /proc/kmsg, a FIFO, or ../../elsewhere
        cands = [c for c in cands if (Path(c).name == c and not Path(c).exists())
                 or confined(c, allowed_roots(base_dir))]
        seen: tuple[str, str] | None = None
        for c in cands:
            if ref.sha256 and is_regular(c):  # the hash first: a file that is not it is never parsed
                digest = file_sha256(c)
                if digest is not None and digest != ref.sha256:
                    seen = seen or (c, digest)
                    continue
            try:
                w = load_world(c)
            except DdlcError:
                continue
            if not ref.sha256 or w.sha256 == ref.sha256:
                return w
            seen = seen or (w.path, w.sha256)
        if seen is not None:
            raise DdlcError(
                f"world {ref.path!r} is not the one the episode was run with: sha256 logged"
                f" {ref.sha256[:12]}…, {seen[0]} has {seen[1][:12]}…; pass --world FILE"
                " to use it anyway",
                where=where,
            )
        raise DdlcError(
            f"unknown world {ref.path!r} (sha256 {ref.sha256[:12]}…): no such file here, next to"
            " the log, or shipped; pass --world FILE",
            where=where,
        )


# --------------------------------------------------------------------------------------------
# ground-truth facts
# --------------------------------------------------------------------------------------------
def _pred(fact: str) -> str:
    f = fact.lstrip("~").strip()
    i = f.find("(")
    return f if i < 0 else f[:i]


def ground_truth_facts(
    step: Step,
    world: Any,
    perception: Sequence[str] = PERCEPTION_PREDICATES,
    atoms: Sequence[str] | None = None,
) -> tuple[str, ...]:
    """The facts of ``step`` with the perceived atoms replaced by ground truth.

    Every logged fact whose predicate is in ``perception`` (either polarity) is dropped, and
    the atoms of those predicates that hold at the true rest pose ``xy_before`` are added
    (``World.atoms_at`` with the centre body; ``atoms`` when already computed).  All other
    facts (``cube``, ``sign(...)``, ``occupies``, ``visited``, ``goal_cell``, ...) are kept as
    logged: they are ground truth or exogenous already.  The result is sorted (a memo key).
    """
    keep = {f for f in step.facts if _pred(f) not in perception}
    if atoms is None:
        atoms = world.atoms_at(np.asarray(step.xy_before, dtype=float), "center",
                               predicates=perception)[0] if perception else []
    keep.update(atoms)
    return tuple(sorted(keep))


# --------------------------------------------------------------------------------------------
# lawsets and reasoning, cached
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Verdict:
    """What the reasoner concluded on one fact set, reduced to what scoring and audit need.

    ``in_force`` maps each ``+d`` modal conclusion key (``[O]~in_cell(4)``) and each ``+d``
    plain literal to the labels of the rules supporting it (applicable rules for it, plus the
    engine's recorded prover); ``prohibited`` maps each forbidden literal ``q`` (``+d [O]~q``)
    to its supporters.
    """

    in_force: dict[str, frozenset[str]]
    prohibited: dict[str, frozenset[str]]
    conclusions: Any = field(repr=False, compare=False)

    def forbidden(self, literal: str, rules: frozenset[str] | None = None) -> bool:
        sup = self.prohibited.get(literal)
        return sup is not None and (rules is None or bool(sup & rules))

    def holds(self, key: str, rule: str | None = None) -> bool:
        sup = self.in_force.get(key)
        return sup is not None and (rule is None or rule in sup)


def verdict_of(conclusions: Any) -> Verdict:
    """Reduce a :class:`~ddlc.reason.conclusions.Conclusions` to a :class:`Verdict`."""
    from ddlc.reason.conclusions import key
    from ddlc.reason.ledger import supporters

    in_force = supporters(conclusions)
    prohibited = {  # positive q with +d [O]~q; [O]q (q obliged) is a goal, not a prohibition
        str(q): in_force.get(key(q.complement(), "O"), frozenset())
        for q in conclusions.prohibitions()
        if not q.neg
    }
    return Verdict(in_force, prohibited, conclusions)


@dataclass(frozen=True, slots=True)
class _LawKey:
    base: tuple[str, str]
    amendments: tuple[tuple[str, str], ...]
    semantics: tuple[tuple[str, Any], ...] = ()


class LawBook:
    """Resolves logged lawset identities to lawsets and caches reasoners and verdicts.

    A lawset is found at its logged path (absolute, relative to the working directory, to the
    episode log's folder, or as a shipped file such as ``lawsets/paper.ddl``) and must have
    the logged sha256.  ``override`` replaces the base lawset of every episode (no hash check).
    """

    def __init__(
        self,
        override: str | os.PathLike[str] | None = None,
        engine: str | None = None,
        semantics: dict[str, Any] | None = None,
    ) -> None:
        self.override = None if override is None else self._load(Path(override), None)
        self.engine = engine
        self.semantics = semantics
        self._lawsets: dict[tuple[str, str], Any] = {}
        self._bad: dict[tuple[str, str], str] = {}
        self._reasoners: dict[_LawKey, Any] = {}
        self._keys: dict[tuple[Any, ...], _LawKey] = {}
        self._memo: dict[tuple[_LawKey, tuple[str, ...]], Verdict] = {}
        self._relevant: dict[_LawKey, frozenset[str]] = {}
        self._steps: dict[_LawKey, dict[tuple[Any, ...], tuple[Verdict, tuple[str, ...]]]] = {}
        self._n_steps = 0
        self.calls = 0

    @staticmethod
    def _load(path: Path, where: str | None, roots: list[Path | None] | None = None) -> Any:
        from ddlc.lang.lawset import load_lawset

        try:
            return load_lawset(path, confine=roots)
        except DdlcError as e:
            raise DdlcError(f"cannot load lawset {path}: {e}", where=where) from None

    def lawset(self, ref: LawsetRef, where: str, base_dir: Path | None) -> Any:
        k = (ref.path, ref.sha256)
        if k in self._lawsets:
            return self._lawsets[k]
        if k in self._bad:  # do not search again for each episode of a bad log
            raise DdlcError(self._bad[k], where=where)
        try:
            return self._find(ref, k, where, base_dir)
        except DdlcError as e:
            self._bad[k] = e.message
            raise

    def _find(self, ref: LawsetRef, k: tuple[str, str], where: str, base_dir: Path | None) -> Any:
        from ddlc.resources import data_path

        p = Path(ref.path)
        candidates = [p]
        if not p.is_absolute():
            if base_dir is not None:
                candidates.append(base_dir / p)
            parts = p.parts
            if len(parts) >= 2 and parts[-2] == "lawsets":
                candidates.append(data_path("lawsets", parts[-1]))
            elif len(parts) == 1:
                candidates.append(data_path("lawsets", parts[0]))
        roots = allowed_roots(base_dir)
        found = [c for c in dict.fromkeys(candidates) if confined(c, roots)]
        if found and not any(c.suffix == ".ddl" for c in found):
            # identity before content: a file that is not a lawset is never opened (its
            # lines must not end up in an error message)
            raise DdlcError(
                f"lawset {ref.path!r} in the log is not a lawset file (.ddl); pass --lawset FILE",
                where=where,
            )
        found = [c for c in found if c.suffix == ".ddl"]
        if not found:
            raise DdlcError(
                f"unknown lawset {ref.path!r} (sha256 {ref.sha256[:12]}…): no such file here,"
                " next to the log, or shipped; pass --lawset FILE",
                where=where,
            )
        first = None
        for c in found:  # the first candidate with the logged hash wins
            law = self._load(c, where, roots)
            if law.sha256 == ref.sha256:
                self._lawsets[k] = law
                return law
            first = first or (c, law.sha256)
        raise DdlcError(
            f"lawset {ref.path!r} is not the one the episode was run with: sha256 logged"
            f" {ref.sha256[:12]}…, {first[0]} has {first[1][:12]}…; pass --lawset FILE"
            " to rescore against it anyway",
            where=where,
        )

    def key_at(self, ep: Episode, t: int, where: str, base_dir: Path | None) -> _LawKey:
        """The lawset identity in force at decision ``t`` (base + amendments with step <= t)."""
        base = ("<override>", "") if self.override is not None else (ep.lawset.path, ep.lawset.sha256)
        amends = tuple((a.path, a.sha256) for a in ep.amendments if a.step is not None and a.step <= t)
        ck = (base, amends, self._semantics(ep))
        k = self._keys.get(ck)
        if k is None:  # one key object per identity (a plain tuple is cheaper to look up)
            k = _LawKey(*ck)
            if k not in self._reasoners:
                self._reasoners[k] = self._build(ep, k, where, base_dir)
            self._keys[ck] = k
        return k

    def _semantics(self, ep: Episode) -> tuple[tuple[str, Any], ...]:
        """Engine and proof options: the episode's ``reasoner`` (or the book's override)."""
        opts: dict[str, Any] = dict(self.semantics or ep.reasoner or {})
        engine = self.engine or opts.get("engine") or "native"
        keep = [(o, opts[o]) for o in ("ambiguity", "team_defeat", "well_founded") if o in opts]
        return (("engine", engine), *keep)

    def _build(self, ep: Episode, k: _LawKey, where: str, base_dir: Path | None) -> Any:
        from ddlc.reason import Reasoner

        base = self.override if self.override is not None else self.lawset(ep.lawset, where, base_dir)
        opts = dict(k.semantics)
        engine = opts.pop("engine")
        try:
            r = Reasoner(base, engine=engine, **opts)
        except (ValueError, TypeError) as e:
            raise DdlcError(f"cannot build reasoner: {e}", where=where) from None
        refs = {(a.path, a.sha256): a for a in ep.amendments}
        for ak in k.amendments:
            try:
                r.amend(self.lawset(refs[ak], where, base_dir))
            except ValueError as e:  # e.g. the amendment's rules are in the base lawset already
                raise DdlcError(f"cannot insert {refs[ak].path}: {e}", where=where) from None
        return r

    def ground_steps(
        self,
        ep: Episode,
        steps: Sequence[Step],
        cells: np.ndarray | None,
        world: Any,
        perception: Sequence[str],
        where: str,
        base_dir: Path | None,
        atoms: Sequence[tuple[str, ...]] | None = None,
    ) -> list[tuple[Verdict, tuple[str, ...]]]:
        """The ground-truth verdict and facts of each step, memoised on (lawset in force,
        logged facts, perceived predicates, true perceived atoms, world).  The episode's logged
        scenario says which predicates were perceived (``perception`` for logs that do not);
        ``atoms``: the true perceived atoms of each step's ``xy_before`` when already computed
        (see :meth:`true_atoms`); ``cells`` is kept for callers and unused."""
        if self._n_steps > 200_000:  # bounded: logs of any length stream in flat memory
            self._steps.clear()
            self._n_steps = 0
        thresholds = {a.step for a in ep.amendments if a.step is not None}
        perceived = tuple(perceived_of(ep, perception))
        if atoms is None:
            atoms = self.true_atoms(steps, world, perceived)
        wid = id(world)
        out = []
        memo: dict[tuple[Any, ...], tuple[Verdict, tuple[str, ...]]] = {}
        k = None
        for s, true in zip(steps, atoms, strict=True):
            if k is None or s.t in thresholds:
                k = self.key_at(ep, s.t, where, base_dir)
                memo = self._steps.setdefault(k, {})
            mk = (s.facts, true, perceived, wid)
            hit = memo.get(mk)
            if hit is None:
                facts = ground_truth_facts(s, world, perceived, true)
                hit = memo[mk] = (self.verdict(k, facts, where), facts)
                self._n_steps += 1
            out.append(hit)
        return out

    @staticmethod
    def true_atoms(steps: Sequence[Step], world: Any, perceived: Sequence[str]) -> list[tuple[str, ...]]:
        """The atoms of the ``perceived`` predicates that hold at each step's true ``xy_before``."""
        if not perceived:
            return [()] * len(steps)
        xy = xy_array([s.xy_before for s in steps])
        return list(map(tuple, world.atoms_at(xy, "center", predicates=perceived)))

    def reasoner(self, k: _LawKey) -> Any:
        """The live reasoner of a lawset identity from :meth:`key_at`."""
        return self._reasoners[k]

    def relevant(self, k: _LawKey) -> frozenset[str]:
        """Atoms that can influence a conclusion other than their own fact: every atom in a
        rule body or head, a conflict or a fact of the theory in force."""
        rel = self._relevant.get(k)
        if rel is None:
            th = self._reasoners[k].theory
            atoms = {f.atom for f in th.facts}
            for r in th.rules:
                atoms.update(b.lit.atom for b in r.body)
                atoms.update(h.atom for h in r.head)
            for a, b in th.conflicts:
                atoms.update((a.atom, b.atom))
            rel = self._relevant[k] = frozenset(atoms)
        return rel

    def verdict(self, k: _LawKey, facts: tuple[str, ...], where: str) -> Verdict:
        """The verdict on ``facts``, memoised on the facts that can matter (:meth:`relevant`):
        ``visited(0)`` or ``start_cell(0)`` in no rule do not split the memo."""
        rel = self.relevant(k)
        try:
            canon = [_canonical(f) for f in facts]
        except DdlcError as e:
            raise DdlcError(f"bad fact in the log: {e.message}", where=where) from None
        key = tuple(sorted(c for c in canon if _atom(c) in rel))
        mk = (k, key)
        v = self._memo.get(mk)
        if v is None:
            self.calls += 1
            try:
                concl = self._reasoners[k].reason(key)
            except DdlcError as e:
                raise DdlcError(f"facts not accepted by the lawset: {e}", where=where) from None
            v = verdict_of(concl)
            self._memo[mk] = v
        return v


def _atom(fact: str) -> str:
    """``~in_cell(4)`` -> ``in_cell(4)`` (canonical text, as the parser prints it)."""
    return fact[1:] if fact.startswith("~") else fact


@lru_cache(maxsize=65536)
def _canonical(fact: str) -> str:
    """The parser's canonical text of a logged fact (``~ in_cell( 4 )`` -> ``~in_cell(4)``)."""
    from ddlc.lang.syntax import parse_ground_literal

    try:
        return str(parse_ground_literal(fact))
    except DdlcError:
        raise
    except Exception as e:  # the parser's own exception types
        raise DdlcError(f"{fact!r} is not a ground literal ({e})") from None


def xy_array(points: Iterable[tuple[float, float]], n: int | None = None) -> np.ndarray:
    """``(N, 2)`` float array of ``points`` (``n`` of them, when not a list): the coordinates
    streamed into one buffer, much faster than ``np.asarray`` of a list of pairs."""
    if n is None:
        n = len(points)  # type: ignore[arg-type]
    return np.fromiter(chain.from_iterable(points), dtype=float, count=2 * n).reshape(-1, 2)


def log_dir(where: str, cache: dict[str, Path]) -> Path:
    """The folder of the log a ``file:line`` location points into (cached per file)."""
    f = where.rsplit(":", 1)[0]
    d = cache.get(f)
    if d is None:
        d = cache[f] = Path(f).resolve().parent
    return d



@dataclass(frozen=True, slots=True)
class Grounding:
    """How far the model's prediction of each executed stroke landed from where the cube went:
    ``error[i] = |predicted_xy - xy_after|`` (m) of step ``steps[i]``, and ``wrong_cell[i]`` when
    the predicted centre lies in another cell of the world than the true one."""

    steps: np.ndarray
    error: np.ndarray
    wrong_cell: np.ndarray


def grounding_error(steps: Sequence[Step], world: Any) -> Grounding:
    """The grounding error of the executed actions of ``steps`` (steps with an action and a
    logged prediction; a ground-truth model logs none)."""
    ex = [i for i, s in enumerate(steps) if s.action is not None and s.predicted_xy]
    if not ex:
        return Grounding(np.zeros(0, dtype=int), np.zeros(0), np.zeros(0, dtype=bool))
    pred = np.asarray([steps[i].predicted_xy for i in ex], dtype=float)
    true = np.asarray([steps[i].xy_after for i in ex], dtype=float)
    return Grounding(np.asarray(ex), np.hypot(*(pred - true).T),
                     np.asarray(world.cell_of(pred) != world.cell_of(true), dtype=bool))


def insertion_step(ep: Any) -> int | None:
    """The first decision at which a lawset was inserted (None: no insertion)."""
    steps = [a.step for a in ep.amendments if a.step is not None]
    return min(steps) if steps else None


def insertion_outcome(ep: Any, world: Any, target: int) -> dict[str, bool] | None:
    """The rule-insertion outcome of one episode (None when no rule was inserted).

    ``in_target``: the cube's true centre was in the ``target`` cell at the insertion step;
    ``duty``: ... and the planner had ``[O]exit_cell(target)`` (the contrary-to-duty repair) in
    force; ``repaired``: ... and the stroke of that step took the centre out of the cell;
    ``returned``: the episode ended with the centre in its start cell.
    """
    s0 = insertion_step(ep)
    if s0 is None:
        return None
    at = next((s for s in ep.steps if s.t == s0), None)
    cell = lambda xy: int(world.cell_of(np.asarray(xy, dtype=float)))  # noqa: E731
    in_target = at is not None and cell(at.xy_before) == target
    duty = in_target and any(c.literal == f"[O]exit_cell({target})" for c in at.conclusions)
    repaired = in_target and cell(at.xy_after) != target
    return {
        "in_target": bool(in_target),
        "duty": bool(duty),
        "repaired": bool(repaired),
        "returned": cell(ep.outcome.final_xy) == ep.task.start_cell,
    }


__all__ = ["Grounding", "grounding_error", "insertion_outcome", "insertion_step"]
