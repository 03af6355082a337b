"""Small statistics for episode metrics: Wilson score intervals and error summaries."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any

import numpy as np


def z_for(confidence: float) -> float:
    """Two-sided normal quantile, e.g. 1.95996 for 0.95."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), not {confidence}")
    return NormalDist().inv_cdf(0.5 + confidence / 2.0)


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for ``k`` successes out of ``n`` (``(nan, nan)`` when ``n == 0``)."""
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return (math.nan, math.nan)
    z = z_for(confidence)
    p = k / n
    z2n = z * z / n
    centre = (p + z2n / 2.0) / (1.0 + z2n)
    half = z * math.sqrt(p * (1.0 - p) / n + z2n / (4.0 * n)) / (1.0 + z2n)
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return (lo, hi)


@dataclass(frozen=True, slots=True)
class Rate:
    """A proportion ``k/n`` with its Wilson interval."""

    k: int
    n: int
    confidence: float = 0.95

    @property
    def value(self) -> float:
        return self.k / self.n if self.n else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        return wilson(self.k, self.n, self.confidence)

    def fmt(self, digits: int = 3) -> str:
        if not self.n:
            return "—"
        lo, hi = self.interval
        return f"{self.value:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"

    def to_json(self) -> dict[str, Any]:
        lo, hi = self.interval
        return {
            "k": self.k,
            "n": self.n,
            "rate": None if not self.n else self.value,
            "lo": None if not self.n else lo,
            "hi": None if not self.n else hi,
        }


def summarize(values: Iterable[float] | np.ndarray) -> dict[str, float | int]:
    """n, mean, median, IQR, p90, p99, max of a sample (linear-interpolated quantiles)."""
    a = np.asarray(values if isinstance(values, np.ndarray) else list(values), dtype=float)
    if a.size == 0:
        nan = math.nan
        return {"n": 0, "mean": nan, "median": nan, "iqr": nan, "p90": nan, "p99": nan, "max": nan}
    q25, q50, q75, q90, q99 = np.quantile(a, [0.25, 0.5, 0.75, 0.9, 0.99])
    return {
        "n": int(a.size),
        "mean": float(a.mean()),
        "median": float(q50),
        "iqr": float(q75 - q25),
        "p90": float(q90),
        "p99": float(q99),
        "max": float(a.max()),
    }


# -- intervals for ratios, differences and resampled statistics ----------------------------------
Z95 = 1.959964


def katz_ratio(k1: int, n1: int, k2: int, n2: int) -> tuple[float, float, float]:
    """p1/p2 with the Katz log interval (inf when k2 = 0)."""
    if not (n1 and n2):
        return math.nan, math.nan, math.nan
    if k2 == 0:
        return math.inf, math.nan, math.inf
    if k1 == 0:
        return 0.0, 0.0, math.nan
    r = (k1 / n1) / (k2 / n2)
    se = math.sqrt(1 / k1 - 1 / n1 + 1 / k2 - 1 / n2)
    return r, r * math.exp(-Z95 * se), r * math.exp(Z95 * se)


def newcombe_diff(k1: int, n1: int, k2: int, n2: int) -> tuple[float, float, float]:
    """p1 − p2 with Newcombe's hybrid score interval (method 10)."""
    p1, p2 = k1 / n1, k2 / n2
    l1, u1 = wilson(k1, n1)
    l2, u2 = wilson(k2, n2)
    d = p1 - p2
    return d, d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2), d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)


def bootstrap(groups: list[np.ndarray], stat: Callable[[np.ndarray], float], reps: int = 2000,
              seed: int = 0) -> tuple[float, float, float]:
    """``stat`` of the pooled values, with a percentile interval resampling whole groups."""
    groups = [g for g in groups if len(g)]
    if not groups:
        return math.nan, math.nan, math.nan
    est = float(stat(np.concatenate(groups)))
    rng = np.random.default_rng(seed)
    m = len(groups)
    vals = np.empty(reps)
    for i in range(reps):
        vals[i] = stat(np.concatenate([groups[j] for j in rng.integers(0, m, m)]))
    lo, hi = np.percentile(vals, [2.5, 97.5])
    return est, float(lo), float(hi)


__all__ = ["Rate", "bootstrap", "katz_ratio", "newcombe_diff", "summarize", "wilson", "z_for"]
