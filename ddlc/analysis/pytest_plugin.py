"""A pytest plugin collecting lawset tests: every ``*.tests.toml`` file becomes a test module
whose items are its ``[[case]]`` tables (``ddlc.analysis.lawtest``).

Registered as the ``pytest11`` entry point ``ddlc`` (an installed ddlc is picked up by
pytest), or loaded by hand: ``pytest -p ddlc.analysis.pytest_plugin lawsets/``.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest


class LawsetCaseFailure(Exception):
    """A golden case whose conclusions, constraints or verdicts differ from the expected."""


def pytest_collect_file(parent: pytest.Collector, file_path: Path) -> pytest.Collector | None:
    if file_path.name.endswith(".tests.toml"):
        return LawsetTestFile.from_parent(parent, path=file_path)
    return None


class LawsetTestFile(pytest.File):
    """One test file; its cases run together once (they share reasoners)."""

    def collect(self) -> Iterator[pytest.Item]:
        from ddlc.analysis.lawtest import load_tests

        tf = load_tests(self.path)
        self._results: dict[str, Any] | None = None
        for case in tf.cases:
            yield LawsetCase.from_parent(self, name=case.name, line=case.line)

    def results(self) -> dict[str, Any]:
        if self._results is None:
            from ddlc.analysis.lawtest import run_file

            self._results = {r.name: r for r in run_file(self.path)}
        return self._results


class LawsetCase(pytest.Item):
    """One ``[[case]]``."""

    def __init__(self, *, line: int, **kw: Any) -> None:
        super().__init__(**kw)
        self.case_line = line
        self.funcargs: dict[str, Any] = {}  # plugins that wrap runtest calls read it (pytest-lsp)

    def runtest(self) -> None:
        parent = self.parent
        assert isinstance(parent, LawsetTestFile)
        r = parent.results()[self.name]
        if not r.ok:
            raise LawsetCaseFailure("\n".join(r.failures))

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None) -> str:
        if isinstance(excinfo.value, LawsetCaseFailure):
            return f"{self.path}:{self.case_line}: case {self.name!r}\n{excinfo.value}"
        return str(super().repr_failure(excinfo))

    def reportinfo(self) -> tuple[Path, int | None, str]:
        return self.path, max(self.case_line - 1, 0), f"case: {self.name}"
