"""ddlc: rules-as-code for robots with Defeasible Deontic Logic.

Public API: :func:`load_lawset`, :class:`Reasoner`, :class:`Theory`.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    # Imported lazily so that ``import ddlc`` stays cheap for the CLI.
    if name == "load_lawset":
        from ddlc.lang.lawset import load_lawset

        return load_lawset
    if name == "Reasoner":
        from ddlc.reason import Reasoner

        return Reasoner
    if name == "Theory":
        from ddlc.lang.theory import Theory

        return Theory
    raise AttributeError(name)


__all__ = ["Reasoner", "Theory", "load_lawset", "__version__"]
