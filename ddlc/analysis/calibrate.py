"""A calibrated cushion: split conformal prediction on the logged prediction errors.

The planner prunes on a world model's predictions; a cushion δ dilates every forbidden region by
the square ``[-δ, δ]²`` (``ddlc.lower.cspace.Region.dilate``).  If the true pose lies within L∞
distance δ of the predicted one, a prediction that clears the cushioned obstacles means the
true pose clears the raw ones.  So the *nonconformity score* of an executed action is

- ``rest``: ``‖predicted_xy − xy_after‖∞``, the error of the predicted rest pose; or
- ``path``: the larger of that and the L∞ distance from every logged true position along the
  stroke (``trace``, ``xy_after``) to the predicted straight segment ``xy_before →
  predicted_xy`` (what a full-path check sweeps).

Split conformal (Vovk et al.; Lei et al. 2018): with ``n`` calibration scores and target
coverage ``1 − α``, δ is the ``k = ⌈(n + 1)(1 − α)⌉``-th smallest score.  For a fresh,
exchangeable action ``P(score ≤ δ) ≥ 1 − α``, and (without ties) ``< 1 − α + 1/(n + 1)``.
Episodes, not actions, are the exchangeable units (actions of one episode share a run), so the
split into a calibration and a held-out half is by episode.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.analysis.stats import wilson
from ddlc.errors import DdlcError

SCORES = ("rest", "path")


# -- the conformal quantile ------------------------------------------------------------------------
def conformal_rank(n: int, coverage: float) -> int:
    """``k = ⌈(n + 1)·coverage⌉``: the rank (1-based) of the calibration score that is δ."""
    if not 0.0 < coverage < 1.0:
        raise DdlcError(f"--coverage must lie strictly between 0 and 1, got {coverage}")
    # a tiny tolerance: (n + 1) * 0.9 is 90.00000000000001 for n = 99
    return math.ceil((n + 1) * coverage - 1e-9)


def conformal_delta(scores: Sequence[float] | np.ndarray, coverage: float) -> float:
    """The split-conformal δ: the ``⌈(n + 1)·coverage⌉``-th smallest of ``scores``.

    Raises :class:`DdlcError` when there are too few scores for the target (``k > n``): no
    finite δ carries the guarantee then.
    """
    s = np.sort(np.asarray(scores, dtype=float).ravel())
    n = len(s)
    k = conformal_rank(n, coverage)
    if k > n:
        need = math.ceil(coverage / (1 - coverage) - 1e-9)
        raise DdlcError(
            f"{n} calibration error(s) are too few for coverage {coverage:g}: split conformal "
            f"needs at least {need}"
        )
    return float(s[k - 1])


def coverage_bound(n: int, coverage: float) -> tuple[float, float]:
    """The conformal guarantee on the expected coverage of δ from ``n`` scores: ``[1−α, k/(n+1)]``.

    The upper end ``k/(n+1) < 1 − α + 1/(n+1)`` holds for continuous (tie-free) scores.
    """
    k = conformal_rank(n, coverage)
    return coverage, k / (n + 1)


# -- scores from logged episodes -------------------------------------------------------------------
def linf_point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(N,)``: L∞ distance from points ``p`` to the segments ``a → b`` (all ``(N, 2)``), exact.

    ``f(s) = ‖p − a − s(b − a)‖∞`` is convex and piecewise linear in ``s ∈ [0, 1]``: its minimum
    lies at an end, where one coordinate term vanishes, or where the two terms are equal.
    """
    p, a, b = (np.asarray(x, dtype=float).reshape(-1, 2) for x in (p, a, b))
    r, d = p - a, b - a
    cands = [np.zeros(len(p)), np.ones(len(p))]
    with np.errstate(divide="ignore", invalid="ignore"):
        for num, den in (
            (r[:, 0], d[:, 0]),
            (r[:, 1], d[:, 1]),
            (r[:, 0] - r[:, 1], d[:, 0] - d[:, 1]),
            (r[:, 0] + r[:, 1], d[:, 0] + d[:, 1]),
        ):
            cands.append(np.where(den != 0, num / np.where(den != 0, den, 1.0), 0.0))
    s = np.clip(np.stack(cands, axis=1), 0.0, 1.0)  # (N, 6)
    q = a[:, None, :] + s[..., None] * d[:, None, :]
    return np.abs(p[:, None, :] - q).max(axis=2).min(axis=1)


def step_score(step: Any, score: str = "rest") -> float | None:
    """The nonconformity score of one logged step (None: no stroke or no prediction)."""
    if step.action is None or step.predicted_xy is None:
        return None
    pred = np.asarray(step.predicted_xy, dtype=float)
    after = np.asarray(step.xy_after, dtype=float)
    rest = float(np.abs(pred - after).max())
    if score == "rest":
        return rest
    if score != "path":
        raise DdlcError(f"--score must be one of {', '.join(SCORES)}, got {score!r}")
    pts = [after] + ([np.asarray(q, dtype=float) for q in step.trace] if step.trace else [])
    p = np.asarray(pts).reshape(-1, 2)
    n = len(p)
    a = np.repeat(np.asarray(step.xy_before, dtype=float).reshape(1, 2), n, axis=0)
    b = np.repeat(pred.reshape(1, 2), n, axis=0)
    return max(rest, float(linf_point_segment(p, a, b).max()))


@dataclass
class EpisodeErrors:
    """The scores of the logged episodes, one array per episode (in reading order)."""

    ids: list[str] = field(default_factory=list)
    scores: list[np.ndarray] = field(default_factory=list)
    agents: set[str] = field(default_factory=set)
    models: set[str] = field(default_factory=set)
    files: list[str] = field(default_factory=list)
    score: str = "rest"

    @property
    def n_actions(self) -> int:
        return int(sum(len(s) for s in self.scores))

    def pooled(self, idx: Iterable[int] | None = None) -> np.ndarray:
        sel = range(len(self.scores)) if idx is None else idx
        parts = [self.scores[i] for i in sel]
        return np.concatenate(parts) if parts else np.zeros(0)


def model_label(ep: Any) -> str:
    """The world model an episode planned with, e.g. ``analytic (noise 0.015)``."""
    run = ep.run
    label = run.model
    if run.noise is not None:
        shape = "" if run.noise_model in (None, "gauss") else f", {run.noise_model}"
        label += f" (noise {run.noise:g}{shape})"
    return label


def _log_files(paths: Sequence[str | os.PathLike[str]]) -> list[Path]:
    out: list[Path] = []
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            out.extend(sorted(p.rglob("*.jsonl")))
        elif p.exists():
            out.append(p)
        else:
            raise DdlcError(f"no such episode log or folder: {p}")
    if not out:
        raise DdlcError(f"no *.jsonl episode logs in {', '.join(map(str, paths))}")
    return out


def episode_errors(
    paths: Sequence[str | os.PathLike[str]],
    score: str = "rest",
    agents: Sequence[str] | None = None,
    skip_bad: bool = False,
) -> EpisodeErrors:
    """Read the logs and score every executed, predicted action, grouped by episode."""
    from ddlc.analysis.stream import EpisodeStream

    files = _log_files(paths)
    out = EpisodeErrors(files=[str(f) for f in files], score=score)
    for loc in EpisodeStream(files, skip_bad=skip_bad):
        ep = loc.episode
        if agents and ep.agent not in agents:
            continue
        s = [v for v in (step_score(st, score) for st in ep.steps) if v is not None]
        if not s:
            continue
        out.ids.append(ep.id)
        out.scores.append(np.asarray(s, dtype=float))
        out.agents.add(ep.agent)
        out.models.add(model_label(ep))
    return out


# -- calibration -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Calibration:
    """The calibrated δ and its record (what goes into the TOML's ``[calibration]`` table)."""

    delta: float
    coverage_target: float
    score: str
    n_episodes: int
    n_calibration: int  # actions in the calibration split
    rank: int  # k: δ is the k-th smallest calibration score
    bound: tuple[float, float]
    n_holdout: int  # actions in the held-out split
    holdout_coverage: float | None
    holdout_interval: tuple[float, float] | None
    holdout_fraction: float
    seed: int
    agents: tuple[str, ...]
    models: tuple[str, ...]
    sources: tuple[str, ...]

    def to_toml_table(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "method": "split conformal",
            "score": self.score,
            "coverage_target": self.coverage_target,
            "delta": self.delta,
            "quantile_rank": self.rank,
            "n_calibration": self.n_calibration,
            "expected_coverage_bound": list(self.bound),
            "n_holdout": self.n_holdout,
            "n_episodes": self.n_episodes,
            "holdout_fraction": self.holdout_fraction,
            "split_seed": self.seed,
            "agents": list(self.agents),
            "models": list(self.models),
            "sources": list(self.sources),
        }
        if self.holdout_coverage is not None and self.holdout_interval is not None:
            d["holdout_coverage"] = self.holdout_coverage
            d["holdout_coverage_ci95"] = list(self.holdout_interval)
        return d


def calibrate(
    errors: EpisodeErrors, coverage: float = 0.9, holdout: float = 0.5, seed: int = 0
) -> Calibration:
    """Split the episodes (at random, by ``seed``) into calibration and held-out parts; δ from
    the calibration part, coverage measured on the held-out part (``holdout=0``: no held-out
    split; every episode calibrates)."""
    if not 0.0 <= holdout < 1.0:
        raise DdlcError(f"--holdout must lie in [0, 1), got {holdout}")
    m = len(errors.scores)
    if m == 0:
        raise DdlcError(
            "no executed action with a logged prediction (predicted_xy) in these episodes; "
            "the oracle logs none"
        )
    order = np.random.default_rng(seed).permutation(m)
    n_hold = int(round(holdout * m)) if m > 1 else 0
    cal_idx, hold_idx = order[n_hold:], order[:n_hold]
    cal = errors.pooled(cal_idx)
    delta = conformal_delta(cal, coverage)
    hold = errors.pooled(hold_idx)
    cov = ci = None
    if len(hold):
        k = int((hold <= delta).sum())
        cov = k / len(hold)
        ci = wilson(k, len(hold))
    return Calibration(
        delta=round(delta, 6),
        coverage_target=coverage,
        score=errors.score,
        n_episodes=m,
        n_calibration=len(cal),
        rank=conformal_rank(len(cal), coverage),
        bound=coverage_bound(len(cal), coverage),
        n_holdout=len(hold),
        holdout_coverage=None if cov is None else round(cov, 6),
        holdout_interval=None if ci is None else (round(ci[0], 6), round(ci[1], 6)),
        holdout_fraction=holdout,
        seed=seed,
        agents=tuple(sorted(errors.agents)),
        models=tuple(sorted(errors.models)),
        sources=tuple(errors.files),
    )


def check_coverage(errors: EpisodeErrors, delta: float, coverage: float, n_cal: int) -> dict[str, Any]:
    """Coverage of ``delta`` on (fresh) episodes: the fraction of actions with score ≤ δ, its
    Wilson 95% interval, whether that interval reaches the guaranteed ``1 − α`` (``consistent``)
    and whether it also reaches down to the upper bound ``k/(n+1)`` (``tight``).  Actions of one
    episode are correlated, so coverage above the upper bound (conservative) is common."""
    s = errors.pooled()
    if not len(s):
        raise DdlcError("no executed action with a logged prediction in the fresh episodes")
    k = int((s <= delta).sum())
    lo, hi = wilson(k, len(s))
    b_lo, b_hi = coverage_bound(n_cal, coverage)
    return {
        "n": len(s),
        "covered": k,
        "coverage": k / len(s),
        "ci95": (lo, hi),
        "bound": (b_lo, b_hi),
        "consistent": bool(hi >= b_lo),
        "tight": bool(lo <= b_hi),
    }


# -- the interpretation file -----------------------------------------------------------------------
def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def interpretation_toml(base: Any, cal: Calibration, name: str | None = None, body: str | None = None) -> str:
    """The TOML text of the calibrated interpretation: ``base`` with ``cushion = δ``."""
    body = body or base.body
    nm = name or f"{body}-{base.timing.replace('_', '-')}-conformal{round(100 * cal.coverage_target):d}"
    desc = (
        f"{base.name} with body {body} and a cushion calibrated by split conformal prediction: "
        f"coverage >= {cal.coverage_target:g} of the {cal.score} prediction error (L-inf)"
    )
    lines = [
        f"# Calibrated by `ddlc calibrate` from {cal.n_episodes} episodes ({', '.join(cal.models)}).",
        "[interpretation]",
        f"name = {_toml_value(nm)}",
        f"description = {_toml_value(desc)}",
        f"body = {_toml_value(body)}",
        f"timing = {_toml_value(base.timing)}",
        f"cushion = {_toml_value(cal.delta)}",
        "",
        "[calibration]",
    ]
    lines += [f"{k} = {_toml_value(v)}" for k, v in cal.to_toml_table().items()]
    return "\n".join(lines) + "\n"


def read_calibration(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The ``[calibration]`` record of a calibrated interpretation file."""
    from ddlc.resources import read_toml

    data = read_toml(path, "calibrated interpretation")
    rec = data.get("calibration")
    if not isinstance(rec, dict) or "delta" not in rec or "n_calibration" not in rec:
        raise DdlcError("no [calibration] table with delta and n_calibration", where=str(path))
    return rec
