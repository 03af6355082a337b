"""Configuration-space regions with vectorised point and segment tests.

A :class:`Region` is a union of axis-aligned boxes (the fast path: every cell of a grid world)
or a general shapely geometry (polygon worlds).  Obstacles are **open** sets: a point or a
segment that only touches an obstacle's outline does not enter it.  Keep-in regions (the grid
an object must stay on) are **closed**: touching the outline is allowed.

Dilation and erosion are Minkowski sums/differences with the axis-aligned square of half-side
``r`` (the footprint of the pushed cube, plus the cushion).  For boxes this is exact arithmetic
on the bounds; for a general polygon ``P ⊕ S = P ∪ ⋃_edges hull(edge ⊕ S)``, also exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import box
from shapely.geometry.base import BaseGeometry

_EMPTY_BOXES = np.zeros((0, 4))


def is_box(geom: BaseGeometry, bounds: np.ndarray | None = None) -> bool:
    """Whether ``geom`` is an axis-aligned rectangle (a polygon equal to its envelope)."""
    if geom.geom_type != "Polygon" or geom.is_empty or len(geom.interiors):
        return False
    b = geom.bounds if bounds is None else bounds
    env = (b[2] - b[0]) * (b[3] - b[1])
    return (
        env > 0
        and abs(geom.area - env) <= 1e-12 * max(env, 1e-12)
        and len(geom.exterior.coords) == 5
    )


def as_points(xy: np.ndarray) -> np.ndarray:
    """``xy`` as a float ``(N, 2)`` array (a single ``(2,)`` point becomes ``(1, 2)``)."""
    a = np.asarray(xy, dtype=float)
    if a.ndim == 1:
        a = a.reshape(1, 2)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"expected points of shape (N, 2), got {a.shape}")
    return a


@dataclass(frozen=True, eq=False)
class Region:
    """A union of boxes (``boxes`` rows ``xmin, ymin, xmax, ymax``) or a shapely geometry."""

    boxes: np.ndarray | None = None
    _geom: BaseGeometry | None = None

    # -- construction ----------------------------------------------------------------------
    @staticmethod
    def of_boxes(boxes: np.ndarray) -> Region:
        b = np.asarray(boxes, dtype=float).reshape(-1, 4)
        keep = (b[:, 2] > b[:, 0]) & (b[:, 3] > b[:, 1])
        return Region(boxes=b[keep])

    @staticmethod
    def of_geometry(geom: BaseGeometry) -> Region:
        """A region from shapely; boxes are recognised and take the fast path."""
        parts = list(getattr(geom, "geoms", [geom]))
        if parts and all(is_box(p) for p in parts):
            return Region.of_boxes(np.array([p.bounds for p in parts]))
        return Region(_geom=geom)

    @staticmethod
    def union(regions: list[Region]) -> Region:
        if all(r.boxes is not None for r in regions):
            return Region.of_boxes(np.concatenate([r.boxes for r in regions] or [_EMPTY_BOXES]))
        return Region(_geom=shapely.union_all([r.geom for r in regions]))

    @property
    def is_boxes(self) -> bool:
        return self.boxes is not None

    @property
    def is_empty(self) -> bool:
        return len(self.boxes) == 0 if self.boxes is not None else self.geom.is_empty

    @cached_property
    def geom(self) -> BaseGeometry:
        """The region as one shapely geometry (built on demand for boxes)."""
        if self._geom is not None:
            return self._geom
        polys = [box(*b) for b in self.boxes]  # type: ignore[union-attr]
        if len(polys) == 1:
            return polys[0]
        return shapely.union_all(polys) if polys else shapely.Polygon()

    # -- Minkowski operations with the square [-r, r]^2 --------------------------------------
    def dilate(self, r: float) -> Region:
        if r < 0:
            raise ValueError("dilation radius must be >= 0")
        if r == 0:
            return self
        if self.boxes is not None:
            return Region(boxes=self.boxes + np.array([-r, -r, r, r]))
        return Region(_geom=shapely.union(self.geom, _edge_sweep(self.geom, r)))

    def erode(self, r: float) -> Region:
        """Points whose square of half-side ``r`` lies inside the region (single box: exact)."""
        if r < 0:
            raise ValueError("erosion radius must be >= 0")
        if r == 0:
            return self
        if self.boxes is not None and len(self.boxes) <= 1:
            return Region.of_boxes(self.boxes + np.array([r, r, -r, -r]))
        g = shapely.difference(self.geom, _edge_sweep(self.geom, r))
        return Region.of_geometry(g)

    # -- point tests -----------------------------------------------------------------------
    def contains_interior(self, xy: np.ndarray) -> np.ndarray:
        """``(N,)``: the point lies strictly inside (open set)."""
        p = as_points(xy)
        if self.boxes is not None:
            b = self.boxes
            if len(b) == 0:
                return np.zeros(len(p), dtype=bool)
            return _inside_boxes(p, b).any(axis=1)
        return shapely.contains_xy(self.geom, p[:, 0], p[:, 1])

    def covers(self, xy: np.ndarray) -> np.ndarray:
        """``(N,)``: the point lies inside or on the outline (closed set)."""
        p = as_points(xy)
        if self.boxes is not None:
            b = self.boxes
            if len(b) == 0:
                return np.zeros(len(p), dtype=bool)
            x, y = p[:, :1], p[:, 1:]
            return ((b[:, 0] <= x) & (x <= b[:, 2]) & (b[:, 1] <= y) & (y <= b[:, 3])).any(axis=1)
        return shapely.intersects_xy(self.geom, p[:, 0], p[:, 1])

    # -- segment tests ---------------------------------------------------------------------
    def segments_enter(self, xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
        """``(N,)``: the closed segment ``xy0 -> xy1`` meets the region's interior.

        Boxes: a vectorised Liang–Barsky slab test over every (segment, box) pair, exact for
        segments that only clip a corner; general geometry: shapely's DE-9IM ``T********``.
        """
        p0, p1 = as_points(xy0), as_points(xy1)
        if self.boxes is not None:
            return segments_enter_boxes(p0, p1, self.boxes)
        out = self.contains_interior(p0) | self.contains_interior(p1)
        moving = ~out & np.any(p0 != p1, axis=1)
        if moving.any():
            lines = shapely.linestrings(np.stack([p0[moving], p1[moving]], axis=1))
            out[moving] = shapely.relate_pattern(lines, self.geom, "T********")
        return out

    def segments_enter_leaving(self, xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
        """Like :meth:`segments_enter`, but a segment that starts inside a part and ends
        outside it does not count for that part (the object escapes a region it is already in).
        """
        p0, p1 = as_points(xy0), as_points(xy1)
        if self.boxes is not None:
            b = self.boxes
            hit = segments_enter_boxes(p0, p1, b, per_box=True)
            if not hit.any():
                return hit.any(axis=1)
            in0 = _inside_boxes(p0, b)
            in1 = _inside_boxes(p1, b)
            return (hit & ~(in0 & ~in1)).any(axis=1)
        in0, in1 = self.contains_interior(p0), self.contains_interior(p1)
        return self.segments_enter(p0, p1) & ~(in0 & ~in1)

    def segments_within(self, xy0: np.ndarray, xy1: np.ndarray) -> np.ndarray:
        """``(N,)``: the closed segment lies inside the closed region (keep-in test)."""
        p0, p1 = as_points(xy0), as_points(xy1)
        if self.boxes is not None and len(self.boxes) <= 1:  # convex: endpoints suffice
            return self.covers(p0) & self.covers(p1)
        out = self.covers(p0) & self.covers(p1)
        moving = out & np.any(p0 != p1, axis=1)
        if moving.any():
            lines = shapely.linestrings(np.stack([p0[moving], p1[moving]], axis=1))
            out[moving] = shapely.covers(self.geom, lines)
        return out

    def closest_point(self, xy: np.ndarray) -> np.ndarray:
        """The point of the (closed) region nearest to the single point ``xy``, shape ``(2,)``."""
        p = as_points(xy)[0]
        if self.boxes is not None:
            if len(self.boxes) == 0:
                raise ValueError("empty region has no closest point")
            c = np.clip(p, self.boxes[:, :2], self.boxes[:, 2:])
            return c[np.argmin(((c - p) ** 2).sum(axis=1))]
        q = shapely.ops.nearest_points(self.geom, shapely.Point(*p))[0]
        return np.array([q.x, q.y])

    def to_wkt(self, precision: int = -1) -> str:
        """WKT text; ``precision`` decimals (-1: full precision, so JSON round-trips exactly)."""
        return shapely.to_wkt(self.geom, rounding_precision=precision)


def _inside_boxes(p: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(N, M)``: point ``i`` lies strictly inside box ``j``."""
    x, y = p[:, :1], p[:, 1:]
    return (b[:, 0] < x) & (x < b[:, 2]) & (b[:, 1] < y) & (y < b[:, 3])


def segments_enter_boxes(
    p0: np.ndarray, p1: np.ndarray, boxes: np.ndarray, per_box: bool = False
) -> np.ndarray:
    """``(N,)``: segment ``p0[i] -> p1[i]`` meets the open interior of some box (slab test);
    ``(N, M)`` per box with ``per_box``.

    On each axis the parameters ``t`` with ``lo < p(t) < hi`` form an open interval (all of R
    or nothing when the segment does not move on that axis); the segment enters the box when
    ``max(0, t_enter_x, t_enter_y) < min(1, t_exit_x, t_exit_y)``.  A segment that does not
    move along an axis gets ``±inf`` there, or NaN when it runs along the slab's edge, which
    makes the comparison false (an edge is not the interior).
    """
    n = len(p0)
    if len(boxes) == 0 or n == 0:
        return np.zeros((n, len(boxes)) if per_box else n, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv = 1.0 / (p1 - p0)  # ±inf on an axis the segment does not move along
        t_lo = t_hi = None
        for axis in (0, 1):
            o = p0[:, axis : axis + 1]
            ta = (boxes[:, axis] - o) * inv[:, axis : axis + 1]
            tb = (boxes[:, axis + 2] - o) * inv[:, axis : axis + 1]
            # Not moving: ±inf when strictly inside/outside the slab, NaN (0·inf) on its edge;
            # NaN propagates through minimum/maximum and makes the final comparison False.
            enter, leave = np.minimum(ta, tb), np.maximum(ta, tb)
            t_lo = enter if t_lo is None else np.maximum(t_lo, enter)
            t_hi = leave if t_hi is None else np.minimum(t_hi, leave)
        t_lo = np.maximum(t_lo, 0.0)
        t_hi = np.minimum(t_hi, 1.0)
    hit = t_lo < t_hi
    return hit if per_box else hit.any(axis=1)


def _edge_sweep(geom: BaseGeometry, r: float) -> BaseGeometry:
    """Union over every edge of ``geom`` of the edge swept by the square ``[-r, r]^2``."""
    corners = np.array([[-r, -r], [r, -r], [r, r], [-r, r]])
    edges = []
    for poly in getattr(geom, "geoms", [geom]):
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords)
            edges.append(np.stack([c[:-1], c[1:]], axis=1))
    e = np.concatenate(edges)  # (E, 2, 2)
    pts = (e[:, :, None, :] + corners[None, None, :, :]).reshape(len(e), 8, 2)
    hulls = shapely.convex_hull(shapely.multipoints(pts))
    return shapely.union_all(hulls)
