"""Distances to boxes: the geometry of legal robustness margins, for the analysis and the planner.

:func:`box_distances` is the one distance of points to closed axis-aligned boxes (L∞ and
Euclidean, and the nearest points); ``ddlc.analysis.margins`` measures a logged decision's
margin with it (the distance of the perceived pose to the nearest face of the arrangement with
another verdict), and :func:`rest_margin` gives the planner the margin of a predicted rest pose
under the decision's constraint set: the Euclidean distance to the nearest rest pose inside one
of its obstacles (the forbidden regions).  A pose already inside one has margin 0.

Margin-aware pruning (``sim run --margin M``) drops candidate strokes whose predicted rest pose
has ``rest_margin < M``: a rest pose that an executed error of ``M`` (Euclidean) could move into
a forbidden region.  The cushion δ instead dilates each obstacle by the square of
half-side δ (L∞); on a box world ``rest_margin < M`` is that dilation with its corners rounded.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ddlc.errors import DdlcError


def box_distances(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """L∞ and Euclidean distance of points ``p`` to closed boxes ``[lo, hi]``, and the nearest
    points (numpy broadcasting: ``p`` ``(2,)`` against ``(F, 2)`` boxes gives ``(F,)``; ``p``
    ``(N, 1, 2)`` gives ``(N, F)``).  Bounds may be infinite."""
    q = np.clip(p, lo, hi)
    d = np.abs(q - p)
    return d.max(axis=-1), np.hypot(d[..., 0], d[..., 1]), q


def rest_margin(cs: Any, xy: np.ndarray) -> np.ndarray:
    """``(N,)``: the Euclidean distance of each rest pose (the body's centre) to the nearest pose
    inside an obstacle of ``cs`` (a forbidden region, dilated by the body's margin and the
    cushion); ``inf`` without obstacles.  The keep-in region (the grid) does not count, as the
    cushion does not erode it.  Exact for box regions (shapely's distance for other geometry);
    an interpretation with its own point tests is refused."""
    import shapely

    from ddlc.lower.cspace import as_points

    p = as_points(xy)
    if not cs._default_hooks():
        raise DdlcError(f"interpretation {cs.interpretation.name!r} has its own point tests: "
                        "margin-aware pruning needs the default ones")
    out = np.full(len(p), np.inf)
    merged = cs._obstacle_union()
    if merged is None or not len(p):
        return out
    if merged.boxes is not None:
        if len(merged.boxes):
            _, d2, _ = box_distances(p[:, None, :], merged.boxes[:, :2], merged.boxes[:, 2:])
            out = d2.min(axis=1)
        return out
    return np.asarray(shapely.distance(shapely.points(p), merged.geom), dtype=float)


__all__ = ["box_distances", "rest_margin"]
