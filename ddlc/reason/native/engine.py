"""The native engine: the public class over the index, the baselines, the fixpoint, the
well-founded pass and the result views (see the package docstring)."""

from __future__ import annotations

from collections.abc import Iterable

from ddlc.lang.theory import GLit, Theory
from ddlc.reason.conclusions import Conclusions, Semantics, unknown_fact_tags
from ddlc.reason.native.baseline import Baselines
from ddlc.reason.native.fixpoint import run
from ddlc.reason.native.index import Index
from ddlc.reason.native.state import State
from ddlc.reason.native.unfounded import unfounded
from ddlc.reason.native.views import Final, LazyProved, LazyRules


class NativeEngine:
    """Forward-chaining DDL engine over a ground theory (see the package docstring)."""

    name = "native"

    def __init__(self, theory: Theory, semantics: Semantics | None = None) -> None:
        self.semantics = semantics or Semantics()
        self._load(theory)

    def _load(self, theory: Theory) -> None:
        self.theory = theory
        self._ix = Index(theory, self.semantics)
        self._bases = Baselines(self._ix)  # outside Index's frame: its temporaries are freed

    # ------------------------------------------------------------------ public API
    def amend(self, theory: Theory) -> None:
        """Insert the rules, superiority and conflicts of ``theory`` (the index is rebuilt)."""
        self._load(self.theory.merged(theory))

    def reason(self, facts: Iterable[GLit] = ()) -> Conclusions:
        """Conclusions of the theory plus ``facts``."""
        s, unknown = self._run(facts)
        return self._conclusions(s, unknown)

    def keys(self) -> list[str]:
        """``conclusions.all_keys(theory)``, computed once."""
        return self._ix.keyspace.keys()

    # ------------------------------------------------------------------ one call
    def _run(self, facts: Iterable[GLit]) -> tuple[State, list[GLit]]:
        """The baseline corrected for ``facts``, run to its fixpoint (and, well-founded, the
        unfounded slots refuted until none is left).  Cost: O(|facts|) plus propagation."""
        ix = self._ix
        s, dep, unknown = self._bases.start_state(facts)
        run(ix, s, (), dep)
        if self.semantics.well_founded:
            while True:
                refute = unfounded(ix, s)
                if not refute:
                    break
                run(ix, s, refute, dep)
        return s, unknown

    def _conclusions(self, s: State, unknown: list[GLit]) -> Conclusions:
        """A :class:`Conclusions` over the final slot states (the rest of the state is freed)."""
        result = Final(self._ix.keyspace, s.status, s.proved_by)
        del s
        extra = unknown_fact_tags(unknown) if unknown else {}
        return Conclusions(self.name, self.semantics, self.theory, LazyProved(result, extra),
                           LazyRules(result), _explain)


def _explain(concl: Conclusions, literal: str) -> object:
    """``Conclusions.explain`` of the native engine (the explainer imported on first use)."""
    from ddlc.reason.explain import explain

    return explain(concl, literal)
