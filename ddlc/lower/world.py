"""The world: grid geometry and the bindings of lawset atoms to it (one TOML file per world).

This module is the single source of truth for geometry: the compiler, simulator, planner and
rescorer all read cells, the grid outline and the object's size from a :class:`World`.  A new
world (another grid, arbitrary polygonal cells, other bindings) is a new TOML file; see
``interpretations/world-paper.toml`` and ``docs/compiler.md`` for the format.

Conventions of a ``[grid]`` world: cell ``k`` sits at row ``k // cols`` (row 0 at the most
negative y) and column ``k % cols`` (column 0 at the most negative x).  The grid is closed:
points on its outline belong to the boundary cells; a point on an inner edge belongs to the
cell above/right of it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry

from ddlc.errors import DdlcError
from ddlc.lower.cspace import is_box

DEFAULT_WORLD = "world-paper.toml"

#: Bounds on what a world file may ask for (a hostile file must fail fast, not exhaust memory).
MAX_CELLS = 10_000  # cells of a world (rows * cols, or [[cells]] entries)
MAX_VERTICES = 10_000  # vertices of one polygon (cell or region)
MAX_REGIONS = 1_000  # named regions, and bindings
MAX_COORD = 1_000.0  # |coordinate| and length, metres
MIN_LENGTH = 1e-6  # smallest cell side or object half-size, metres
MAX_FILE_BYTES = 16 * 2**20  # a world file larger than this is refused before parsing

#: What a binding means (see :class:`Binding`).
BINDING_KINDS = ("region", "outside", "exit", "motion", "history")
#: Body models (reading atoms off poses, interpretations): the centre point, or the object's square.
BODIES = ("center", "footprint")
#: Timings (of history and of interpretations): rest poses only, or every point of the path.
HISTORY_TIMINGS = ("at_rest", "full_path")


def parse_history(text: str) -> tuple[str, str | None]:
    """A run's ``history`` setting: ``BODY`` (the scenario's timing kept) or ``BODY-TIMING`` with
    the timing spelled as in interpretation names (``footprint-at-rest``, ``center-full-path``).
    Returns ``(body, timing or None)``."""
    for timing in HISTORY_TIMINGS:
        suffix = "-" + timing.replace("_", "-")
        if text.endswith(suffix) and text[: -len(suffix)] in BODIES:
            return text[: -len(suffix)], timing
    if text in BODIES:
        return text, None
    spelled = [b + s for b in BODIES for s in ("", *("-" + t.replace("_", "-") for t in HISTORY_TIMINGS))]
    raise DdlcError(f"history: expected one of {', '.join(spelled)}, got {text!r}")


#: How much a bound region grows (an obstacle) or the grid shrinks (keep-in): the
#: interpretation's body margin plus its cushion, the body margin only, or nothing (the centre).
MARGINS = ("full", "body", "none")

_ATOM_RE = re.compile(r"^\s*([a-z][A-Za-z0-9_]*)\s*(?:\((.*)\))?\s*$")
_TERM_RE = re.compile(r"^\s*([a-z][A-Za-z0-9_]*)\s*(?:\(\s*([A-Za-z0-9_]+)\s*\))?\s*$")


def split_atom(text: str) -> tuple[str, tuple[str, ...]] | None:
    """``in_cell(4)`` -> ``("in_cell", ("4",))``, ``cube`` -> ``("cube", ())``; None if bad."""
    m = _ATOM_RE.match(text)
    if not m:
        return None
    args = tuple(a.strip() for a in m.group(2).split(",")) if m.group(2) is not None else ()
    if any(not a for a in args):
        return None
    return m.group(1), args


def is_variable(term: str) -> bool:
    return term[:1].isupper() or term[:1] == "_"


@dataclass(frozen=True)
class RegionTerm:
    """A term of a region expression: ``cell(N)``, ``cells(yellow)``, ``region(dock)``, ``grid``."""

    op: str
    arg: str | None = None


@dataclass(frozen=True)
class Binding:
    """How atoms matching ``pattern`` (e.g. ``in_cell(N)``) map onto the world.

    ``kind`` is ``region`` (a union of ``terms``: prohibited -> obstacle, obliged -> goal),
    ``outside`` (outside the grid: prohibited -> stay-inside constraint), ``exit`` (obliged ->
    goal: leave the region ``terms`` -- one cell, a cell set, a polygon -- for the nearest
    legal cell), ``motion`` (prohibited ->
    frozen) or ``history`` (the atom holds once the trajectory so far has entered the region
    ``terms``, e.g. ``visited(N)``; nothing to lower).  The same table answers the reverse
    question, which atoms hold at a pose: :meth:`World.atoms_at`, :meth:`World.history_atoms`.
    ``where`` lists fact patterns that bind further variables (``start_cell(S)``).
    ``goal_priority`` ranks goals when several obligations are in force (higher wins);
    ``margin`` (one of :data:`MARGINS`) how a prohibited region is dilated (the grid eroded).
    """

    pattern: str
    predicate: str
    params: tuple[str, ...]
    kind: str
    terms: tuple[RegionTerm, ...] = ()
    where: tuple[tuple[str, tuple[str, ...]], ...] = ()
    goal_priority: int = 0
    role: str = ""
    description: str = ""
    margin: str = "full"

    def match(self, atom: str) -> dict[str, str] | None:
        """Variable substitution making ``pattern`` equal to the ground ``atom``, or None."""
        parts = split_atom(atom)
        if parts is None or parts[0] != self.predicate or len(parts[1]) != len(self.params):
            return None
        return unify(self.params, parts[1], {})


def unify(
    params: tuple[str, ...], args: tuple[str, ...], env: dict[str, str]
) -> dict[str, str] | None:
    """Extend ``env`` so that pattern ``params`` equal ground ``args`` (None when impossible)."""
    out = dict(env)
    for p, a in zip(params, args, strict=True):
        if is_variable(p):
            if out.get(p, a) != a:
                return None
            out[p] = a
        elif p != a:
            return None
    return out


@dataclass(frozen=True, eq=False)
class World:
    """Cells, grid outline, object size, named cell sets and named regions, and atom bindings."""

    name: str
    cells: tuple[Polygon, ...]
    half_size: float
    rows: int | None = None
    cols: int | None = None
    origin: tuple[float, float] | None = None
    cell_dims: tuple[float, float] | None = None
    cell_sets: dict[str, tuple[int, ...]] = field(default_factory=dict)
    regions: dict[str, BaseGeometry] = field(default_factory=dict)
    bindings: tuple[Binding, ...] = ()
    path: str | None = None
    description: str = ""
    sha256: str = ""  # of the file's bytes (set by load_world)
    _binding_memo: dict[str, tuple[Binding, dict[str, str]] | None] = field(
        default_factory=dict, repr=False
    )
    #: ``_place``'s regions by (binding, substitution, dilation): the loop asks the same ones
    #: every step (``history_atoms``, ``atoms_at``)
    _region_memo: dict[tuple[Any, ...], Any] = field(default_factory=dict, repr=False)

    # -- geometry --------------------------------------------------------------------------
    @property
    def n_cells(self) -> int:
        return len(self.cells)

    @property
    def is_grid(self) -> bool:
        return self.rows is not None

    @property
    def cell_size(self) -> float:
        """Side of a (square) grid cell; the width when cells are rectangular."""
        if self.cell_dims is None:
            raise ValueError(f"world {self.name!r} has polygonal cells: no cell size")
        return self.cell_dims[0]

    @cached_property
    def grid_polygon(self) -> Polygon:
        """The outline of the whole workspace (union of every cell)."""
        if self.is_grid:
            return box(*self.bounds)
        return shapely.union_all(list(self.cells))

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the grid."""
        if self.is_grid:
            x0, y0 = self.origin  # type: ignore[misc]
            w, h = self.cell_dims  # type: ignore[misc]
            return (x0, y0, x0 + self.cols * w, y0 + self.rows * h)  # type: ignore[operator]
        return tuple(float(v) for v in shapely.union_all(list(self.cells)).bounds)  # type: ignore[return-value]

    @cached_property
    def cell_boxes(self) -> np.ndarray | None:
        """``(n_cells, 4)`` rows ``xmin, ymin, xmax, ymax`` if every cell is an axis-aligned box."""
        out = np.array([c.bounds for c in self.cells], dtype=float)
        for c, b in zip(self.cells, out, strict=True):
            if not is_box(c, b):
                return None
        return out

    @property
    def yellow_cells(self) -> tuple[int, ...]:
        return self.cell_sets.get("yellow", ())

    @property
    def restricted_cells(self) -> tuple[int, ...]:
        return self.cell_sets.get("restricted", ())

    def _check_cell(self, k: int) -> int:
        k = int(k)
        if not 0 <= k < self.n_cells:
            raise ValueError(f"world {self.name!r} has cells 0..{self.n_cells - 1}, not {k}")
        return k

    def cell_polygon(self, k: int) -> Polygon:
        return self.cells[self._check_cell(k)]

    def cell_center(self, k: int) -> np.ndarray:
        """The centre of cell ``k`` (its centroid for a polygonal cell), shape ``(2,)``."""
        c = self.cells[self._check_cell(k)]
        if self.is_grid:
            x0, y0 = self.origin  # type: ignore[misc]
            w, h = self.cell_dims  # type: ignore[misc]
            return np.array([x0 + (k % self.cols + 0.5) * w, y0 + (k // self.cols + 0.5) * h])  # type: ignore[operator]
        p = c.centroid
        return np.array([p.x, p.y])

    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """Cell id of every point of ``xy`` (shape ``(N, 2)`` or ``(2,)``); −1 off the grid."""
        pts = np.asarray(xy, dtype=float)
        single = pts.ndim == 1
        pts = pts.reshape(-1, 2)
        if self.is_grid:
            x0, y0, x1, y1 = self.bounds
            w, h = self.cell_dims  # type: ignore[misc]
            col = np.clip(np.floor((pts[:, 0] - x0) / w), 0, self.cols - 1).astype(int)  # type: ignore[operator]
            row = np.clip(np.floor((pts[:, 1] - y0) / h), 0, self.rows - 1).astype(int)  # type: ignore[operator]
            inside = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
            out = np.where(inside, row * self.cols + col, -1)  # type: ignore[operator]
        else:
            out = np.full(len(pts), -1, dtype=int)
            for k in range(self.n_cells - 1, -1, -1):  # lowest id wins on shared edges
                hit = shapely.intersects_xy(self.cells[k], pts[:, 0], pts[:, 1])
                out[hit] = k
        return out[0] if single else out

    def cells_in_set(self, name: str) -> tuple[int, ...]:
        if name not in self.cell_sets:
            raise DdlcError(
                f"world {self.name!r} has no cell set {name!r}"
                f" (has: {', '.join(sorted(self.cell_sets)) or 'none'})",
                where=self.path,
            )
        return self.cell_sets[name]

    def region(self, name: str) -> BaseGeometry:
        if name not in self.regions:
            raise DdlcError(
                f"world {self.name!r} has no region {name!r}"
                f" (has: {', '.join(sorted(self.regions)) or 'none'})",
                where=self.path,
            )
        return self.regions[name]

    # -- bindings --------------------------------------------------------------------------
    def binding_for(self, atom: str) -> tuple[Binding, dict[str, str]] | None:
        """The first binding whose pattern matches the ground ``atom`` and its substitution."""
        memo = self._binding_memo
        if atom in memo:
            hit = memo[atom]
            return None if hit is None else (hit[0], dict(hit[1]))
        found = None
        for b in self.bindings:
            env = b.match(atom)
            if env is not None:
                found = (b, env)
                break
        if len(memo) < 100_000:
            memo[atom] = found
        return None if found is None else (found[0], dict(found[1]))

    # -- the reverse of the bindings: which atoms hold where --------------------------------
    def _ground(self, b: Binding, facts: Any = ()) -> list[tuple[str, dict[str, str]]]:
        """Every ground atom of binding ``b`` with its substitution: variables bound by a
        ``cell(V)`` term range over the cells, those bound by ``where`` over ``facts``."""
        envs: list[dict[str, str]] = [{}]
        for t in b.terms:
            if t.op == "cell" and t.arg is not None and is_variable(t.arg):
                envs = [{**e, t.arg: str(k)} for e in envs if t.arg not in e
                        for k in range(self.n_cells)] + [e for e in envs if t.arg in e]
        if b.where:
            parsed = [x for x in (split_atom(str(f)) for f in facts if not str(f).startswith("~"))
                      if x is not None]
            for pred, params in b.where:
                envs = [u for e in envs for fp, fa in parsed
                        if fp == pred and len(fa) == len(params)
                        and (u := unify(params, fa, e)) is not None]
        out = []
        for e in envs:
            if any(is_variable(p) and p not in e for p in b.params):
                continue  # a variable nothing binds: the binding cannot be enumerated
            args = [e.get(p, p) for p in b.params]
            out.append((f"{b.predicate}({','.join(args)})" if args else b.predicate, e))
        return out

    def _place(self, b: Binding, env: dict[str, str], r: float) -> Any:
        """``_term_region(b, env).dilate(r)``, built once per world."""
        key = (b, tuple(sorted(env.items())), r)
        reg = self._region_memo.get(key)
        if reg is None:
            reg = self._region_memo[key] = self._term_region(b, env).dilate(r)
        return reg

    def _term_region(self, b: Binding, env: dict[str, str]) -> Any:
        """The :class:`~ddlc.lower.cspace.Region` a region/history binding denotes under ``env``."""
        from ddlc.lower.cspace import Region

        parts = []
        for t in b.terms:
            arg = env.get(t.arg, t.arg) if t.arg is not None else None
            if t.op == "cell":
                parts.append(Region.of_geometry(self.cell_polygon(int(str(arg)))))
            elif t.op == "cells":
                parts.extend(Region.of_geometry(self.cell_polygon(k))
                             for k in self.cells_in_set(str(arg)))
            elif t.op == "region":
                parts.append(Region.of_geometry(self.region(str(arg))))
            else:
                parts.append(Region.of_geometry(self.grid_polygon))
        return parts[0] if len(parts) == 1 else Region.union(parts)

    def region_of(self, atom: str, facts: Any = ()) -> Any:
        """The :class:`~ddlc.lower.cspace.Region` a ground ``atom`` of a region, exit or history
        binding names (``exit_zone`` -> the zone it leaves), or None (unbound, no place, or a
        ``where`` that ``facts`` do not satisfy)."""
        hit = self.binding_for(atom)
        if hit is None or hit[0].kind not in ("region", "exit", "history"):
            return None
        b, env = hit
        if b.where:
            envs = [e for a, e in self._ground(b, facts) if a == atom]
            if not envs:
                return None
            env = envs[0]
        return self._term_region(b, env)

    def _single_cell(self, b: Binding) -> bool:
        return (len(b.terms) == 1 and b.terms[0].op == "cell" and not b.where
                and b.params == (b.terms[0].arg,) and is_variable(str(b.terms[0].arg)))

    def _reach(self, body: str, cushion: float) -> float:
        if body not in BODIES:
            raise DdlcError(f"body must be one of {', '.join(BODIES)}, not {body!r}")
        if cushion < 0:
            raise DdlcError(f"cushion must be >= 0, not {cushion!r}")
        return (self.half_size if body == "footprint" else 0.0) + float(cushion)

    def atoms_at(
        self,
        poses: np.ndarray,
        body: str = "center",
        cushion: float = 0.0,
        facts: Any = (),
        predicates: Any = None,
    ) -> list[list[str]]:
        """Per pose of ``poses`` ``(N, 2)``, the atoms of the ``region`` and ``outside``
        bindings that hold there, sorted.

        ``center``: the centre lies in the region (a cell as :meth:`cell_of` assigns it, so
        exactly one ``in_cell`` on the grid); ``footprint``: the object's square meets the
        region's interior.  ``cushion`` dilates the body.  ``outside`` atoms (``off_grid``)
        hold when the body is not inside the grid.  ``facts`` resolve ``where`` patterns;
        ``predicates`` (names) keeps only those.
        """
        pts = np.asarray(poses, dtype=float).reshape(-1, 2)
        r = self._reach(body, cushion)
        out: list[list[str]] = [[] for _ in range(len(pts))]
        cells = self.cell_of(pts) if len(pts) else np.zeros(0, dtype=int)
        for b in self.bindings:
            if b.kind not in ("region", "outside") or (
                predicates is not None and b.predicate not in predicates
            ):
                continue
            if b.kind == "outside":
                if r == 0:
                    hit = cells < 0
                else:
                    from ddlc.lower.cspace import Region

                    hit = ~Region.of_geometry(self.grid_polygon).erode(r).covers(pts)
                for i in np.flatnonzero(hit):
                    out[i].append(b.predicate if not b.params else b.pattern)
                continue
            if r == 0 and self._single_cell(b):
                for i, k in enumerate(cells):
                    if k >= 0:
                        out[i].append(f"{b.predicate}({k})")
                continue
            for atom, env in self._ground(b, facts):
                reg = self._place(b, env, r)
                hit = reg.contains_interior(pts) if r > 0 else reg.covers(pts)
                for i in np.flatnonzero(hit):
                    out[i].append(atom)
        return [sorted(set(a)) for a in out]

    def history_bindings(self) -> tuple[Binding, ...]:
        """The bindings of kind ``history`` (``visited(N)``)."""
        return tuple(b for b in self.bindings if b.kind == "history")

    def history_atoms(
        self,
        paths: Any,
        body: str = "footprint",
        timing: str = "full_path",
        cushion: float = 0.0,
        facts: Any = (),
    ) -> set[str]:
        """The ``history`` atoms a trajectory makes true.

        ``paths``: polylines ``(K, 2)`` (a step's rest pose, its sub-step trace, its next
        rest pose; a single point for the start).  An atom holds when the body entered its
        region's interior: at a rest pose (first and last point of each polyline, ``at_rest``)
        or anywhere along the polylines (``full_path``: the swept centre or swept footprint).
        """
        if timing not in HISTORY_TIMINGS:
            raise DdlcError(f"history timing must be one of {', '.join(HISTORY_TIMINGS)}, "
                            f"not {timing!r}")
        r = self._reach(body, cushion)
        polys = [np.asarray(p, dtype=float).reshape(-1, 2) for p in paths]
        polys = [p for p in polys if len(p)]
        if not polys:
            return set()
        rest = np.concatenate([p[[0, -1]] for p in polys])
        if timing == "full_path":
            segs = [p for p in polys if len(p) > 1]
            a0 = np.concatenate([p[:-1] for p in segs]) if segs else rest
            a1 = np.concatenate([p[1:] for p in segs]) if segs else rest
            a0, a1 = np.concatenate([a0, rest]), np.concatenate([a1, rest])
        out: set[str] = set()
        for b in self.history_bindings():
            for atom, env in self._ground(b, facts):
                reg = self._place(b, env, r)
                if r == 0 and self._single_cell(b):
                    k = int(env[str(b.terms[0].arg)])
                    if timing == "at_rest":
                        hit = bool(np.any(self.cell_of(rest) == k))
                    else:  # the centre's path: any point assigned to the cell, or its interior
                        hit = bool(np.any(self.cell_of(rest) == k)
                                   or np.any(reg.segments_enter(a0, a1)))
                elif timing == "at_rest":
                    hit = bool(np.any(reg.contains_interior(rest)))
                else:
                    hit = bool(np.any(reg.segments_enter(a0, a1)))
                if hit:
                    out.add(atom)
        return out

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "path": self.path,
            "n_cells": self.n_cells,
            "rows": self.rows,
            "cols": self.cols,
            "bounds": list(self.bounds),
            "half_size": self.half_size,
            "cell_sets": {k: list(v) for k, v in self.cell_sets.items()},
            "bindings": [b.pattern for b in self.bindings],
        }
