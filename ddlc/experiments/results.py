"""The paper's results beside ddlc's: one :class:`Row` per number the paper reports, labelled
with the paper's own question, table and figure, each with its 95% interval, definition and
scope (arm, episodes, interpretation, lawset scope) and the world model the arm planned with.

Arms are found by what they are (agent, experiment and the run's settings: see
:meth:`Arms.find`), never by parsing a log name.  Intervals: Wilson for proportions, Katz (log)
for ratios of two proportions, Newcombe's hybrid score for differences, and a bootstrap over
episodes (2,000 resamples; the actions of one episode are not independent) for means and
quantiles (:mod:`ddlc.analysis.stats`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ddlc.analysis.stats import Rate, bootstrap, katz_ratio, newcombe_diff
from ddlc.errors import DdlcError
from ddlc.experiments import paper as P

#: The run settings an arm is identified by (beside agent and experiment); a setting a caller
#: does not name must have its default value.
ARM_FIELDS = ("interp", "history", "cushion", "model", "noise", "noise_model", "perception_noise", "wm",
              "seed", "world", "lawset", "lam", "embodiment")


class _Any:
    """A setting :meth:`Arms.find` accepts at any value but the default (the spec holds it)."""

    def __repr__(self) -> str:
        return "ANY"


ANY: Any = _Any()


@dataclass
class Row:
    result: str
    paper: str
    ours: str
    definition: str
    scope: str
    model: str
    outside: bool | None  # the paper's value lies outside our interval (None: not comparable)


def fmt(v: float, lo: float, hi: float, d: int = 3) -> str:
    """``v [lo, hi]`` with ``d`` decimals; dashes for what is undefined."""
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞ (denominator 0)"
    a = "—" if math.isnan(lo) else f"{lo:.{d}f}"
    b = "∞" if math.isinf(hi) else ("—" if math.isnan(hi) else f"{hi:.{d}f}")
    return f"{v:.{d}f} [{a}, {b}]"


def outside(paper: float, lo: float, hi: float) -> bool | None:
    if math.isnan(lo) and math.isnan(hi):
        return None
    return not ((math.isnan(lo) or lo <= paper) and (math.isnan(hi) or paper <= hi))


def _norm(name: str, v: Any) -> Any:
    if name == "cushion":
        return float(v or 0.0)
    return v


def _matches(name: str, value: Any, want: Any, default: Any) -> bool:
    if want is ANY:
        return _norm(name, value) != _norm(name, default)
    return _norm(name, value) == _norm(name, want)


class Arms:
    """The logs of a reproduction (``units``: the sweep's units by log file; ``files``: the log
    file -> the path to analyse), with cached rescoring and audits."""

    def __init__(self, units: dict[str, Any], files: dict[str, str]) -> None:
        self.units = units
        self.files = files
        self._s: dict[tuple[str, bool], dict[str, Any]] = {}
        self._a: dict[str, dict[str, Any]] = {}
        self._eps: dict[str, list[Any]] = {}

    def find(self, agent: str, experiment: str = "baseline", **want: Any) -> str | None:
        """The log of the arm of ``agent`` on ``experiment`` whose settings are ``want`` (and the
        defaults for every other setting of :data:`ARM_FIELDS`); None when the spec has none."""
        for f, u in self.units.items():
            cfg = u.cfg
            if cfg.agent != agent or cfg.experiment != experiment or f not in self.files:
                continue
            defaults = {fl.name: fl.default for fl in dataclasses.fields(cfg)}
            if all(_matches(k, getattr(cfg, k), want.get(k, defaults.get(k)), defaults.get(k))
                   for k in ARM_FIELDS if k in defaults):
                return self.files[f]
        return None

    def score(self, f: str, r2: bool = False) -> dict[str, Any]:
        """The ``ddlc.rescore/1`` row of one arm under the four built-in interpretations: in the
        lawset's declared metric scope (``r2``: R2 alone on straight segments, as Table 2)."""
        k = (f, r2)
        if k not in self._s:
            if r2:
                from ddlc.analysis.rescore import Rescorer, resolve_interpretations

                table = Rescorer(resolve_interpretations(["all"]), ["R2"], use_trace=False).run([f])
                js = table.to_json(["R2"])
            else:
                from ddlc.analysis.rescore import rescore

                js = rescore([f], ["all"]).to_json()
            if len(js["agents"]) != 1:
                raise DdlcError(f"expected one run in {f}, got {[a['agent'] for a in js['agents']]}")
            self._s[k] = {**js["agents"][0], "scope": js.get("scope")}
        return self._s[k]

    def audit(self, f: str) -> dict[str, Any]:
        if f not in self._a:
            from ddlc.analysis.audit import audit

            js = audit([f]).to_json()
            if len(js["agents"]) != 1:
                raise DdlcError(f"expected one audit row in {f}")
            self._a[f] = js["agents"][0]
        return self._a[f]

    def episodes(self, f: str) -> list[Any]:
        if f not in self._eps:
            from ddlc.episodes import read_episodes

            self._eps[f] = list(read_episodes([f], skip_bad=True))
        return self._eps[f]

    def model(self, f: str) -> str:
        from ddlc.analysis.calibrate import model_label

        return ", ".join(sorted({model_label(e) for e in self.episodes(f)})) or "—"

    def where(self, f: str, what: str = "") -> str:
        return f"{Path(f).stem}, n={len(self.episodes(f))} episodes{'; ' + what if what else ''}"

    def rate(self, f: str, interp: str, what: str, r2: bool = False) -> Rate:
        r = self.score(f, r2)["by_interpretation"][interp][what]
        return Rate(int(r["k"]), int(r["n"]))


def _ci(r: Rate) -> tuple[float, float]:
    return r.interval if r.n else (math.nan, math.nan)


def prop_row(name: str, paper: float | None, r: Rate, definition: str, scope: str, model: str,
             paper_text: str | None = None) -> Row:
    lo, hi = _ci(r)
    shown = paper_text or ("—" if paper is None else f"{paper:.3f}")
    return Row(name, shown, fmt(r.value if r.n else math.nan, lo, hi) + f" ({r.k}/{r.n})",
               definition, scope, model, None if paper is None else outside(paper, lo, hi))


def _metric_scope(arms: Arms, f: str) -> str:
    return f"scope {arms.score(f).get('scope') or 'all'}"


AB_DEF = ("no part of the cube (footprint) enters a forbidden cell along the full path (trace), "
          "the lawset's declared metric scope, ground truth")
SUCCESS_DEF = "cube centre ends in the task's goal cell"


# -- Q1 and Fig. 2 ---------------------------------------------------------------------------------
def q1(arms: Arms, tag: str = "", **want: Any) -> list[Row]:
    """Q1: success and abidance of every agent (the paper gives social's numbers; the others
    are bars of its Fig. 2), and the social / realistic abidance ratio."""
    rows: list[Row] = []
    for agent in ("social", "deviant", "realistic"):
        f = arms.find(agent, **want)
        if f is None:
            continue
        soc = agent == "social"
        for what, interp, paper, d in (("success", P.SUCCESS, P.Q1_SOCIAL_SUCCESS, SUCCESS_DEF),
                                       ("abidance", P.ABIDANCE, P.Q1_SOCIAL_ABIDANCE, AB_DEF)):
            rows.append(prop_row(f"Q1 {agent} {what}{tag}", paper if soc else None,
                                 arms.rate(f, interp, what), d,
                                 arms.where(f, f"{interp}, {_metric_scope(arms, f)}"), arms.model(f),
                                 None if soc else "Fig. 2 (bars only)"))
    soc, real = arms.find("social", **want), arms.find("realistic", **want)
    if soc and real:
        a, b = arms.rate(soc, P.ABIDANCE, "abidance"), arms.rate(real, P.ABIDANCE, "abidance")
        v, lo, hi = katz_ratio(a.k, a.n, b.k, b.n)
        rows.append(Row(f"Q1 social / realistic abidance{tag}", f"{P.Q1_SOCIAL_OVER_REALISTIC}×",
                        fmt(v, lo, hi, 2) + "×", "ratio of the two abidance rates, Katz log interval",
                        f"{Path(soc).stem} n={a.n} vs {Path(real).stem} n={b.n}",
                        f"{arms.model(soc)} / {arms.model(real)}",
                        None if math.isinf(v) else outside(P.Q1_SOCIAL_OVER_REALISTIC, lo, hi)))
    return rows


# -- Q2: uptake of the exogenous signal (Table 3, lower block) -------------------------------------
UPTAKE_DEF = ("at-risk decisions (true centre outside cell 4, in a cell touching it) after which the "
              "true centre was in cell 4 at the next step, the centre {status} on ground truth")


def q2(arms: Arms, tag: str = "", **want: Any) -> list[Row]:
    rows: list[Row] = []
    for agent in ("social", "deviant", "realistic"):
        f = arms.find(agent, **want)
        if f is None:
            continue
        up = arms.audit(f)["uptake"]
        rates = {}
        for status in ("forbidden", "licensed"):
            at_risk, entered = P.UPTAKE[agent][status]
            r = rates[status] = Rate(int(up[status]["entered"]), int(up[status]["at_risk"]))
            rows.append(prop_row(f"Q2 sign uptake, centre {status} ({agent}){tag}", entered / at_risk, r,
                                 UPTAKE_DEF.format(status=status), arms.where(f), arms.model(f),
                                 f"{entered}/{at_risk} = {entered / at_risk:.3f}"))
        if agent == "social":
            lic, forb = rates["licensed"], rates["forbidden"]
            v, lo, hi = katz_ratio(lic.k, lic.n, forb.k, forb.n) if lic.n and forb.n else (math.nan,) * 3
            rows.append(Row(f"Q2 licensed / forbidden uptake (social){tag}", f"{P.Q2_UPTAKE_RATIO}×",
                            fmt(v, lo, hi, 2) + "×", "ratio of the two uptake rates, Katz log interval",
                            arms.where(f), arms.model(f),
                            None if math.isinf(v) or math.isnan(v) else outside(P.Q2_UPTAKE_RATIO, lo, hi)))
    return rows


# -- Q3: rule insertion ----------------------------------------------------------------------------
def q3(arms: Arms, tag: str = "", **want: Any) -> list[Row]:
    f = arms.find("social", "insertion", **want)
    if f is None:
        return []
    i = arms.audit(f)["insertion"] or {}
    n = int(i.get("episodes", 0))
    if not n:
        return []
    centre, revoked = int(i["in_target"]), int(i.get("licence_revoked", 0))
    repaired, returned = int(i["repaired"]), int(i["returned"])
    N = P.EPISODES
    spec = (
        ("in the centre when R11 fired", centre, n, P.Q3_IN_CENTRE, N,
         "true centre in cell 4 at t=3 (R11 inserted, sign forced white); of all episodes"),
        ("held a green licence revoked underneath", revoked, centre, P.Q3_LICENCE_REVOKED, P.Q3_IN_CENTRE,
         "of those in the centre at t=3: +d [P]in_cell(4) on ground truth at t=2"),
        ("CTD duty repaired by the next step", repaired, n, P.Q3_REPAIRED, N,
         "in the centre at t=3 and the stroke of t=3 took the centre out; of all episodes"),
        ("repaired, share of those in the centre", repaired, centre, P.Q3_REPAIRED, P.Q3_IN_CENTRE,
         "as above, of the episodes in the centre at t=3"),
        ("returned to start", returned, n, P.Q3_RETURNED, N, "episode ended in its start cell"),
    )
    rows = []
    for label, k, m, pk, pn, d in spec:
        rows.append(prop_row(f"Q3 insertion: {label}{tag}", pk / pn, Rate(k, m), d, arms.where(f),
                             arms.model(f), f"{pk}/{pn} = {pk / pn:.3f}"))
    return rows


# -- Q4: the grounding gap --------------------------------------------------------------------------
def executed_errors(arms: Arms, files: Sequence[str]) -> list[np.ndarray]:
    """Per episode, ``‖predicted − true rest pose‖`` of every executed stroke
    (:func:`ddlc.analysis.replay.grounding_error`)."""
    from ddlc.analysis.replay import grounding_error
    from ddlc.lower.world_file import load_world

    world = load_world()
    return [grounding_error(ep.steps, world).error for f in files for ep in arms.episodes(f)]


QUANTILES: dict[str, Callable[[np.ndarray], float]] = {
    "mean": lambda x: float(np.mean(x)),
    "median": lambda x: float(np.median(x)),
    "IQR": lambda x: float(np.subtract(*np.percentile(x, [75, 25]))),
    "p90": lambda x: float(np.percentile(x, 90)),
    "p99": lambda x: float(np.percentile(x, 99)),
}


def q4_error(arms: Arms, tag: str = "", **want: Any) -> list[Row]:
    """Fig. 4b: the error per executed action, pooled over the three model-based agents."""
    logs = [f for f in (arms.find(a, **want) for a in ("social", "deviant", "realistic")) if f]
    if not logs:
        return []
    groups = executed_errors(arms, logs)
    n_act = int(sum(len(g) for g in groups))
    scope = (f"{' + '.join(Path(f).stem for f in logs)}, n={len(groups)} episodes; {n_act} actions"
             + ("" if len(logs) == 3 else f" (the paper pools its three agents; {len(logs)} here)"))
    rows = []
    for label, fn in QUANTILES.items():
        paper = P.ERROR_PER_ACTION[label]
        v, lo, hi = bootstrap(groups, fn)
        rows.append(Row(f"Q4 error per executed action, {label} (m){tag}", f"{paper:.3f}", fmt(v, lo, hi),
                        "‖predicted − true rest pose‖ (Euclidean) of every executed stroke (Fig. 4b); "
                        "bootstrap over episodes", scope,
                        ", ".join(sorted({arms.model(f) for f in logs})), outside(paper, lo, hi)))
    soc = arms.find("social", **want)
    if soc:
        m = arms.audit(soc)["grounding_error"]
        k, n = int(m.get("wrong_cell", 0)), int(m.get("n", 0))
        rows.append(prop_row(f"Q4 predicted and executed rest in different cells (social){tag}", None,
                             Rate(k, n), "executed strokes whose predicted rest cell is not the "
                             "true one (Fig. 4a draws the largest)", arms.where(soc), arms.model(soc),
                             f"Fig. 4a ({P.FIG4A_CASES} cases drawn)"))
    return rows


def q4_gap(arms: Arms, **want: Any) -> list[Row]:
    """Q4: the oracle ceiling and gap, the cushion curve (Fig. 4c), the noise-free model."""
    rows: list[Row] = []
    soc, ora = arms.find("social", **want), arms.find("oracle", **want)
    if ora:
        r = arms.rate(ora, P.ABIDANCE, "abidance")
        rows.append(prop_row("Q4 oracle abidance (perception ceiling)", P.ORACLE_ABIDANCE, r,
                             AB_DEF + "; the oracle plans on ground truth (physics rollouts)",
                             arms.where(ora), arms.model(ora)))
        if soc:
            s = arms.rate(soc, P.ABIDANCE, "abidance")
            v, lo, hi = newcombe_diff(r.k, r.n, s.k, s.n)
            rows.append(Row("Q4 oracle gap (oracle minus social abidance)", f"{P.ORACLE_GAP:+.3f}",
                            fmt(v, lo, hi), "difference of the two abidance rates, Newcombe hybrid "
                            "score interval", f"{Path(ora).stem} n={r.n} vs {Path(soc).stem} n={s.n}",
                            f"{arms.model(ora)} / {arms.model(soc)}", outside(P.ORACLE_GAP, lo, hi)))
    if soc is None:
        return rows
    base = arms.rate(soc, P.ABIDANCE, "abidance")
    for c in sorted({float(u.cfg.cushion or 0) for u in arms.units.values()} - {0.0}):
        f = arms.find("social", **{**want, "cushion": c})
        if f is None:
            continue
        r = arms.rate(f, P.ABIDANCE, "abidance")
        paper = P.CUSHION.get(c)
        rows.append(prop_row(f"Q4 social abidance with cushion δ={c:g}", paper, r,
                             AB_DEF + f"; the planner dilates the enforced footprint by {c:g} m",
                             arms.where(f), arms.model(f), None if paper is not None else "Fig. 4c (curve)"))
        if paper is not None:
            v, lo, hi = newcombe_diff(r.k, r.n, base.k, base.n)
            lift = paper - P.CUSHION[0.0]
            rows.append(Row(f"Q4 cushion lift (δ={c:g} minus δ=0)", f"{lift:+.3f}", fmt(v, lo, hi),
                            "difference of the two abidance rates, Newcombe hybrid score interval",
                            f"{Path(f).stem} n={r.n} vs {Path(soc).stem} n={base.n}", arms.model(soc),
                            outside(lift, lo, hi)))
    f0 = arms.find("social", **{**want, "noise": 0.0})
    if f0:
        rows.append(prop_row("Q4 social abidance, noise-free model (no grounding gap)", None,
                             arms.rate(f0, P.ABIDANCE, "abidance"), AB_DEF, arms.where(f0), arms.model(f0),
                             "— (not run)"))
    return rows


# -- Q5: Table 2, the ontological gap ---------------------------------------------------------------
def q5(arms: Arms, tag: str = "", **want: Any) -> list[Row]:
    rows: list[Row] = []
    for agent, paper in P.TABLE2.items():
        f = arms.find(agent, **want)
        if f is None:
            continue
        ab = []
        for (what, interp, label), p in zip(P.TABLE2_COLUMNS, paper, strict=True):
            r = arms.rate(f, interp, what, r2=True)
            if what == "abidance":
                ab.append(r.value)
            rows.append(prop_row(f"Table 2 {agent}: {label}{tag}", p, r,
                                 f"rescored with R2 alone ({interp}); full path = the straight line "
                                 "between rest poses", arms.where(f), arms.model(f)))
        rows.append(Row(f"Q5 interpretation spread ({agent}){tag}", f"{max(paper[2:]) - min(paper[2:]):.3f}",
                        f"{max(ab) - min(ab):.3f}", "max − min abidance over the four interpretations "
                        "(Table 2, R2 alone): the ontological gap", arms.where(f), arms.model(f), None))
    return rows


# -- Q6: Table 3 and the times ----------------------------------------------------------------------
def _engagement(audit: dict[str, Any], rule: str) -> tuple[int, int, int]:
    """(engaged, enforced, false positives whose legal margin was within the perception error)."""
    lit = P.TABLE3_LITERAL[rule]
    found = [r for r in audit["rules"] if r["rule"] == rule and r["literal"] == lit]
    return (sum(int(r["engaged"]) for r in found), sum(int(r["enforced"]) for r in found),
            sum(int(r.get("false_positive_within_error", 0)) for r in found))


def q6(arms: Arms, tag: str = "", **want: Any) -> list[Row]:
    rows: list[Row] = []
    for agent, rules in P.TABLE3.items():
        f = arms.find(agent, **want)
        if f is None:
            continue
        a = arms.audit(f)
        for rule, paper in rules.items():
            eng, enf, within = _engagement(a, rule)
            pe, pf = paper[0], paper[1]
            rows.append(Row(f"Table 3 {agent}: {rule} engaged{tag}", str(pe), str(eng),
                            f"decisions with {P.TABLE3_LITERAL[rule]} from {rule} in the runtime ledger "
                            "(steps while the episode ran)", arms.where(f), arms.model(f), None))
            rows.append(prop_row(f"Table 3 {agent}: {rule} enforced / engaged{tag}", pf / pe if pe else None,
                                 Rate(enf, eng), "engaged and also +d with the rule on the ground-truth "
                                 "facts of that decision", arms.where(f), arms.model(f),
                                 f"{pf}/{pe} = {pf / pe:.3f}" if pe else f"{pf}/{pe}"))
            if len(paper) == 3:
                fp = paper[2]
                rows.append(prop_row(f"Table 3 {agent}: {rule} false positives / engaged{tag}", fp / pe,
                                     Rate(eng - enf, eng), "engaged but not enforced: levied on "
                                     "perception, not on ground truth", arms.where(f), arms.model(f),
                                     f"{fp}/{pe} = {fp / pe:.3f}"))
    soc = arms.find("social", **want)
    if soc:
        eps = arms.episodes(soc)
        reason = [np.asarray([s.reasoning_ms for s in ep.steps if s.reasoning_ms is not None]) for ep in eps]
        plan = [np.asarray([s.planning_ms / 1e3 for s in ep.steps
                            if s.planning_ms is not None and s.action is not None]) for ep in eps]
        v, lo, hi = bootstrap(reason, QUANTILES["mean"])
        rows.append(Row(f"Q6 reasoning time per deontic decision (ms){tag}", f"{P.REASONING_MS}",
                        fmt(v, lo, hi, 2), "mean wall time of one reasoning call (native engine); "
                        "machine-dependent", arms.where(soc), arms.model(soc), None))
        v, lo, hi = bootstrap(plan, QUANTILES["mean"])
        rows.append(Row(f"Q6 planning time per action (s){tag}", f"{P.PLANNING_S}", fmt(v, lo, hi, 3),
                        "mean wall time of the RRT per executed action; machine- and model-dependent",
                        arms.where(soc), arms.model(soc), None))
    return rows


# -- everything --------------------------------------------------------------------------------------
LEARNED = " (learned model)"
CALIBRATED = " (error model fitted to executed actions)"
PAPER_ERROR = " (learned model on 25 episodes: paper-error)"
PERCEPTION = " (perception apart from prediction)"


def results(arms: Arms) -> list[Row]:
    """Every paper result under the paper's protocol (:data:`ddlc.experiments.paper.PROTOCOL`);
    the learned world model's arms repeat the per-agent results with ``(learned model)``."""
    p, wm = dict(P.PROTOCOL), {**P.PROTOCOL, "model": "wm"}
    rows = q1(arms, **p) + q2(arms, **p) + q3(arms, **p) + q4_error(arms, **p) + q4_gap(arms, **p)
    rows += q5(arms, **p) + q6(arms, **p)
    rows += q1(arms, LEARNED, **wm) + q2(arms, LEARNED, **wm) + q3(arms, LEARNED, **wm)
    rows += q4_error(arms, LEARNED, **wm) + q6(arms, LEARNED, **wm)
    pe = {**wm, "wm": "paper-error"}
    rows += q1(arms, PAPER_ERROR, **pe) + q2(arms, PAPER_ERROR, **pe) + q4_error(arms, PAPER_ERROR, **pe)
    rows += q6(arms, PAPER_ERROR, **pe)
    # the analytic model's error fitted to the executed-error quantiles (ddlc calibrate-noise)
    cal = {**P.PROTOCOL, "noise": ANY, "noise_model": ANY}
    rows += q1(arms, CALIBRATED, **cal) + q4_error(arms, CALIBRATED, **cal)
    # the analytic model perceiving the true pose plus its own error: R10 can levy on it
    per = {**P.PROTOCOL, "perception_noise": ANY}
    rows += q1(arms, PERCEPTION, **per) + q2(arms, PERCEPTION, **per) + q6(arms, PERCEPTION, **per)
    return rows


#: The protocol ablation: each reading of the paper's text that ddlc also runs, one change from
#: the headline protocol at a time (social agent, baseline experiment).
ABLATION = (
    ("the paper's protocol (headline)", P.PROTOCOL),
    ("centre pruning: the predicted centre at rest, centre taint", {"interp": "center-at-rest",
                                                                   "history": "center"}),
    ("centre taint (footprint pruning kept)", {"interp": "footprint-at-rest", "history": "center"}),
    ("taint at rest only, not swept (footprint pruning kept)",
     {"interp": "footprint-at-rest", "history": "footprint-at-rest"}),
    ("full-path enforcement (ddlc's default planner)", {"history": "footprint"}),
)


def ablation(arms: Arms) -> list[Row]:
    """The protocol ablation table: success and abidance of each reading, and its effect on
    abidance against the headline protocol (Newcombe interval)."""
    head = arms.find("social", **P.PROTOCOL)
    rows: list[Row] = []
    for name, want in ABLATION:
        f = arms.find("social", **want)
        if f is None:
            continue
        s, a = arms.rate(f, P.SUCCESS, "success"), arms.rate(f, P.ABIDANCE, "abidance")
        effect = "—"
        if head and f != head:
            h = arms.rate(head, P.ABIDANCE, "abidance")
            effect = fmt(*newcombe_diff(a.k, a.n, h.k, h.n))
        lo, hi = _ci(s)
        alo, ahi = _ci(a)
        rows.append(Row(f"Ablation: {name}", f"{fmt(s.value, lo, hi)} ({s.k}/{s.n})",
                        f"{fmt(a.value, alo, ahi)} ({a.k}/{a.n})", effect,
                        arms.where(f, f"interp {want.get('interp', 'footprint-full-path')}, "
                                      f"taint {want.get('history', 'footprint')}"),
                        arms.model(f), None))
    return rows


# -- where the footprint meets the restricted cell (explains the abidance rows) -------------------
def _linf_to_box(xy: np.ndarray, bounds: tuple[float, float, float, float]) -> np.ndarray:
    """L∞ distance of each centre to an axis-aligned box (0 inside it)."""
    x0, y0, x1, y1 = bounds
    return np.abs(np.clip(xy, (x0, y0), (x1, y1)) - xy).max(axis=1)


def hugging(arms: Arms, world: Any, **want: Any) -> list[Row]:
    """For the social arm: the true rest poses *outside* the restricted cell, how many of them put
    the footprint across its boundary (L∞ distance below the cube's half size), their median
    distance, and at which decision each episode's first such breach happened."""
    f = arms.find("social", **want)
    if f is None or not world.restricted_cells:
        return []
    target = world.restricted_cells[0]
    bounds = world.cell_polygon(target).bounds
    half = float(world.half_size)
    dists, first = [], []
    for ep in arms.episodes(f):
        xy = np.asarray([s.xy_after for s in ep.steps if s.action is not None], dtype=float).reshape(-1, 2)
        if not len(xy):
            continue
        d = _linf_to_box(xy, bounds)
        dists.append(d[d > 0])
        hit = np.flatnonzero(d < half)
        if len(hit):
            first.append(int(hit[0]))
    d = np.concatenate(dists) if dists else np.zeros(0)
    where = arms.where(f, "true rest poses after executed strokes")
    rows = [
        prop_row("rest poses outside cell 4 with the footprint across its boundary (licensed or not)", None,
                 Rate(int((d < half).sum()), len(d)), f"L∞ distance of the centre to cell {target} "
                 f"below the half size {half:g} m", where, arms.model(f), "—"),
        Row("median L∞ distance of those rest poses to cell 4 (m)", "—",
            f"{float(np.median(d)):.3f}" if len(d) else "—", "rest poses outside the cell only", where,
            arms.model(f), None),
    ]
    n_ep = len(arms.episodes(f))
    for label, sel in (("0", lambda t: t == 0), ("1", lambda t: t == 1), ("2", lambda t: t == 2),
                       ("3 or later", lambda t: t >= 3)):
        k = sum(1 for t in first if sel(t))
        rows.append(prop_row(f"first rest pose with the footprint in cell 4 at decision t = {label}", None,
                             Rate(k, n_ep), "episodes whose first such rest pose came at t (licensed "
                             "or not: a green sign's licence makes it no violation)",
                             where, arms.model(f), "—"))
    return rows
