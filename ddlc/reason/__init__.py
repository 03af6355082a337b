"""Reasoning over ground theories: the :class:`Reasoner` facade and its engine registry.

``Reasoner(law, engine="native"|"clingo", ...)`` indexes the ground theory once; each
:meth:`Reasoner.reason` call takes a fresh set of facts (one deontic decision) and returns
:class:`~ddlc.reason.conclusions.Conclusions`.  Engines live in ``native/`` (a package) and ``asp.py``
and implement :class:`Engine`.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable, Sequence
from typing import Any, Protocol

from ddlc.lang.facts import literal
from ddlc.lang.theory import GLit, Theory
from ddlc.reason.conclusions import Conclusions, Semantics, Violation
from ddlc.registry import Registry

#: engine name -> an engine class, or its ``"module:Class"`` (imported on first use, so a missing
#: optional dependency such as clingo only matters when that engine is asked for).
ENGINES: Registry[type | str] = Registry("engine")
ENGINES.register("native", "ddlc.reason.native:NativeEngine",
                 help="native Python engine (vectorised fixpoint)")
ENGINES.register("clingo", "ddlc.reason.asp:ClingoEngine", help="ASP encoding solved by clingo")


class Engine(Protocol):
    """What an engine implements.  ``theory`` is indexed once in ``__init__``."""

    name: str

    def __init__(self, theory: Theory, semantics: Semantics) -> None: ...

    def reason(self, facts: list[GLit]) -> Conclusions:
        """Conclusions of the theory plus ``facts`` (added to the theory's own facts)."""
        ...

    def amend(self, theory: Theory) -> None:
        """Insert the rules, superiority and conflicts of ``theory`` into the live engine."""
        ...


def engine_module(name: str) -> str:
    """The module an engine lives in (to check an optional dependency is installed)."""
    obj = ENGINES.get(name)
    return obj.split(":")[0] if isinstance(obj, str) else obj.__module__


def engine_class(name: str) -> type:
    """The engine class registered as ``name``; an unknown name is a :class:`DdlcError`."""
    obj = ENGINES.get(name)
    if isinstance(obj, str):
        mod, cls = obj.split(":")
        return getattr(importlib.import_module(mod), cls)
    return obj


def parse_fact(text: str | GLit) -> GLit:
    """A fact from text (``sign(red)``, ``~raining``, ``>> cube``), canonicalised by the parser
    (:func:`ddlc.lang.facts.literal`: cached by text, canonical texts without the grammar)."""
    if isinstance(text, GLit):
        return text
    return literal(text)


class Reasoner:
    """A live reasoner over one lawset (a ``Lawset`` from :func:`ddlc.load_lawset` or a ``Theory``)."""

    def __init__(
        self,
        law: object,
        engine: str = "native",
        ambiguity: str = "blocking",
        team_defeat: bool = True,
        well_founded: bool = False,
    ) -> None:
        self.semantics = Semantics(ambiguity, team_defeat, well_founded)
        self.theory: Theory = law if isinstance(law, Theory) else law.theory  # type: ignore[attr-defined]
        self.engine_name = engine
        self._engine = engine_class(engine)(self.theory, self.semantics)
        fast = getattr(self._engine, "reason_texts", None)
        if fast is not None:  # the engine's own, called without this frame in between
            self.reason_texts = fast

    def reason(self, facts: Iterable[str | GLit] = ()) -> Conclusions:
        return self._engine.reason([parse_fact(f) for f in facts])

    def reason_texts(self, texts: Sequence[str]) -> Conclusions:
        """``reason(texts)`` for facts given as text (the planner's call), through the engine's
        own fact path where it has one (``NativeEngine.reason_texts``, bound in ``__init__``): the
        same conclusions."""
        return self._engine.reason([literal(t) for t in texts])

    def amend(self, law: object) -> None:
        """Insert the rules of another lawset (e.g. ``paper-r11.ddl``) into this live reasoner."""
        extra: Theory = law if isinstance(law, Theory) else law.theory  # type: ignore[attr-defined]
        self.theory = self.theory.merged(extra)
        self._engine.amend(extra)

    def whatif(self, facts: Iterable[str | GLit], add: Iterable[str | GLit] = (),
               remove: Iterable[str | GLit] = (), tags: tuple[str, ...] = ("+D", "+d")) -> Any:
        """Reason on ``facts`` and on ``facts`` with ``add``/``remove`` applied: a
        :class:`~ddlc.reason.whatif.WhatIf` with both conclusions and their ``diff``."""
        from ddlc.reason.whatif import whatif

        return whatif(self, [parse_fact(f) for f in facts], [parse_fact(f) for f in add],
                      [parse_fact(f) for f in remove], tags)


__all__ = ["ENGINES", "Conclusions", "Engine", "Reasoner", "Semantics", "Violation", "engine_class",
           "engine_module", "parse_fact"]
