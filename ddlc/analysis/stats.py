"""Small statistics for episode metrics: Wilson score intervals and error summaries."""

from __future__ import annotations

import math
from collections.abc import Iterable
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


__all__ = ["Rate", "summarize", "wilson", "z_for"]
