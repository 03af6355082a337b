"""``ddlc demo`` (now in the CLI layer): a small real batch; its tables are the audit's."""

from __future__ import annotations

from pathlib import Path

import pytest
from rich.console import Console


@pytest.mark.slow
def test_demo_end_to_end_small(tmp_path: Path) -> None:
    from ddlc.analysis.audit import audit
    from ddlc.analysis.report import insertion_rows
    from ddlc.cli.demo import run_demo

    with open(tmp_path / "out.txt", "w") as f:
        con = Console(file=f, width=80)
        res = run_demo(tmp_path / "demo", jobs=1, variations=1, samples=24, console=con)
    text = (tmp_path / "out.txt").read_text()
    assert not res["failed"] and len(res["episodes"]) == 5
    assert any(f.endswith("report.md") for f in res["report"])
    assert any(f.endswith(".png") for f in res["report"])
    for title in ("rescoring R2 alone", "audit: rules engaged", "uptake", "rule insertion"):
        assert title in text
    assert text.strip().splitlines()[-1].startswith("demo finished")
    # the experiment labels survive (no markup eats "[insertion]") and the rule-insertion
    # counts are the audit's own
    assert "social [baseline" in text and "social [insertion" in text
    _, rows = insertion_rows(audit(res["episodes"]))
    assert rows and " ".join(rows[0][1:]) in " ".join(text.split())
