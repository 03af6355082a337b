"""The SPINdle side of the from-text benchmark (benchmarks/peers): DFL writer, process probe.

The agreement test runs SPINdle itself and is skipped unless ``DDLC_SPINDLE_BUILD`` names a
build folder of ``benchmarks/peers/build_spindle.sh`` (SPINdle is not part of ddlc).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import pytest

from ddlc.lang import printer
from ddlc.lang.theory import GBody, GLit, GRule, Kind, Theory
from ddlc.reason import families

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

from _common import ROWS  # noqa: E402
from peers import agree, dfl  # noqa: E402
from peers.proc import measure  # noqa: E402

_DFL_LINE = re.compile(
    r">> -?\w+\Z"  # fact
    r"|\w+: (-?\w+(, -?\w+)*)? ?(->|=>|~>) -?\w+\Z"  # rule
    r"|\w+ > \w+\Z"  # superiority
)


@pytest.mark.parametrize("family", families.FAMILIES)
def test_dfl_is_the_ddl_text_with_dfl_negation(family: str) -> None:
    t = families.build(family, *families.for_size(family, 120))
    text = dfl.theory(t)
    lines = text.splitlines()
    assert all(_DFL_LINE.match(ln) for ln in lines), [ln for ln in lines if not _DFL_LINE.match(ln)][:3]
    assert len(lines) == len(t.facts) + len(t.rules) + len(t.superiority)
    # the families use only what both languages share: DDL text, with "~a" written "-a"
    assert text == re.sub(r"~(?!>)", "-", printer.theory(t))


def test_dfl_writes_every_rule_kind_and_refuses_modes() -> None:
    a, b = GLit("a"), GLit("b")
    rules = (GRule("s", "s", Kind.STRICT, None, (GBody(a),), (b,)),
             GRule("r", "r", Kind.DEFEASIBLE, None, (), (b.complement(),)),
             GRule("d", "d", Kind.DEFEATER, None, (GBody(a), GBody(b)), (a.complement(),)))
    text = dfl.theory(Theory(facts=(a,), rules=rules, superiority=(("s", "r"),)))
    assert text.splitlines() == [">> a", "s: a -> b", "r: => -b", "d: a, b ~> -a", "s > r"]
    modal = GRule("o", "o", Kind.DEFEASIBLE, "O", (), (a,))
    with pytest.raises(ValueError, match="modal"):
        dfl.theory(Theory(rules=(modal,)))
    with pytest.raises(ValueError, match="DFL"):
        dfl.theory(Theory(facts=(GLit("in_cell(4)"),)))


def test_spindle_options_follow_the_semantics() -> None:
    assert dfl.options({}) == {}
    assert dfl.options({"ambiguity": "propagation"}) == {"reasoner.ambiguityPropagation": "true"}
    assert dfl.options({"well_founded": True}) == {"reasoner.wellFoundedSemantics": "true"}
    assert dfl.options({"team_defeat": False}) is None
    assert dfl.to_ddlc_key("-a0") == "~a0" and dfl.to_ddlc_key("a0") == "a0"


def test_measure_reports_the_child_and_kills_it_at_the_limit() -> None:
    burn = "x = bytearray(64 << 20); s = sum(range(3_000_000)); print(s)"
    p = measure([sys.executable, "-c", burn], timeout=60)
    assert p.returncode == 0 and not p.timed_out and p.stdout.strip() == str(sum(range(3_000_000)))
    assert p.cpu_s > 0 and p.wall_s >= p.cpu_s * 0.5 and p.peak_mb > 64
    slow = measure([sys.executable, "-c", "import time; time.sleep(30)"], timeout=0.5)
    assert slow.timed_out and slow.returncode != 0 and slow.wall_s < 10


@pytest.mark.skipif(not os.environ.get("DDLC_SPINDLE_BUILD"), reason="DDLC_SPINDLE_BUILD not set")
@pytest.mark.parametrize("row", [r for r in ROWS if dfl.options(r[2]) is not None], ids=lambda r: r[0])
def test_native_and_spindle_agree(row: tuple[str, str, dict]) -> None:
    name, fam, sem = row
    a = agree.compare(name, fam, sem, 60, os.environ["DDLC_SPINDLE_BUILD"])
    assert not isinstance(a, str), a
    assert a.compared > 0 and a.ok, (a.plus_d, sorted(a.differ.items())[:3])
