"""Where an exit duty leads: the legal cells nearest to the cell or zone to be left.

``exit = "cell(N)"`` (R10: leave the centre for the nearest legal cell) and ``exit =
"cells(zone)"`` / ``"region(dock)"`` / a union (leave a zone) are lowered to a goal: the union of
the cells nearest to what is left that overlap neither it nor a prohibited region.  One cell:
by centre-to-centre distance (its edge neighbours); a zone: by the distance from each cell's
centre to the zone (its edge neighbours tie).  ``ddlc.lower.compile`` memoises the results.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence

import numpy as np
import shapely

from ddlc.lower.cspace import Region
from ddlc.lower.world import World

_CELL_CACHE: weakref.WeakKeyDictionary[World, list[Region]] = weakref.WeakKeyDictionary()


def cell_regions(world: World) -> list[Region]:
    """The cells of ``world`` as regions (boxes when they are boxes), cached per world."""
    regs = _CELL_CACHE.get(world)
    if regs is None:
        boxes = world.cell_boxes
        if boxes is not None:
            regs = [Region(boxes=boxes[k : k + 1]) for k in range(world.n_cells)]
        else:
            regs = [Region.of_geometry(c) for c in world.cells]
        _CELL_CACHE[world] = regs
    return regs


def overlap(a: Region, b: Region) -> bool:
    """The interiors of two regions overlap (positive-area intersection)."""
    if a.boxes is not None and b.boxes is not None:
        lo = np.maximum(a.boxes[:, None, :2], b.boxes[None, :, :2])
        hi = np.minimum(a.boxes[:, None, 2:], b.boxes[None, :, 2:])
        return bool(np.any(np.all(hi > lo, axis=2)))
    return a.geom.intersection(b.geom).area > 1e-12


def regions_key(regions: Sequence[Region]) -> bytes:
    """A memo key for a list of regions (their boxes or WKB)."""
    return b"".join(r.boxes.tobytes() if r.boxes is not None else r.geom.wkb for r in regions)


def _nearest(world: World, d: np.ndarray, legal: np.ndarray) -> Region:
    d = np.where(legal, d, np.inf)
    near = np.flatnonzero(d <= d.min() * (1 + 1e-9))
    cells = cell_regions(world)
    return cells[near[0]] if len(near) == 1 else Region.union([cells[k] for k in near])


def exit_cell_region(world: World, cell: int, prohibited: Sequence[Region]) -> Region | str:
    """Union of the legal cells nearest to ``cell`` (other than it; no overlap with the
    ``prohibited`` regions), or the reason there is none."""
    boxes = world.cell_boxes
    raw = list(prohibited)
    if boxes is not None and all(r.boxes is not None for r in raw):
        ob = np.concatenate([r.boxes for r in raw]) if raw else np.zeros((0, 4))  # type: ignore[misc]
        lo = np.maximum(boxes[:, None, :2], ob[None, :, :2])
        hi = np.minimum(boxes[:, None, 2:], ob[None, :, 2:])
        legal = ~np.all(hi > lo, axis=2).any(axis=1)
        centres = (boxes[:, :2] + boxes[:, 2:]) / 2
    else:
        legal = np.array([not any(overlap(c, r) for r in raw) for c in cell_regions(world)])
        centres = np.array([world.cell_center(k) for k in range(world.n_cells)])
    legal[cell] = False
    if not legal.any():
        return f"no legal cell to leave cell {cell} for"
    return _nearest(world, np.hypot(*(centres - centres[cell]).T), legal)


def exit_zone_region(world: World, zone: Region, prohibited: Sequence[Region]) -> Region | str:
    """Union of the legal cells nearest to ``zone`` (no overlap with it or with the
    ``prohibited`` regions; distance from each cell's centre to the zone), or the reason
    there is none."""
    legal = np.array([not overlap(c, zone) and not any(overlap(c, r) for r in prohibited)
                      for c in cell_regions(world)])
    if not legal.any():
        return "no legal cell to leave the zone for"
    geom = zone.geom
    d = np.array([geom.distance(shapely.Point(*world.cell_center(k))) for k in range(world.n_cells)])
    return _nearest(world, d, legal)


__all__ = ["cell_regions", "exit_cell_region", "exit_zone_region", "overlap", "regions_key"]
