"""Reading a world file: the TOML format of ``interpretations/world-*.toml`` (docs/compiler.md)
into a :class:`~ddlc.lower.world.World`, every field checked, every error naming the file and
the key.  :func:`load_world` is the one loader every consumer calls."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from ddlc.errors import DdlcError
from ddlc.lower.world import (
    _TERM_RE,
    BINDING_KINDS,
    DEFAULT_WORLD,
    MARGINS,
    MAX_CELLS,
    MAX_COORD,
    MAX_FILE_BYTES,
    MAX_REGIONS,
    MAX_VERTICES,
    MIN_LENGTH,
    Binding,
    RegionTerm,
    World,
    is_variable,
    split_atom,
)
from ddlc.resources import data_path, read_toml


def load_world(path: str | Path | None = None) -> World:
    """Load a world TOML file (default: the paper's 3×3 world shipped in ``interpretations/``).

    ``path`` may also be the name of a shipped world (``paper`` or ``world-paper``).
    """
    p = _resolve(path)
    data = read_toml(p, "world", max_bytes=MAX_FILE_BYTES)
    w = world_from_dict(data, str(p))
    object.__setattr__(w, "sha256", hashlib.sha256(p.read_bytes()).hexdigest())
    return w


def _resolve(path: str | Path | None) -> Path:
    if path is None:
        return data_path("interpretations", DEFAULT_WORLD)
    p = Path(path)
    if p.exists() or p.suffix == ".toml":
        return p
    name = str(path)
    name = name if name.startswith("world-") else f"world-{name}"
    shipped = data_path("interpretations", f"{name}.toml")
    if shipped.exists():
        return shipped
    raise DdlcError(f"no world file {str(path)!r} and no shipped world {name!r}")


def world_from_dict(data: dict[str, Any], where: str = "<world>") -> World:
    """Build a :class:`World` from parsed TOML (see ``docs/compiler.md`` for the format)."""
    top = {"world", "grid", "cells", "object", "cell_sets", "regions", "bindings"}
    check_known_keys(data, top, "", where)
    meta = _table(data, "world", where)
    name = str(meta.get("name", Path(where).stem))
    obj = _table(data, "object", where)
    check_known_keys(obj, {"shape", "half_size"}, "object.", where)
    if obj.get("shape", "square") != "square":
        raise DdlcError("object.shape: only 'square' is supported", where=where)
    half = _number(obj.get("half_size"), "object.half_size", where, positive=True)
    if half < MIN_LENGTH:
        raise DdlcError(f"object.half_size: expected at least {MIN_LENGTH} m, got {half!r}", where=where)

    rows = cols = None
    origin = dims = None
    if "grid" in data and "cells" in data:
        raise DdlcError("give either [grid] or [[cells]], not both", where=where)
    if "grid" in data:
        g = _table(data, "grid", where)
        check_known_keys(g, {"rows", "cols", "cell_size", "size", "center", "origin"}, "grid.", where)
        rows = _int(g.get("rows"), "grid.rows", where, maximum=MAX_CELLS)
        cols = _int(g.get("cols"), "grid.cols", where, maximum=MAX_CELLS)
        if rows * cols > MAX_CELLS:
            raise DdlcError(
                f"grid: {rows} x {cols} = {rows * cols} cells, at most {MAX_CELLS} allowed", where=where
            )
        if "cell_size" in g:
            cs = g["cell_size"]
            w, h = (cs, cs) if not isinstance(cs, list) else _pair(cs, "grid.cell_size", where)
            w = _number(w, "grid.cell_size", where, positive=True)
            h = _number(h, "grid.cell_size", where, positive=True)
        elif "size" in g:
            sw, sh = _pair(g["size"], "grid.size", where)
            w = _number(sw, "grid.size", where, positive=True) / cols
            h = _number(sh, "grid.size", where, positive=True) / rows
        else:
            raise DdlcError("grid: expected 'cell_size' or 'size'", where=where)
        if "origin" in g:
            origin = tuple(_pair(g["origin"], "grid.origin", where))
        else:
            cx, cy = _pair(g.get("center", [0.0, 0.0]), "grid.center", where)
            origin = (cx - cols * w / 2, cy - rows * h / 2)
        for what, v in (("grid.cell_size", w), ("grid.cell_size", h)):
            if v < MIN_LENGTH:
                raise DdlcError(f"{what}: cells smaller than {MIN_LENGTH} m ({v!r})", where=where)
        if max(abs(origin[0]) + cols * w, abs(origin[1]) + rows * h) > MAX_COORD:
            raise DdlcError(f"grid: extends beyond +-{MAX_COORD:g} m", where=where)
        dims = (w, h)
        x0, y0 = origin
        cells = tuple(
            box(x0 + c * w, y0 + r * h, x0 + (c + 1) * w, y0 + (r + 1) * h)
            for r in range(rows)
            for c in range(cols)
        )
    elif "cells" in data:
        raw = data["cells"]
        if not isinstance(raw, list) or not raw:
            raise DdlcError("cells: expected a non-empty array of tables [[cells]]", where=where)
        if len(raw) > MAX_CELLS:
            raise DdlcError(f"cells: {len(raw)} cells, at most {MAX_CELLS} allowed", where=where)
        by_id: dict[int, Polygon] = {}
        for i, c in enumerate(raw):
            if not isinstance(c, dict):
                raise DdlcError(f"cells[{i}]: expected a table", where=where)
            check_known_keys(c, {"id", "polygon", "wkt"}, f"cells[{i}].", where)
            k = _int(c.get("id", i), f"cells[{i}].id", where, minimum=0, maximum=MAX_CELLS - 1)
            if k in by_id:
                raise DdlcError(f"cells[{i}].id: cell {k} is given twice", where=where)
            by_id[k] = _polygon(c, f"cells[{i}]", where)
        if sorted(by_id) != list(range(len(by_id))):
            raise DdlcError("cells: ids must be 0..n-1 without gaps", where=where)
        cells = tuple(by_id[k] for k in range(len(by_id)))
    else:
        raise DdlcError("world: expected a [grid] table or [[cells]] polygons", where=where)

    n = len(cells)
    sets: dict[str, tuple[int, ...]] = {}
    for k, v in _table(data, "cell_sets", where).items():
        if not isinstance(v, list) or not all(isinstance(i, int) and not isinstance(i, bool) for i in v):
            raise DdlcError(f"cell_sets.{k}: expected a list of cell ids", where=where)
        if len(v) > n:
            raise DdlcError(f"cell_sets.{k}: {len(v)} ids, but the world has {n} cells", where=where)
        bad = [i for i in v if not 0 <= i < n]
        if bad:
            raise DdlcError(f"cell_sets.{k}: cells {bad} not in 0..{n - 1}", where=where)
        sets[k] = tuple(v)
    raw_regions = _table(data, "regions", where)
    if len(raw_regions) > MAX_REGIONS:
        raise DdlcError(f"regions: {len(raw_regions)} regions, at most {MAX_REGIONS}", where=where)
    regions = {k: _polygon(v, f"regions.{k}", where) for k, v in raw_regions.items()}
    world = World(
        name=name,
        cells=cells,
        half_size=half,
        rows=rows,
        cols=cols,
        origin=origin,  # type: ignore[arg-type]
        cell_dims=dims,
        cell_sets=sets,
        regions=regions,
        path=where,
        description=str(meta.get("description", "")),
    )
    raw_bindings = _table(data, "bindings", where)
    if len(raw_bindings) > MAX_REGIONS:
        raise DdlcError(f"bindings: {len(raw_bindings)} bindings, at most {MAX_REGIONS}", where=where)
    bindings = tuple(_binding(pat, spec, world, where) for pat, spec in raw_bindings.items())
    object.__setattr__(world, "bindings", bindings)
    return world


def _binding(pattern: str, spec: Any, world: World, where: str) -> Binding:
    ctx = f"bindings.{pattern!r}"
    parts = split_atom(pattern)
    if parts is None:
        raise DdlcError(f"{ctx}: expected an atom pattern like in_cell(N)", where=where)
    if not isinstance(spec, dict):
        raise DdlcError(f"{ctx}: expected a table, e.g. {{ region = \"cell(N)\" }}", where=where)
    keys = {*BINDING_KINDS, "where", "goal_priority", "role", "description", "margin"}
    check_known_keys(spec, keys, f"{ctx}.", where)
    kinds = [k for k in BINDING_KINDS if k in spec]
    if len(kinds) != 1:
        raise DdlcError(f"{ctx}: expected exactly one of {', '.join(BINDING_KINDS)}", where=where)
    kind = kinds[0]
    where_pats: list[tuple[str, tuple[str, ...]]] = []
    if not isinstance(spec.get("where", []), list):
        raise DdlcError(f"{ctx}.where: expected a list of atom patterns", where=where)
    for w in spec.get("where", []):
        wp = split_atom(str(w))
        if wp is None:
            raise DdlcError(f"{ctx}.where: {w!r} is not an atom pattern", where=where)
        where_pats.append(wp)
    known_vars = {p for p in parts[1] if is_variable(p)} | {
        a for _, args in where_pats for a in args if is_variable(a)
    }
    terms: tuple[RegionTerm, ...] = ()
    if kind in ("region", "history"):
        terms = _region_expr(str(spec[kind]), ctx, where)
    elif kind == "exit":  # a cell, or any region: cells(zone), region(dock), a union
        terms = _region_expr(str(spec["exit"]), ctx, where)
        if any(t.op == "grid" for t in terms):
            raise DdlcError(f"{ctx}.exit: the grid cannot be left for a cell of it", where=where)
    elif spec[kind] is not True:
        raise DdlcError(f"{ctx}.{kind}: expected true", where=where)
    for t in terms:
        if t.arg is not None and is_variable(t.arg) and t.arg not in known_vars:
            raise DdlcError(
                f"{ctx}: variable {t.arg} is bound neither by the atom nor by 'where'", where=where
            )
        if t.op == "cells" and t.arg is not None:
            world.cells_in_set(t.arg)
        if t.op == "region" and t.arg is not None:
            world.region(t.arg)
        if t.op == "cell" and t.arg is not None and not is_variable(t.arg):
            if not t.arg.isdigit() or int(t.arg) >= world.n_cells:
                raise DdlcError(f"{ctx}: no cell {t.arg} in this world", where=where)
    margin = spec.get("margin", "full")
    if margin not in MARGINS:
        raise DdlcError(f"{ctx}.margin: expected one of {', '.join(MARGINS)}", where=where)
    prio = spec.get("goal_priority", 0)
    if not isinstance(prio, int):
        raise DdlcError(f"{ctx}.goal_priority: expected an integer", where=where)
    return Binding(
        pattern=pattern,
        predicate=parts[0],
        params=parts[1],
        kind=kind,
        terms=terms,
        where=tuple(where_pats),
        goal_priority=prio,
        role=str(spec.get("role", "")),
        description=str(spec.get("description", "")),
        margin=margin,
    )


_TERM_OPS = {"cell": True, "cells": True, "region": True, "grid": False}


def _region_expr(text: str, ctx: str, where: str) -> tuple[RegionTerm, ...]:
    """``cell(N) + cells(yellow) + region(dock) + grid`` -> terms (a union)."""
    out = []
    for part in text.split("+"):
        m = _TERM_RE.match(part)
        if not m or m.group(1) not in _TERM_OPS or (m.group(2) is None) == _TERM_OPS[m.group(1)]:
            raise DdlcError(
                f"{ctx}: bad region term {part.strip()!r}; expected cell(K), cells(SET),"
                " region(NAME) or grid, joined by '+'",
                where=where,
            )
        out.append(RegionTerm(m.group(1), m.group(2)))
    return tuple(out)


def _table(data: dict[str, Any], key: str, where: str) -> dict[str, Any]:
    v = data.get(key, {})
    if not isinstance(v, dict):
        raise DdlcError(f"{key}: expected a table [{key}]", where=where)
    return v


def check_known_keys(d: dict[str, Any], keys: set[str], prefix: str, where: str) -> None:
    """A user error naming the first key of ``d`` outside ``keys`` (``prefix`` is its table)."""
    extra = sorted(set(d) - keys)
    if extra:
        raise DdlcError(
            f"unknown key {prefix}{extra[0]}; expected one of: {', '.join(sorted(keys))}",
            where=where,
        )


def _number(v: Any, what: str, where: str, positive: bool = False) -> float:
    if v is None:
        raise DdlcError(f"{what}: missing (expected a number)", where=where)
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise DdlcError(f"{what}: expected a number, got {_short(v)}", where=where)
    if isinstance(v, int) and abs(v) > MAX_COORD:
        raise DdlcError(f"{what}: {_short(v)} is out of range (|x| <= {MAX_COORD:g})", where=where)
    x = float(v)
    if not math.isfinite(x) or abs(x) > MAX_COORD:
        raise DdlcError(f"{what}: expected a finite number within +-{MAX_COORD:g}, got {x!r}", where=where)
    if positive and x <= 0:
        raise DdlcError(f"{what}: expected a positive number, got {x!r}", where=where)
    return x


def _int(v: Any, what: str, where: str, minimum: int = 1, maximum: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        raise DdlcError(f"{what}: expected an integer >= {minimum}, got {_short(v)}", where=where)
    if maximum is not None and v > maximum:
        raise DdlcError(f"{what}: {_short(v)} is too large (at most {maximum})", where=where)
    return int(v)


def _short(v: Any, limit: int = 40) -> str:
    """``repr(v)`` cut to ``limit`` characters (a hostile value must not flood the message)."""
    if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 128:
        return f"an integer of about {int(v.bit_length() * 0.30103)} digits"
    r = repr(v)
    return r if len(r) <= limit else r[: limit - 3] + "..."


def _pair(v: Any, what: str, where: str) -> tuple[float, float]:
    if not isinstance(v, list) or len(v) != 2:
        raise DdlcError(f"{what}: expected [x, y]", where=where)
    return (_number(v[0], what, where), _number(v[1], what, where))


def _polygon(spec: Any, what: str, where: str) -> Polygon:
    if isinstance(spec, dict) and "wkt" in spec:
        text = spec["wkt"]
        if not isinstance(text, str) or len(text) > 40 * MAX_VERTICES:
            raise DdlcError(f"{what}.wkt: expected a WKT string of at most {40 * MAX_VERTICES} characters",
                            where=where)
        try:
            with np.errstate(invalid="ignore"):  # NaN coordinates: reported below
                g = shapely.from_wkt(text)
        except shapely.errors.GEOSException as e:
            raise DdlcError(f"{what}.wkt: {e}", where=where) from None
        if g is None:
            raise DdlcError(f"{what}.wkt: not a valid, non-empty polygon", where=where)
        xy = shapely.get_coordinates(g)
        if len(xy) > MAX_VERTICES:
            raise DdlcError(f"{what}.wkt: {len(xy)} vertices, at most {MAX_VERTICES}", where=where)
        if not np.isfinite(xy).all() or (len(xy) and np.abs(xy).max() > MAX_COORD):
            raise DdlcError(f"{what}.wkt: coordinates must be finite, within +-{MAX_COORD:g}", where=where)
    elif isinstance(spec, dict) and "polygon" in spec:
        pts = spec["polygon"]
        if not isinstance(pts, list) or len(pts) < 3:
            raise DdlcError(f"{what}.polygon: expected at least 3 [x, y] points", where=where)
        if len(pts) > MAX_VERTICES:
            raise DdlcError(f"{what}.polygon: {len(pts)} points, at most {MAX_VERTICES}", where=where)
        g = Polygon([_pair(p, f"{what}.polygon", where) for p in pts])
    else:
        raise DdlcError(
            f"{what}: expected 'polygon = [[x, y], ...]' or 'wkt = \"...\"'", where=where
        )
    if g.geom_type not in ("Polygon", "MultiPolygon") or g.is_empty or not g.is_valid:
        raise DdlcError(f"{what}: not a valid, non-empty polygon", where=where)
    return g
