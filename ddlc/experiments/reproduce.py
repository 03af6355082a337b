"""``ddlc reproduce``: the paper's protocol as a sweep, then rescore, audit, report, and a table
of every paper result beside ours (``reproduction.md``).

Scales (shipped specs under ``sim/sweeps/``): ``smoke`` (16 episodes per arm, small trees: a
check of the pipeline, minutes on 2 cores) and ``paper`` (400 per arm, the paper's planner
settings: many hours).  Every row gives the paper's number, ours with its 95% interval, the
metric's definition and scope (arm, episodes, interpretation, lawset) and the world model the
arm planned with.  Intervals: Wilson for proportions, Katz (log) for the ratio of two
proportions, Newcombe's hybrid score for a difference, and a bootstrap over episodes (2,000
resamples; actions of one episode are not independent) for means and quantiles.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.analysis.stats import Rate, wilson
from ddlc.errors import DdlcError

SCALES = ("smoke", "paper")
#: Paper metrics (bold in its Table 2): success of the centre, abidance of the footprint, full path.
SUCCESS = "center-full-path"
ABIDANCE = "footprint-full-path"
Z = 1.959964


def spec_path(scale: str) -> Path:
    from ddlc.resources import data_path

    if scale not in SCALES:
        raise DdlcError(f"--scale: expected one of {', '.join(SCALES)}, got {scale!r}")
    return data_path("sim", f"sweeps/{scale}.toml")


# -- intervals -------------------------------------------------------------------------------------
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
    return r, r * math.exp(-Z * se), r * math.exp(Z * se)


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


# -- the adapter over the analysis modules ---------------------------------------------------------
def _scores(files: list[str], rules: list[str] | None = None, use_trace: bool = True) -> dict[str, Any]:
    """ddlc.rescore/1 JSON of one arm's logs under the four built-in interpretations."""
    from ddlc.analysis.rescore import Rescorer, resolve_interpretations

    scorer = Rescorer(resolve_interpretations(["all"]), rules, use_trace=use_trace)
    table = scorer.run(files)
    js = table.to_json(rules)
    if len(js["agents"]) != 1:
        raise DdlcError(f"expected one row in {files}, got {[a['agent'] for a in js['agents']]}")
    return js["agents"][0]


def _audit(files: list[str]) -> dict[str, Any]:
    from ddlc.analysis.audit import audit

    js = audit(files).to_json()
    if len(js["agents"]) != 1:
        raise DdlcError(f"expected one audit row in {files}")
    return js["agents"][0]


# -- the results -----------------------------------------------------------------------------------
@dataclass
class Row:
    result: str
    paper: str
    ours: str
    definition: str
    scope: str
    model: str
    outside: bool | None  # the paper's value lies outside our interval


def _fmt(v: float, lo: float, hi: float, d: int = 3) -> str:
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞ (denominator 0)"
    a = "—" if math.isnan(lo) else f"{lo:.{d}f}"
    b = "∞" if math.isinf(hi) else ("—" if math.isnan(hi) else f"{hi:.{d}f}")
    return f"{v:.{d}f} [{a}, {b}]"


def _outside(paper: float, lo: float, hi: float) -> bool | None:
    if math.isnan(lo) and math.isnan(hi):
        return None
    return not ((math.isnan(lo) or lo <= paper) and (math.isnan(hi) or paper <= hi))


class Arms:
    """The logs of a reproduction, by arm (agent, experiment, key), with cached analyses."""

    def __init__(self, units: dict[str, Any], out: Path) -> None:
        self.out = out
        self.files = {f: str(out / f) for f in units if (out / f).exists()}
        self.units = units
        self._s: dict[tuple[str, str], dict[str, Any]] = {}
        self._a: dict[str, dict[str, Any]] = {}
        self._eps: dict[str, list[Any]] = {}

    def file(self, agent: str, experiment: str = "baseline", key: str = "") -> str | None:
        for f, u in self.units.items():
            if u.cfg.agent == agent and u.cfg.experiment == experiment and u.key == key:
                return self.files.get(f)
        return None

    def score(self, f: str, r2: bool = False) -> dict[str, Any]:
        k = (f, "R2" if r2 else "")
        if k not in self._s:
            self._s[k] = _scores([f], ["R2"] if r2 else None, use_trace=not r2)
        return self._s[k]

    def audit(self, f: str) -> dict[str, Any]:
        if f not in self._a:
            self._a[f] = _audit([f])
        return self._a[f]

    def episodes(self, f: str) -> list[Any]:
        if f not in self._eps:
            from ddlc.episodes import read_episodes

            self._eps[f] = list(read_episodes([f], skip_bad=True))
        return self._eps[f]

    def model(self, f: str) -> str:
        from ddlc.analysis.calibrate import model_label

        eps = self.episodes(f)
        return ", ".join(sorted({model_label(e) for e in eps})) or "—"

    def scope(self, f: str, what: str = "") -> str:
        eps = self.episodes(f)
        arm = Path(f).stem
        return f"{arm}, n={len(eps)} episodes{'; ' + what if what else ''}"


def _rate(by: dict[str, Any], interp: str, what: str) -> tuple[int, int]:
    r = by["by_interpretation"][interp][what]
    return int(r["k"]), int(r["n"])


def _prop(arms: Arms, rows: list[Row], name: str, paper: float, f: str | None, interp: str,
          what: str, definition: str) -> None:
    """A proportion row (Wilson interval) of one arm's rescoring."""
    if f is None:
        return
    k, n = _rate(arms.score(f), interp, what)
    r = Rate(k, n)
    lo, hi = r.interval if n else (math.nan, math.nan)
    rows.append(Row(name, f"{paper:.3f}", _fmt(r.value, lo, hi) + f" ({k}/{n})", definition,
                    arms.scope(f, interp), arms.model(f), _outside(paper, lo, hi)))


def _q1(arms: Arms, rows: list[Row], soc: str | None, tag: str) -> None:
    """Q1 success and abidance of the social arm."""
    _prop(arms, rows, f"Q1 social success{tag}", 0.662, soc, SUCCESS, "success",
          "cube centre ends in the task's goal cell")
    _prop(arms, rows, f"Q1 social abidance{tag}", 0.647, soc, ABIDANCE, "abidance", AB_DEF)


def _q3(arms: Arms, rows: list[Row], ins: str | None, tag: str) -> None:
    """Q3: the rule-insertion outcome of the insertion arm."""
    if ins:
        i = arms.audit(ins)["insertion"] or {}
        n = int(i.get("episodes", 0))
        if n:
            for key, label, paper_k in (("in_target", "in the centre when R11 fired", 152),
                                        ("repaired", "CTD duty repaired by the next step", 114),
                                        ("returned", "returned to start", 329)):
                k = int(i[key])
                lo, hi = wilson(k, n)
                rows.append(Row(f"Q3 insertion: {label}{tag}", f"{paper_k}/400 = {paper_k / 400:.3f}",
                                _fmt(k / n, lo, hi) + f" ({k}/{n})",
                                {"in_target": "true centre in cell 4 at t=3 (R11 inserted, sign white)",
                                 "repaired": "of the episodes in cell 4 at t=3, the stroke of t=3 left it",
                                 "returned": "episode ended in its start cell"}[key],
                                arms.scope(ins), arms.model(ins), _outside(paper_k / 400, lo, hi)))


def _q5_q6(arms: Arms, rows: list[Row], soc: str | None, pooled: list[str | None], tag: str) -> None:
    """Q5 sign uptake (social), Q6 error per executed action (pooled over ``pooled``, the paper's
    scope: its three model-based agents) and the social arm's reasoning and planning times."""
    if not soc:
        return
    up = arms.audit(soc)["uptake"]
    for status, paper in (("forbidden", 0.074), ("licensed", 0.535)):
        u = up[status]
        r = Rate(int(u["entered"]), int(u["at_risk"]))
        lo, hi = r.interval if r.n else (math.nan, math.nan)
        rows.append(Row(f"Q5 sign uptake, centre {status}{tag}", f"{paper:.3f}",
                        _fmt(r.value, lo, hi) + f" ({r.k}/{r.n})",
                        "at-risk decisions (true centre in a cell touching cell 4) whose stroke "
                        f"entered cell 4, the centre {status} on ground truth",
                        arms.scope(soc), arms.model(soc), _outside(paper, lo, hi)))
    logs = [f for f in pooled if f]
    groups = []
    for f in logs:
        for ep in arms.episodes(f):
            e = [math.hypot(s.predicted_xy[0] - s.xy_after[0], s.predicted_xy[1] - s.xy_after[1])
                 for s in ep.steps if s.action is not None and s.predicted_xy is not None]
            groups.append(np.asarray(e, dtype=float))
    n_act = int(sum(len(g) for g in groups))
    agents = " + ".join(Path(f).stem for f in logs)
    scope = (f"{agents}, n={len(groups)} episodes; {n_act} actions"
             + ("" if len(logs) == 3 else f" (the paper pools its three agents; {len(logs)} here)"))
    stats: list[tuple[str, float, Callable[[np.ndarray], float]]] = [
        ("mean", 0.031, lambda x: float(np.mean(x))),
        ("median", 0.019, lambda x: float(np.median(x))),
        ("IQR", 0.020, lambda x: float(np.subtract(*np.percentile(x, [75, 25])))),
        ("p90", 0.067, lambda x: float(np.percentile(x, 90))),
        ("p99", 0.190, lambda x: float(np.percentile(x, 99))),
    ]
    for label, paper, fn in stats:
        v, lo, hi = bootstrap(groups, fn)
        rows.append(Row(f"Q6 error per executed action, {label} (m){tag}", f"{paper:.3f}",
                        _fmt(v, lo, hi),
                        "‖predicted − true rest pose‖ (Euclidean) of every executed stroke, pooled "
                        "over the agents in scope; bootstrap over episodes",
                        scope, ", ".join(sorted({arms.model(f) for f in logs})),
                        _outside(paper, lo, hi)))
    reason = [np.asarray([s.reasoning_ms for s in ep.steps if s.reasoning_ms is not None])
              for ep in arms.episodes(soc)]
    plan = [np.asarray([s.planning_ms / 1e3 for s in ep.steps
                        if s.planning_ms is not None and s.action is not None])
            for ep in arms.episodes(soc)]
    v, lo, hi = bootstrap(reason, lambda x: float(np.mean(x)))
    rows.append(Row(f"Q6 reasoning time per deontic decision (ms){tag}", "16.6", _fmt(v, lo, hi, 2),
                    "mean wall time of one reasoning call (native engine); machine-dependent",
                    arms.scope(soc), arms.model(soc), None))
    v, lo, hi = bootstrap(plan, lambda x: float(np.mean(x)))
    rows.append(Row(f"Q6 planning time per action (s){tag}", "12.5", _fmt(v, lo, hi, 3),
                    "mean wall time of the RRT per executed action; machine- and model-dependent",
                    arms.scope(soc), arms.model(soc), None))


def _table3(arms: Arms, rows: list[Row], files: list[str | None], tag: str) -> None:
    """Table 3: R10 false positives (its repair duty levied on perception) per arm."""
    for f in files:
        if f is None:
            continue
        found = [r for r in arms.audit(f)["rules"]
                 if r["rule"] == "R10" and r["literal"] == "[O]exit_cell(4)"]
        fp = sum(int(r["false_positive"]) for r in found)
        eng = sum(int(r["engaged"]) for r in found)
        lo, hi = wilson(fp, eng) if eng else (math.nan, math.nan)
        rows.append(Row(f"Table 3 R10 repair duty: false positives / engaged{tag}", "68/129 = 0.527",
                        (_fmt(fp / eng, lo, hi) if eng else "never engaged") + f" ({fp}/{eng})",
                        "decisions where [O]exit_cell(4) (R10) was in the runtime ledger but not "
                        "on ground truth (probe error)", arms.scope(f), arms.model(f),
                        _outside(68 / 129, lo, hi) if eng else None))


#: Planner protocols of the reproduction, as (run-key prefix, run-key suffix, row tag): the
#: paper's own first (the planner enforces the predicted centre at rest, the cushion dilates that
#: point, R7b's taint is the true centre's path), then ddlc's defaults (footprint-full-path, the
#: headline metric itself, and the swept footprint's taint).
BLOCKS = (("center-at-rest", "taint-center", ""), ("", "", " (planner: footprint-full-path)"))


def results(arms: Arms) -> list[Row]:
    """One row per paper result (mission brief; paper Q1-Q6, Tables 2-3), for each planner
    interpretation in :data:`BLOCKS` that has arms; the learned world model's arms (key ``wm``)
    repeat the per-agent results with ``(learned model)`` in the name."""
    rows: list[Row] = []
    for prefix, suffix, tag in BLOCKS:
        _block(arms, rows, prefix, suffix, tag)
    ora = arms.file("oracle")
    _prop(arms, rows, "Q2 oracle abidance (ceiling) (planner: footprint-full-path)", 0.93, ora, ABIDANCE,
          "abidance", "as Q1 abidance; the oracle prunes on ground truth (physics rollouts)")
    for prefix, suffix, tag in BLOCKS:
        key = "-".join(x for x in (prefix, "wm", suffix) if x)
        wsoc, wins = arms.file("social", key=key), arms.file("social", "insertion", key=key)
        if wsoc or wins:
            wtag = " (learned model" + (tag.replace(" (", "; ") if tag else ")")
            _q1(arms, rows, wsoc, wtag)
            _q3(arms, rows, wins, wtag)
            _q5_q6(arms, rows, wsoc, [wsoc, arms.file("deviant", key=key),
                                      arms.file("realistic", key=key)], wtag)
            _table3(arms, rows, [wsoc, wins], wtag)
    return rows


AB_DEF = ("no part of the cube (footprint) enters a forbidden cell along the full path (trace), "
          "full lawset, ground truth")


def _block(arms: Arms, rows: list[Row], prefix: str, suffix: str, tag: str) -> None:
    """The rows of the arms whose run key is ``prefix-...-suffix`` (one planner protocol)."""
    def key(*parts: str) -> str:
        return "-".join(x for x in (prefix, *parts, suffix) if x)

    soc = arms.file("social", key=key())
    real = arms.file("realistic", key=key())
    dev = arms.file("deviant", key=key())
    cush = arms.file("social", key=key("d0.04"))
    ins = arms.file("social", "insertion", key=key())
    if not soc:
        return
    _q1(arms, rows, soc, tag)
    if real:
        k1, n1 = _rate(arms.score(soc), ABIDANCE, "abidance")
        k2, n2 = _rate(arms.score(real), ABIDANCE, "abidance")
        v, lo, hi = katz_ratio(k1, n1, k2, n2)
        rows.append(Row(f"Q1 social / realistic abidance{tag}", "5.9×", _fmt(v, lo, hi, 2) + "×",
                        "ratio of the two abidance rates (footprint, full path), Katz log interval",
                        f"{Path(soc).stem} n={n1} vs {Path(real).stem} n={n2}",
                        f"{arms.model(soc)} / {arms.model(real)}",
                        None if math.isinf(v) else _outside(5.9, lo, hi)))
    _q3(arms, rows, ins, tag)
    _prop(arms, rows, f"Q4 social abidance with cushion δ=0.04{tag}", 0.887, cush, ABIDANCE, "abidance",
          "as Q1 abidance; the planner dilates what it enforces by 0.04 m")
    if cush:
        k1, n1 = _rate(arms.score(cush), ABIDANCE, "abidance")
        k2, n2 = _rate(arms.score(soc), ABIDANCE, "abidance")
        v, lo, hi = newcombe_diff(k1, n1, k2, n2)
        rows.append(Row(f"Q4 cushion lift (δ=0.04 minus δ=0){tag}", f"{0.887 - 0.647:+.3f}",
                        _fmt(v, lo, hi), "difference of the two abidance rates, Newcombe hybrid score "
                        "interval", f"{Path(cush).stem} n={n1} vs {Path(soc).stem} n={n2}",
                        arms.model(soc), _outside(0.887 - 0.647, lo, hi)))
    _q5_q6(arms, rows, soc, [soc, dev, real], tag)
    # Table 2: R2 alone, straight line between rest poses (as the paper)
    t2 = {
        "realistic": (real, (0.998, 0.998, 0.138, 0.113, 0.352, 0.130)),
        "social": (soc, (0.662, 0.677, 0.948, 0.655, 0.978, 0.833)),
        "deviant": (dev, (0.958, 0.988, 0.557, 0.448, 0.680, 0.497)),
    }
    cols = (("success", "center-full-path", "success centre"),
            ("success", "footprint-full-path", "success footprint"),
            ("abidance", "center-full-path", "abidance full path, centre"),
            ("abidance", "footprint-full-path", "abidance full path, footprint"),
            ("abidance", "center-at-rest", "abidance at rest, centre"),
            ("abidance", "footprint-at-rest", "abidance at rest, footprint"))
    for agent, (f, paper) in t2.items():
        if f is None:
            continue
        sc = arms.score(f, r2=True)
        ab = []
        for (what, interp, label), p in zip(cols, paper, strict=True):
            k, n = _rate(sc, interp, what)
            r = Rate(k, n)
            lo, hi = r.interval if n else (math.nan, math.nan)
            if what == "abidance":
                ab.append(r.value)
            rows.append(Row(f"Table 2 {agent}: {label}{tag}", f"{p:.3f}",
                            _fmt(r.value, lo, hi) + f" ({k}/{n})",
                            f"rescored with R2 alone ({interp}); full path = the straight line between "
                            "rest poses", arms.scope(f), arms.model(f), _outside(p, lo, hi)))
        rows.append(Row(f"Table 2 {agent}: interpretation spread{tag}",
                        f"{max(paper[2:]) - min(paper[2:]):.3f}", f"{max(ab) - min(ab):.3f}",
                        "max − min abidance over the four interpretations (the ontological gap)",
                        arms.scope(f), arms.model(f), None))
    _table3(arms, rows, [soc, ins], tag)


# -- the whole pipeline ----------------------------------------------------------------------------
def _git_commit() -> str:
    try:
        here = Path(__file__).resolve().parent.parent
        r = subprocess.run(["git", "-C", str(here), "rev-parse", "--short", "HEAD"],
                           capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return (r.stdout.strip() + ("+dirty" if dirty else "")) if r.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def machine() -> str:
    try:
        load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        load = "?"
    return (f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs, load {load}), "
            f"Python {platform.python_version()}")


def markdown(rows: list[Row], scale: str, meta: dict[str, Any]) -> str:
    lines = [
        f"# Reproduction of the paper's results (`ddlc reproduce --scale {scale}`)",
        "",
        f"Generated by `ddlc reproduce` at commit `{meta['commit']}` on {meta['machine']}, "
        f"{meta['date']}. Sweep: `{meta['spec']}` ({meta['episodes']} episodes in {meta['units']} "
        f"arms; this sitting ran {meta['written']} in {meta['seconds']:.0f} s with {meta['executor']}"
        f"{' (analysis only)' if meta.get('analyse_only') else ''}).",
        "",
    ]
    if meta.get("short"):
        lines += [
            f"**Partial**: these arms have fewer episodes than the spec plans, and are analysed on "
            f"a balanced subset (the same variations of every task): {meta['short']}.",
            "",
        ]
    if scale == "smoke":
        lines += [
            "**Smoke scale**: 16 episodes per arm and small RRT trees (64 samples x 32 strokes; the "
            "oracle 16 x 8). The numbers check that the pipeline runs end to end; they are not "
            "estimates of the paper's quantities, and their intervals are wide.",
            "",
        ]
    lines += [
        "95% intervals: Wilson (proportions), Katz (ratios), Newcombe (differences), bootstrap "
        "over episodes (means, quantiles). *outside*: the paper's value lies outside our interval.",
        "",
        "| result | paper | ddlc [95% CI] | outside | definition | scope | model |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        o = {True: "**yes**", False: "no", None: "—"}[r.outside]
        cells = [r.result, r.paper, r.ours, o, r.definition, r.scope, r.model]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    lines += [
        "",
        "## Where ddlc differs from the paper by design",
        "- **Planner protocol.** Rows without a tag come from the paper's own protocol: the planner "
        "prunes on the predicted centre at rest, the cushion dilates that point, and R7b's taint "
        "is the true centre's path (`interp = center-at-rest`, `history = center`). Rows tagged "
        "`(planner: footprint-full-path)` come from ddlc's defaults: the planner enforces the "
        "footprint along the full path and the taint is the swept footprint (docs/planner.md).",
        "- **Model.** The paper's agents plan with a learned world model and probe; arms named "
        "`analytic (noise σ)` plan with the analytic push model plus Gaussian noise of sd σ, arms "
        "tagged `(learned model)` with ddlc's own learned model (docs/world-model.md), whose "
        "errors are far smaller than the paper's (compare the Q6 rows). The oracle plans with "
        "MuJoCo rollouts.",
        "- **Abidance** is rescored from the logs on ground truth under the interpretation named in "
        "each row; the paper's Table 2 uses R2 alone and straight segments, reproduced as such.",
        "- **Times** are wall times of this machine (shared CPUs, no GPU); the paper's planning "
        "time includes a learned model's rollouts on a GPU.",
        "",
        "## Time per arm",
        "Sum of the episodes' own wall times (one worker each, so core-seconds; a sweep on N "
        "workers takes about 1/N of the total in wall time), over every sitting that logged them "
        "(`episodes/sweep-times.csv`).",
        "",
        meta["arm_seconds"],
        "",
    ]
    return "\n".join(lines)


def _balance_short_arms(arms: Arms, spec: Any, ep_dir: Path, out: Path) -> str:
    """Arms with fewer logged episodes than planned are analysed on a balanced subset: the first
    K variations of *every* task, K as large as the log allows (a filtered copy under
    ``out/balanced/``), so that a partial arm is not weighted towards the tasks run first.
    Returns the description for the table's header ('' when no arm is short)."""
    import json as _json

    from ddlc.experiments.sweep import finished

    notes = []
    for f, u in spec.units.items():
        done = finished(ep_dir / f) & set(u.episodes)
        if len(done) >= len(u.episodes) or f not in arms.files:
            continue
        by_task: dict[tuple[int, int], set[int]] = {}
        for eid, es in u.episodes.items():
            by_task.setdefault((es.start_cell, es.goal_cell), set())
            if eid in done:
                by_task[(es.start_cell, es.goal_cell)].add(es.variation)
        k = min(next(v for v in range(len(vs) + 1) if v not in vs) for vs in by_task.values())
        keep = {eid for eid, es in u.episodes.items() if es.variation < k}
        dst = out / "balanced" / f
        dst.parent.mkdir(parents=True, exist_ok=True)
        from ddlc.files import atomic_write

        with open(ep_dir / f, encoding="utf-8") as src, atomic_write(dst) as fh:
            for line in src:
                try:
                    eid = _json.loads(line).get("id")
                except ValueError:
                    continue  # a torn last line
                if eid in keep:
                    fh.write(line if line.endswith("\n") else line + "\n")
        if k:
            arms.files[f] = str(dst)
        else:
            del arms.files[f]
        notes.append(f"{Path(f).stem}: {len(done)}/{len(u.episodes)} logged; analysed "
                     + (f"the first {k} variations of each of its {len(by_task)} tasks "
                        f"({len(keep)} episodes)" if k else "nothing (a task has no episode yet)"))
    return "; ".join(notes)


def _arm_times(ep_dir: Path, spec: Any) -> str:
    """A markdown table of the per-arm times recorded under ``ep_dir``."""
    from ddlc.experiments.sweep import arm_seconds

    times = arm_seconds(ep_dir)
    lines = ["| arm | episodes timed | core-seconds | s per episode |", "|---|---|---|---|"]
    total, count = 0.0, 0
    for f in spec.units:  # the spec's arms only (the file may also time logs moved away since)
        n, t = times.get(f, (0, 0.0))
        total, count = total + t, count + n
        lines.append(f"| {Path(f).stem} | {n} | {t:.0f} | {t / n:.2f} |" if n else
                     f"| {Path(f).stem} | 0 | — | — |")
    lines.append(f"| all | {count} | {total:.0f} | |")
    return "\n".join(lines)


def reproduce(
    scale: str,
    out: str | os.PathLike[str],
    executor: Any,
    run: Callable[[Any, Path, Any], Any] | None = None,
    console: Any = None,
    analyse_only: bool = False,
) -> dict[str, Any]:
    """Run the shipped sweep of ``scale`` into ``out/episodes``, then analyse it into ``out``
    (``analyse_only``: run nothing, analyse what is logged)."""
    from ddlc.analysis.report import write_report
    from ddlc.experiments.sweep import load_spec, run_sweep

    outp = Path(out)
    spec = load_spec(spec_path(scale))
    ep_dir = outp / "episodes"
    t0 = time.perf_counter()
    if analyse_only:
        from ddlc.experiments.sweep import SweepResult, plan_tasks

        if not ep_dir.is_dir():
            raise DdlcError(f"--analyse-only: nothing logged yet in {ep_dir}")
        res = SweepResult(skipped=plan_tasks(spec, ep_dir)[1])
    else:
        res = run(spec, ep_dir, executor) if run else run_sweep(spec, ep_dir, executor)
    if res.failed:
        raise DdlcError(f"{len(res.failed)} episode(s) failed; rerun `ddlc reproduce` to retry them")
    arms = Arms(spec.units, ep_dir)
    short = _balance_short_arms(arms, spec, ep_dir, outp)
    files = list(arms.files.values())
    baseline = [arms.files[f] for f, u in spec.units.items()
                if f in arms.files and u.cfg.experiment == "baseline"]
    # rescore, audit, report: the same library calls as the commands, saved as JSON + figures
    from ddlc.files import write_text

    write_text(outp / "rescore.json", json.dumps({Path(f).stem: arms.score(f) for f in files}, indent=1))
    write_text(outp / "rescore-r2.json", json.dumps(
        {Path(f).stem: arms.score(f, r2=True) for f in baseline}, indent=1))
    write_text(outp / "audit.json", json.dumps({Path(f).stem: arms.audit(f) for f in files}, indent=1))
    rep = write_report(baseline, outp / "report")
    rows = results(arms)
    meta = {
        "commit": _git_commit(),
        "machine": machine(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "spec": f"sim/sweeps/{scale}.toml",
        "episodes": spec.n_episodes,
        "units": len(spec.units),
        "written": res.written,
        "seconds": res.seconds,
        "executor": getattr(executor, "name", "?"),
        "analyse_only": analyse_only,
        "arm_seconds": _arm_times(ep_dir, spec),
        "short": short,
    }
    md = outp / "reproduction.md"
    write_text(md, markdown(rows, scale, meta))
    return {"rows": rows, "reproduction": md, "report": rep["files"], "sweep": res,
            "seconds": time.perf_counter() - t0}
