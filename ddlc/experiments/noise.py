"""The analytic model's noise fitted to the error of *executed* actions (``ddlc calibrate-noise``).

Noise drawn per candidate is not the error the planner ends up executing: the planner picks the
argmin over 64 noisy candidates per extension, so favourable outliers are over-represented, and
the push geometry itself differs from MuJoCo's.  The paper's Fig. 4b reports the executed error
(the predicted vs the true rest pose of every executed action; mean 0.031, median 0.019, p99
0.190 m), so the noise is fitted to that: for each noise shape (``gauss``, ``t``, ``mixture``) the
sd ``sigma`` is rescaled until the executed error's quantiles match the target in the log-ratio
sense -- ``sigma <- sigma * exp(mean_k log(target_k / achieved_k))`` -- from a start at the
target median; each step runs real episodes (``ddlc.harness.plan.experiment.Runner``).  The
shape with the smallest squared log-ratio loss over the target's quantiles wins.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ddlc.analysis.stats import summarize
from ddlc.errors import DdlcError

#: The executed error the paper reports (Fig. 4b), metres.
PAPER_FIG4B: dict[str, float] = {"mean": 0.031, "median": 0.019, "p99": 0.190}
#: The quantiles a target may name (``summarize``'s keys).
QUANTILES = ("mean", "median", "p90", "p99")


def executed_errors(episodes: Iterable[Any]) -> np.ndarray:
    """|predicted - true| rest pose (m) of every executed action that logged a prediction."""
    out = [math.hypot(s.predicted_xy[0] - s.xy_after[0], s.predicted_xy[1] - s.xy_after[1])
           for ep in episodes for s in ep.steps if s.action is not None and s.predicted_xy]
    return np.asarray(out, dtype=float)


def parse_target(text: str | None) -> dict[str, float]:
    """``mean=0.031,median=0.019,p99=0.19`` -> a target (``None``/``paper``: :data:`PAPER_FIG4B`)."""
    if text is None or text.strip() in ("", "paper"):
        return dict(PAPER_FIG4B)
    out: dict[str, float] = {}
    for item in text.split(","):
        key, _, value = item.partition("=")
        key = key.strip()
        if key not in QUANTILES:
            raise DdlcError(f"--target: unknown quantile {key!r}; expected some of {', '.join(QUANTILES)} "
                            "as NAME=METRES, e.g. mean=0.031,median=0.019,p99=0.19")
        try:
            v = float(value)
        except ValueError:
            raise DdlcError(f"--target: {item.strip()!r}: expected NAME=METRES") from None
        if not v > 0:
            raise DdlcError(f"--target: {key} must be > 0, got {value.strip()}")
        out[key] = v
    if not out:
        raise DdlcError("--target: give at least one quantile, e.g. median=0.019")
    return out


def loss(achieved: Mapping[str, float], target: Mapping[str, float]) -> float:
    """Sum over the target's quantiles of the squared log ratio achieved/target."""
    total = 0.0
    for k, t in target.items():
        a = float(achieved.get(k, math.nan))
        if not a > 0:
            return math.inf
        total += math.log(a / t) ** 2
    return total


@dataclass
class Trial:
    """One evaluation: a noise sd, the executed error it gave, its loss."""

    sigma: float
    achieved: dict[str, float]
    loss: float


@dataclass
class ShapeFit:
    """The fit of one noise shape: every trial and the best one."""

    noise_model: str
    trials: list[Trial] = field(default_factory=list)

    @property
    def best(self) -> Trial:
        return min(self.trials, key=lambda t: t.loss)

    def to_json(self) -> dict[str, Any]:
        b = self.best
        return {"noise_model": self.noise_model, "noise": b.sigma, "achieved": b.achieved, "loss": b.loss,
                "trials": [{"noise": t.sigma, "achieved": t.achieved, "loss": t.loss} for t in self.trials]}


@dataclass(frozen=True)
class FitSettings:
    """Which episodes every evaluation runs (the same ones for every trial)."""

    agents: tuple[str, ...] = ("social", "realistic", "deviant")
    scenario: str = "paper-baseline"
    tasks: str | None = None
    variations: int = 2
    seed: int = 0
    interp: str = "footprint-full-path"
    max_steps: int | None = None


def executed_error_at(noise_model: str, sigma: float, s: FitSettings) -> dict[str, float]:
    """Run ``s``'s episodes with the analytic model at (``noise_model``, ``sigma``) and summarise
    the executed error."""
    from ddlc.harness.plan.experiment import RunConfig, Runner, make_specs, parse_tasks

    eps = []
    for agent in s.agents:
        cfg = RunConfig(agent=agent, scenario=s.scenario, noise=float(sigma), noise_model=noise_model,
                        seed=s.seed, interp=s.interp, max_steps=s.max_steps)
        runner = Runner(cfg)
        specs = make_specs(parse_tasks(s.tasks, runner.world, runner.scenario), s.variations)
        eps += [runner.run(spec) for spec in specs]
    errs = executed_errors(eps)
    if errs.size == 0:
        raise DdlcError("no executed action logged a prediction: give more tasks or variations")
    summary = summarize(errs)
    return {k: float(summary[k]) for k in ("n", *QUANTILES)}


def fit_shape(noise_model: str, target: Mapping[str, float], s: FitSettings, iterations: int = 5,
              tolerance: float = 0.02, on_trial: Any = None) -> ShapeFit:
    """Find the sd for one noise shape whose executed quantiles match ``target``: the root of
    ``g(sigma) = mean_k log(target_k / achieved_k)`` in ``log sigma`` -- proportional steps
    (``sigma * exp(g)``) until two trials bracket it, then bisection between the closest pair;
    at most ``iterations`` evaluations, stopping once ``|g|`` is under ``tolerance``."""
    fit = ShapeFit(noise_model)
    sigma = float(target.get("median", next(iter(target.values()))))
    seen: list[tuple[float, float]] = []  # (log sigma, g)
    for _ in range(max(1, iterations)):
        got = executed_error_at(noise_model, sigma, s)
        trial = Trial(sigma, got, loss(got, target))
        fit.trials.append(trial)
        if on_trial is not None:
            on_trial(noise_model, trial)
        g = float(np.mean([math.log(t / got[k]) for k, t in target.items() if got.get(k, 0) > 0]))
        if abs(g) < tolerance:
            break
        seen.append((math.log(sigma), g))
        below = [x for x in seen if x[1] > 0]  # achieved too small: sigma must grow
        above = [x for x in seen if x[1] < 0]
        if below and above:
            lo = max(below, key=lambda x: x[0])
            hi = min(above, key=lambda x: x[0])
            sigma = math.exp((lo[0] + hi[0]) / 2)
        else:
            sigma = sigma * math.exp(g)
    return fit


def fit_noise(target: Mapping[str, float], noise_models: Sequence[str], s: FitSettings,
              iterations: int = 5, on_trial: Any = None) -> list[ShapeFit]:
    """One :class:`ShapeFit` per noise shape, best (lowest loss) first."""
    from ddlc.harness.plan.models import NOISE_MODELS

    for m in noise_models:
        if m not in NOISE_MODELS:
            raise DdlcError(f"unknown noise model {m!r}; expected some of {', '.join(NOISE_MODELS)}")
    fits = [fit_shape(m, target, s, iterations, on_trial=on_trial) for m in noise_models]
    return sorted(fits, key=lambda f: f.best.loss)


__all__ = ["PAPER_FIG4B", "QUANTILES", "FitSettings", "ShapeFit", "Trial", "executed_error_at",
           "executed_errors", "fit_noise", "fit_shape", "loss", "parse_target"]
