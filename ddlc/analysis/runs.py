"""What a logged episode says about the run it came from, so that analyses never pool runs that
differ, never count an episode twice and never score a rule that does not exist.

- Rows are runs: every table groups episodes by ``Episode.run`` (a
  :class:`~ddlc.episodes.runspec.RunSpec`, the identity the planner logged), never by a key of
  its own; :func:`config_labels` turns the runs of a table into row labels that show what varies
  and states the rest once (:func:`constant_note`).
- :func:`unique_episodes`: duplicate episode ids across inputs are an error (or skipped).
- :func:`resolve_rules`: ``--rules`` names (labels or ``@name``) checked against the lawset,
  with "did you mean".
- :func:`metric_scopes`: the scopes a lawset declares with ``@metric NAME`` on its rules; the
  first declared is the lawset's default (the paper lawset's is ``cells``: R2 and R10).
- :func:`lawset_diff`: the rules added, removed or changed between two lawsets.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

from ddlc.episodes.runspec import FIELDS, JSON_NAMES, RunSpec
from ddlc.errors import DdlcError

#: A row of every table: the run an episode belongs to (``Episode.run``); equal specs, one row.
Config = RunSpec

#: The configuration keys, in the order labels show them (``RunSpec`` fields).
CONFIG_KEYS = tuple(f for f in FIELDS if f != "model_from_agent")
_SHOW = {"cushion": "δ", "lam": "λ"}
ALL = "all"


def config_items(spec: RunSpec) -> dict[str, Any]:
    """What a row label may show of a run: its set fields, the scenario left out where it is
    the experiment's own (``paper-baseline`` for ``baseline``)."""
    d = dict(spec.items())
    if d.get("scenario") in (spec.experiment, f"paper-{spec.experiment}"):
        del d["scenario"]
    return d


def run_columns(spec: RunSpec) -> dict[str, Any]:
    """The run as table columns (``export``): every field by its JSON name, ``options`` as text."""
    d = dict(spec.items())
    return {JSON_NAMES.get(k, k): d.get(k) for k in CONFIG_KEYS}


def fmt_value(key: str, value: Any, label: bool = False) -> str:
    """``cushion=0.04`` -> ``δ=0.04``; in a row label the experiment is bare (``insertion``)."""
    if key == "experiment" and label:
        return str(value)
    v = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{_SHOW.get(key, key)}={v}"


def varying_keys(configs: Iterable[Config]) -> list[str]:
    """The keys whose value differs between the configurations (absent counts as a value)."""
    configs = list(configs)
    seen: dict[str, set[Any]] = {}
    for c in configs:
        d = config_items(c)
        for k in CONFIG_KEYS:
            seen.setdefault(k, set()).add(d.get(k, None))
    return [k for k in CONFIG_KEYS if len(seen.get(k, ())) > 1 and k != "agent"]


def constants(configs: Iterable[Config]) -> dict[str, Any]:
    """The keys with one value across all configurations (and present in all)."""
    configs = list(configs)
    if not configs:
        return {}
    vary = set(varying_keys(configs))
    first = config_items(configs[0])
    return {k: first[k] for k in CONFIG_KEYS if k in first and k not in vary and k != "agent"}


def _by_agent(configs: Iterable[Config]) -> dict[str, list[Config]]:
    out: dict[str, list[Config]] = {}
    for c in configs:
        out.setdefault(c.agent, []).append(c)
    return out


def label_parts(config: Config, configs: Iterable[Config]) -> list[str]:
    """``["social", "insertion", "δ=0.04"]``: the agent, then each value that varies between
    the runs of that agent in ``configs``."""
    d = config_items(config)
    peers = _by_agent(configs).get(config.agent, [config])
    vary = varying_keys(peers)
    return [config.agent] + [fmt_value(k, d[k], label=True) if k in d
                                         else f"{_SHOW.get(k, k)}=—" for k in vary]


def config_labels(configs: Iterable[Config]) -> dict[Config, str]:
    """Row labels: the agent, plus the values that vary between that agent's runs
    (``social``, ``social [insertion]``, ``social [δ=0.04, λ=0.2]``); unique per config.
    What differs only from one agent to another is stated by :func:`constant_note`."""
    configs = sorted(set(configs), key=order)
    out = {}
    for c in configs:
        head, *rest = label_parts(c, configs)
        out[c] = f"{head} [{', '.join(rest)}]" if rest else head
    return out


def order(c: Config) -> tuple[Any, ...]:
    """A sort key for runs (fields that are unset sort apart from set ones)."""
    return tuple((k, str(type(v)), v if isinstance(v, (int, float)) else str(v)) for k, v in c.items())


def constant_note(configs: Iterable[Config]) -> str | None:
    """The configuration the labels do not show, stated once above a table:
    ``same for every row: model=analytic, noise=0.015, ...; by agent: deviant λ=0.067``."""
    configs = list(set(configs))
    if not configs:
        return None
    const = constants(configs)
    parts = []
    if const:
        parts.append("same for every row: " + ", ".join(fmt_value(k, v) for k, v in const.items()))
    groups = _by_agent(configs)
    inside = {k for peers in groups.values() for k in varying_keys(peers)}
    per_agent = []
    for agent, peers in sorted(groups.items()):
        d = config_items(peers[0])
        keys = [k for k in CONFIG_KEYS
                if k not in const and k not in inside and k != "agent" and k in d]
        if keys:
            per_agent.append(f"{agent} " + ", ".join(fmt_value(k, d[k]) for k in keys))
    if per_agent:
        parts.append("by agent: " + "; ".join(per_agent))
    return "; ".join(parts) if parts else None


# -- episode identity ------------------------------------------------------------------------
def unique_episodes(located: Iterable[Any], allow: bool = False,
                    counter: dict[str, int] | None = None) -> Iterator[Any]:
    """Pass located episodes through, each id once: a second episode with an id already seen
    is a :class:`DdlcError` naming both places, or (``allow``) skipped and counted in
    ``counter["duplicates"]``."""
    first: dict[str, str] = {}
    for loc in located:
        eid = loc.episode.id
        if eid in first:
            if not allow:
                raise DdlcError(
                    f"duplicate episode id {eid!r} (first at {first[eid]}); the same episode in two"
                    " inputs would be counted twice; pass --allow-duplicates to count it once",
                    where=loc.where,
                )
            if counter is not None:
                counter["duplicates"] = counter.get("duplicates", 0) + 1
            continue
        first[eid] = loc.where
        yield loc


# -- rules and scopes ------------------------------------------------------------------------
def rule_names(lawsets: Iterable[Any]) -> dict[str, str]:
    """Every rule label and ``@name`` of the lawsets -> its label."""
    out: dict[str, str] = {}
    for law in lawsets:
        theory = getattr(law, "theory", law)
        for r in theory.rules:
            out.setdefault(r.label, r.label)
            for k, v in r.annotations:
                if k == "name" and v:
                    out.setdefault(v, r.label)
    return out


def resolve_rules(requested: Iterable[str], lawsets: Sequence[Any], what: str = "--rules") -> frozenset[str]:
    """Rule labels for ``requested`` labels or ``@name`` names (``@`` optional); an unknown
    one is a :class:`DdlcError` with the closest names."""
    names = rule_names(lawsets)
    out = set()
    for raw in requested:
        name = raw[1:] if raw.startswith("@") else raw
        if name in names:
            out.add(names[name])
            continue
        close = difflib.get_close_matches(name, list(names), n=3, cutoff=0.5)
        close += [n for n in names if n.lower() == name.lower() and n not in close]
        hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        known = ", ".join(sorted({v for v in names.values()}, key=_rule_order))
        raise DdlcError(f"{what}: the lawset has no rule {raw!r}{hint} (rules: {known})")
    return frozenset(out)


def _rule_order(label: str) -> tuple[Any, ...]:
    digits = "".join(ch for ch in label if ch.isdigit())
    return (label.rstrip("0123456789b")[:1], int(digits) if digits else 0, label)


def metric_scopes(lawsets: Iterable[Any]) -> dict[str, frozenset[str]]:
    """Scope name -> rule labels, from ``@metric NAME`` annotations, in declaration order."""
    out: dict[str, set[str]] = {}
    for law in lawsets:
        theory = getattr(law, "theory", law)
        for r in theory.rules:
            for k, v in r.annotations:
                if k == "metric" and v:
                    for name in v.replace(",", " ").split():
                        out.setdefault(name, set()).add(r.label)
    return {k: frozenset(v) for k, v in out.items()}


def default_scope(lawsets: Sequence[Any]) -> str:
    """The first scope the lawset declares, else ``all`` (every rule)."""
    scopes = metric_scopes(lawsets)
    return next(iter(scopes), ALL)


def scope_rules(scope: str | None, lawsets: Sequence[Any]) -> tuple[str, frozenset[str] | None]:
    """``(scope name, rule labels)`` for ``scope`` (None: the lawset's default); ``all``
    gives ``None`` rules (the full lawset)."""
    name = scope or default_scope(lawsets)
    if name == ALL:
        return ALL, None
    scopes = metric_scopes(lawsets)
    if name not in scopes:
        known = ", ".join([ALL, *scopes])
        raise DdlcError(f"--scope: the lawset declares no metric scope {name!r} (scopes: {known})")
    return name, scopes[name]


def describe_scope(scope: str, rules: Iterable[str] | None) -> str:
    """``metric scope: cells (rules R2, R10)`` / ``metric scope: all (full lawset)``."""
    if rules is None:
        return f"metric scope: {scope} (full lawset)"
    rs = ", ".join(sorted(rules, key=_rule_order))
    return f"metric scope: rules {rs}" if scope == "rules" else f"metric scope: {scope} (rules {rs})"


def first_lawsets(paths: Sequence[Any], lawset: Any = None, skip_bad: bool = False) -> tuple[Any, list[Any]]:
    """The first episode of ``paths`` and the lawsets it was run with (its base lawset, or
    ``lawset`` when given, and its amendments); ``(None, [])`` for an empty input."""
    from ddlc.analysis.replay import LawBook, log_dir
    from ddlc.episodes import read_episodes

    for loc in read_episodes(paths, skip_bad=skip_bad, located=True):
        book = LawBook(lawset)
        ep, base_dir = loc.episode, log_dir(loc.where, {})
        base = book.override if book.override is not None else book.lawset(ep.lawset, loc.where, base_dir)
        return loc, [base, *(book.lawset(a, loc.where, base_dir) for a in ep.amendments)]
    return None, []


def resolve_metric(paths: Sequence[Any], rules: Iterable[str] | None, scope: str | None,
                   lawset: Any = None, skip_bad: bool = False) -> tuple[str, frozenset[str] | None]:
    """What counts as a violation: ``("rules", labels)`` for explicit ``rules`` (labels or
    ``@name``, checked against the lawsets of the input's first episode), else the metric
    scope (``scope`` or the lawset's default) and its rule labels (``None``: every rule)."""
    rules = list(rules) if rules is not None else None
    if rules is not None and scope is not None:
        raise DdlcError("give --rules or --scope, not both")
    _, laws = first_lawsets(paths, lawset, skip_bad)
    if not laws:  # nothing to score: the caller reports the empty input
        return ("rules", frozenset(rules)) if rules is not None else (scope or ALL, None)
    if rules is not None:
        return "rules", resolve_rules(rules, laws)
    return scope_rules(scope, laws)


def override_warnings(paths: Sequence[Any], lawset: Any, skip_bad: bool = False) -> list[str]:
    """With ``--lawset F``: a warning naming the rules F adds, removes or changes with respect
    to the lawset the (first) episode was logged with; nothing when they agree."""
    if lawset is None:
        return []
    from ddlc.analysis.replay import LawBook, log_dir
    from ddlc.episodes import read_episodes

    book = LawBook(lawset)
    seen: set[tuple[str, str]] = set()
    out = []
    for i, loc in enumerate(read_episodes(paths, skip_bad=skip_bad, located=True)):
        if i >= 1000:  # the lawsets of the first episodes; never a second pass over big inputs
            break
        ref = loc.episode.lawset
        if (ref.path, ref.sha256) in seen:
            continue
        seen.add((ref.path, ref.sha256))
        if ref.sha256 == book.override.sha256:
            continue
        try:
            logged = book.lawset(ref, loc.where, log_dir(loc.where, {}))
        except DdlcError:
            out.append(f"--lawset {lawset} replaces {ref.path} (sha256 {ref.sha256[:12]}…), which is not"
                       " found here: the rules that differ cannot be listed")
            continue
        added, removed, changed = lawset_diff(logged, book.override)
        parts = [f"{name} {', '.join(rs)}" for name, rs in
                 (("added", added), ("removed", removed), ("changed", changed)) if rs]
        what = "; ".join(parts) if parts else "the same rules (other text)"
        out.append(f"--lawset {lawset} differs from the logged {ref.path}: {what}")
        if len(seen) >= 8:
            break
    return out


# -- lawset differences ----------------------------------------------------------------------
def lawset_diff(old: Any, new: Any) -> tuple[list[str], list[str], list[str]]:
    """``(added, removed, changed)`` rule labels from ``old`` to ``new`` (a rule is changed
    when its ground instances, superiority or conflicts differ)."""

    def index(law: Any) -> dict[str, tuple[str, ...]]:
        th = getattr(law, "theory", law)
        out: dict[str, list[str]] = {}
        for r in th.rules:
            out.setdefault(r.label, []).append(f"{r.id}: {r}")
        for a, b in getattr(th, "superiority", ()):
            la, lb = (getattr(a, "label", a), getattr(b, "label", b))
            out.setdefault(str(la), []).append(f"> {lb}")
        return {k: tuple(sorted(v)) for k, v in out.items()}

    a, b = index(old), index(new)
    added = sorted(set(b) - set(a), key=_rule_order)
    removed = sorted(set(a) - set(b), key=_rule_order)
    changed = sorted((k for k in set(a) & set(b) if a[k] != b[k]), key=_rule_order)
    return added, removed, changed


__all__ = [
    "ALL",
    "CONFIG_KEYS",
    "Config",
    "config_items",
    "config_labels",
    "constant_note",
    "constants",
    "default_scope",
    "describe_scope",
    "first_lawsets",
    "fmt_value",
    "label_parts",
    "lawset_diff",
    "metric_scopes",
    "override_warnings",
    "resolve_metric",
    "order",
    "resolve_rules",
    "rule_names",
    "run_columns",
    "scope_rules",
    "unique_episodes",
    "varying_keys",
]
