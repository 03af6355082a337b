"""The engines to parametrize engine tests over: every entry of ``ddlc.reason.ENGINES``."""

from __future__ import annotations

import importlib.util

import pytest

from ddlc.reason import ENGINES, engine_module


def engine_params() -> list:
    """One ``pytest.param`` per registered engine, skipped if its module is missing."""
    out = []
    for name in ENGINES.names():
        module = engine_module(name)
        missing = importlib.util.find_spec(module) is None
        out.append(pytest.param(name, marks=pytest.mark.skipif(missing, reason=f"{module} missing")))
    return out
