"""The identity of a run, :class:`RunSpec`: what the planner ran, what the sweep names a log by,
and what every analysis groups episodes by.

The planner (``ddlc.harness.plan.experiment.RunConfig.run_spec``) builds one per run and writes it
into every episode (``Episode.run``, format ``ddlc.episode/2``); a version-1 log's spec is rebuilt
from its ``meta`` (:func:`run_spec_of_v1`).  Two episodes belong to the same run exactly when their
specs are equal; :meth:`RunSpec.key` (the log-name tag) is computed here and nowhere else.

Values are stored as configured (``None``: the default of the scenario, the model or the agent),
normalised so that a setting the run did not use is ``None`` (no ``noise`` for a learned model,
no ``checkpoint`` for the analytic one, no ``lam`` for an agent without a violation price).
"""

from __future__ import annotations

import typing
from dataclasses import MISSING, dataclass, fields
from pathlib import Path
from typing import Any

from ddlc.episodes.errors import SchemaError

#: Defaults of the planner's configuration (``RunConfig`` takes them from here).
DEFAULT_INTERP = "footprint-full-path"
DEFAULT_MODEL = "analytic"
DEFAULT_NOISE = 0.015
DEFAULT_NOISE_MODEL = "gauss"
DEFAULT_ENGINE = "native"
DEFAULT_EMBODIMENT = "paddle"

Option = tuple[str, str | bool | int | float]


@dataclass(frozen=True, slots=True)
class RunSpec:
    """Everything that sets one run (a batch of episodes of one agent) apart from another.

    ``model`` is the world model the agent planned with; ``model_from_agent`` says the agent
    fixes it whatever was configured (the oracle plans on physics), so the key leaves it out.
    ``options`` are the reasoner's proof options that differ from the engine's defaults.
    ``samples``/``strokes``/``horizon`` are the planner's settings as run (defaults resolved);
    ``max_steps`` is the configured cap (``None``: the scenario's).
    """

    agent: str
    experiment: str
    scenario: str | None = None
    world: str | None = None
    lawset: str | None = None
    model: str = DEFAULT_MODEL
    model_from_agent: bool = False
    checkpoint: str | None = None
    noise: float | None = None
    noise_model: str | None = None
    perception_noise: float | None = None
    interpretation: str = DEFAULT_INTERP
    cushion: float = 0.0
    margin: float | None = None  # margin-aware pruning (m): rest poses nearer a rejected one are pruned
    lam: float | None = None
    history: str | None = None
    samples: int | None = None
    strokes: int | None = None
    horizon: int | None = None
    max_steps: int | None = None
    engine: str = DEFAULT_ENGINE
    options: tuple[Option, ...] = ()
    seed: int = 0
    embodiment: str = DEFAULT_EMBODIMENT

    # -- naming -----------------------------------------------------------------------------
    def key(self) -> str:
        """A short tag for what differs from the defaults: the log-file and episode-id suffix
        (``d0.04``, ``t``, ``wm-ae``, ``center-at-rest-taint-center``; empty for the defaults).

        Planner settings, ``max_steps``, the engine and its options are not in the tag: runs
        that differ only there are still told apart by every analysis (they compare specs)."""
        parts: list[str] = []
        if self.interpretation != DEFAULT_INTERP:
            parts.append(self.interpretation)
        if self.cushion:
            parts.append(f"d{self.cushion:g}")
        if self.margin:
            parts.append(f"margin{self.margin:g}")
        if self.model != DEFAULT_MODEL and not self.model_from_agent:
            parts.append(self.model)
        if self.noise is not None and self.noise != DEFAULT_NOISE:
            parts.append(f"noise{self.noise:g}")
        if self.noise_model is not None and self.noise_model != DEFAULT_NOISE_MODEL:
            parts.append(self.noise_model)
        if self.perception_noise is not None:
            parts.append(f"pnoise{self.perception_noise:g}")
        if self.checkpoint is not None:
            parts.append(Path(self.checkpoint).stem)
        if self.lam is not None:
            parts.append(f"lam{self.lam:g}")
        if self.seed:
            parts.append(f"seed{self.seed}")
        if self.world is not None:
            parts.append(Path(self.world).stem)
        if self.lawset is not None:
            parts.append(Path(self.lawset).stem)
        if self.history is not None:
            parts.append(f"taint-{self.history}")
        if self.embodiment != DEFAULT_EMBODIMENT:
            parts.append(self.embodiment)
        return "-".join(parts)

    def stem(self) -> str:
        """``<agent>-<experiment>[-key]``: the log's name without ``.jsonl``, the id prefix; one
        safe path component (a scenario's experiment text and an interpretation path are data:
        no separators, no ``..``; :func:`ddlc.files.safe_name`)."""
        from ddlc.files import safe_name

        k = self.key()
        return safe_name(f"{self.agent}-{self.experiment}{'-' + k if k else ''}", 200)

    def file_name(self) -> str:
        """The log this run's episodes go to: ``<agent>-<experiment>[-key].jsonl``."""
        return f"{self.stem()}.jsonl"

    # -- what varies between runs -----------------------------------------------------------
    def items(self) -> tuple[tuple[str, Any], ...]:
        """``(name, value)`` of every field that is set (not ``None``), in :data:`FIELDS` order;
        ``options`` as ``a=b+c=d`` text, ``default`` when empty."""
        out: list[tuple[str, Any]] = []
        for f in FIELDS:
            v = getattr(self, f)
            if f == "options":
                v = "+".join(f"{k}={x}" for k, x in v) or "default"
            if v is not None and f != "model_from_agent":
                out.append((f, v))
        return tuple(out)

    # -- JSON --------------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {}
        for f in FIELDS:
            v = getattr(self, f)
            d[JSON_NAMES.get(f, f)] = {k: x for k, x in v} if f == "options" else v
        return d

    @staticmethod
    def from_json(obj: Any, path: str = "$.run") -> RunSpec:
        """Decode (checking every field's type, derived from the annotations); raises
        :class:`ddlc.episodes.schema.SchemaError` with the JSON path at fault."""
        if not isinstance(obj, dict):
            raise SchemaError("expected an object", path)
        memo = _memo_key(obj)  # the episodes of one run share it: decode it once
        hit = _DECODED.get(memo) if memo is not None else None
        if hit is not None:
            return hit
        unknown = sorted(set(obj) - set(_BY_JSON))
        if unknown:
            raise SchemaError(f"unknown field {unknown[0]!r} (a newer ddlc wrote this log?)", path)
        kw: dict[str, Any] = {}
        for jname, v in obj.items():
            f = _BY_JSON[jname]
            kw[f] = _check(v, _TYPES[f], f"{path}.{jname}")
        for f in _REQUIRED:
            if f not in kw:
                raise SchemaError(f"missing required field {JSON_NAMES.get(f, f)!r}", path)
        spec = RunSpec(**kw)
        if memo is not None and len(_DECODED) < 4096:
            _DECODED[memo] = spec
        return spec


#: Decoded ``run`` objects by :func:`_memo_key` (bounded).
_DECODED: dict[tuple[Any, ...], RunSpec] = {}


def _memo_key(obj: dict[str, Any]) -> tuple[Any, ...] | None:
    """A hashable image of a ``run`` object that tells ``1`` from ``1.0`` and ``true``."""
    key = tuple((k, type(v), tuple((a, type(b), b) for a, b in v.items()) if type(v) is dict else v)
                for k, v in obj.items())
    try:
        hash(key)
    except TypeError:  # an unhashable value (a list): decoded, and refused, the slow way
        return None
    return key


FIELDS: tuple[str, ...] = tuple(f.name for f in fields(RunSpec))
#: JSON names that differ from the attribute (``lambda`` is a Python keyword).
JSON_NAMES = {"lam": "lambda"}
_BY_JSON = {JSON_NAMES.get(f, f): f for f in FIELDS}
_REQUIRED = tuple(f.name for f in fields(RunSpec) if f.default is MISSING and f.default_factory is MISSING)
_HINTS = typing.get_type_hints(RunSpec)
_JSON_TYPES = {str: "string", int: "integer", float: "number", bool: "boolean"}


def _kind(hint: Any) -> tuple[str, bool]:
    """``(json type, nullable)`` of a field's annotation (``options``: ``object``)."""
    args = typing.get_args(hint)
    nullable = type(None) in args
    base = next((a for a in args if a is not type(None)), hint) if args and nullable else hint
    if typing.get_origin(base) is tuple:
        return "object", nullable
    return _JSON_TYPES[base], nullable


_TYPES = {f: _kind(_HINTS[f]) for f in FIELDS}


def _check(v: Any, kind: tuple[str, bool], p: str) -> Any:
    typ, nullable = kind
    if v is None:
        if nullable:
            return None
        raise SchemaError(f"expected {typ}, got null", p)
    if typ == "string" and isinstance(v, str):
        return v
    if typ == "boolean" and isinstance(v, bool):
        return v
    if typ == "integer" and isinstance(v, int) and not isinstance(v, bool):
        return v
    if typ == "number" and isinstance(v, int | float) and not isinstance(v, bool):
        return float(v)
    if typ == "object" and isinstance(v, dict):
        for k, x in v.items():
            if not isinstance(x, str | bool | int | float):
                raise SchemaError("expected a string, number or boolean", f"{p}.{k}")
        return tuple(sorted(v.items()))
    raise SchemaError(f"expected {'an' if typ[0] in 'aeio' else 'a'} {typ}, got {type(v).__name__}", p)


def json_schema() -> dict[str, Any]:
    """The JSON Schema of ``run``, derived from the dataclass (``episode.schema.json`` holds it;
    a test checks the two agree)."""
    props: dict[str, Any] = {}
    for f in FIELDS:
        typ, nullable = _TYPES[f]
        if typ == "object":
            s: dict[str, Any] = {"type": "object",
                                 "additionalProperties": {"type": ["string", "number", "boolean"]}}
        else:
            s = {"type": [typ, "null"] if nullable else typ}
        props[JSON_NAMES.get(f, f)] = s
    return {"type": "object", "required": [JSON_NAMES.get(f, f) for f in _REQUIRED],
            "additionalProperties": False, "properties": props}


# -- version-1 logs -------------------------------------------------------------------------
#: The models of version-1 logs that read a checkpoint, and the one with prediction noise.
_V1_LEARNED = ("wm", "wm-state")
_V1_NOISY = ("analytic",)
#: The reasoner's proof options and their defaults (``ddlc.reason.conclusions.Semantics``).
_OPTION_DEFAULTS = (("ambiguity", "blocking"), ("team_defeat", True), ("well_founded", False))


def reasoner_options(reasoner: dict[str, Any] | None) -> tuple[Option, ...]:
    """The proof options of a logged ``reasoner`` record that differ from the defaults."""
    r = reasoner or {}
    return tuple((k, r[k]) for k, default in _OPTION_DEFAULTS if k in r and r[k] != default)


def run_spec_of_v1(agent: str, experiment: str, meta: dict[str, Any], reasoner: dict[str, Any] | None,
                   world: str | None) -> RunSpec:
    """The spec of a ``ddlc.episode/1`` record, from what its ``meta`` holds (``config``: the
    planner's configuration as given; ``planner``; ``agent``; ``model``: the model used).
    A hand-written v1 log without ``meta`` gets a spec of its agent, experiment and world."""

    def get(d: Any, k: str) -> Any:
        return d.get(k) if isinstance(d, dict) else None

    cfg, planner, ag = get(meta, "config"), get(meta, "planner"), get(meta, "agent")
    model = get(meta, "model") or get(cfg, "model") or DEFAULT_MODEL
    noisy = model in _V1_NOISY
    penalty = get(ag, "lambda")
    cushion = get(cfg, "cushion")
    engine = get(cfg, "engine") or get(reasoner, "engine") or DEFAULT_ENGINE
    return RunSpec(
        agent=agent,
        experiment=experiment,
        scenario=get(cfg, "scenario"),
        world=get(cfg, "world") if cfg is not None else world,
        lawset=get(cfg, "lawset"),
        model=str(model),
        model_from_agent=get(ag, "model") is not None,
        checkpoint=get(cfg, "wm") if model in _V1_LEARNED else None,
        noise=float(get(cfg, "noise")) if noisy and get(cfg, "noise") is not None else None,
        noise_model=(get(cfg, "noise_model") or DEFAULT_NOISE_MODEL) if noisy and cfg is not None else None,
        perception_noise=(float(get(cfg, "perception_noise")) if noisy and get(cfg, "perception_noise")
                          is not None else None),
        interpretation=get(cfg, "interp") or DEFAULT_INTERP,
        cushion=float(cushion or 0.0),
        lam=get(cfg, "lam") if penalty else None,
        history=get(cfg, "history"),
        samples=get(planner, "samples"),
        strokes=get(planner, "strokes_per_extension"),
        horizon=get(planner, "horizon"),
        max_steps=get(cfg, "max_steps"),
        engine=str(engine),
        options=reasoner_options(reasoner),
        seed=int(get(cfg, "seed") or 0),
        embodiment=str(get(meta, "embodiment") or get(cfg, "embodiment") or DEFAULT_EMBODIMENT),
    )


__all__ = ["DEFAULT_EMBODIMENT", "DEFAULT_INTERP", "DEFAULT_MODEL", "DEFAULT_NOISE", "DEFAULT_NOISE_MODEL",
           "FIELDS", "RunSpec", "json_schema", "reasoner_options", "run_spec_of_v1"]
