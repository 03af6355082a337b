"""The analytic point-pusher model fitted to a dataset's strokes (any embodiment).

``ddlc.harness.plan.models.push_box`` moves the cube by the part of a stroke past the point where
a pusher of radius ``pusher_radius`` meets the cube's square, and blocks a stroke that starts
within ``pusher_radius + clearance`` of it.  :func:`fit_push_model` picks the radius that
predicts a dataset's rest poses best (least mean error over a grid of radii) and the noise sd
of the isotropic Gaussian with the same mean squared error, ``sqrt(mean(e^2) / 2)`` -- the two
numbers ``AnalyticPushModel(pusher_radius=..., noise=...)`` takes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ddlc.errors import DdlcError
from ddlc.harness.plan.models import push_box


@dataclass(frozen=True)
class PushFit:
    """The fitted radius and noise, and the per-stroke error at that radius (m)."""

    pusher_radius: float
    noise: float
    clearance: float
    errors: np.ndarray
    radii: np.ndarray  # the grid searched
    mean_errors: np.ndarray  # the mean error at each radius


def push_errors(cube_xy: np.ndarray, actions: np.ndarray, next_xy: np.ndarray, half_size: float,
                pusher_radius: float, clearance: float = 0.0) -> np.ndarray:
    """``|push_box(cube, stroke) - true rest pose|`` per stroke (N,)."""
    pred = np.empty_like(next_xy)
    for i in range(len(actions)):  # push_box takes one centre for many strokes
        pred[i] = push_box(cube_xy[i], actions[i][None, :], half_size, pusher_radius, clearance)[0][0]
    return np.linalg.norm(pred - next_xy, axis=1)


def fit_push_model(dataset: Any, half_size: float, clearance: float = 0.0,
                   radii: np.ndarray | None = None) -> PushFit:
    """Fit ``pusher_radius`` and ``noise`` to ``dataset`` (``ddlc.harness.sim.load_dataset``)."""
    tr = dataset.transitions()
    if not tr or len(tr["action"]) == 0:
        raise DdlcError("the dataset has no strokes to fit the push model to")
    grid = np.linspace(0.0, 0.05, 51) if radii is None else np.asarray(radii, dtype=float)
    means = np.array([
        push_errors(tr["cube_xy"], tr["action"], tr["next_cube_xy"], half_size, r, clearance).mean()
        for r in grid
    ])
    best = float(grid[int(np.argmin(means))])
    err = push_errors(tr["cube_xy"], tr["action"], tr["next_cube_xy"], half_size, best, clearance)
    return PushFit(pusher_radius=best, noise=math.sqrt(float(np.mean(err**2)) / 2), clearance=clearance,
                   errors=err, radii=grid, mean_errors=means)
