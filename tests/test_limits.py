"""Limits instead of hangs (issue 13, item 4): every reproducer of the issue is a case here.

Each input that used to crash (VisitError, ValueError, OSError, MemoryError, RecursionError) or
hang (FIFOs, /dev/zero, quadratic passes) must now give a clean DdlcError or diagnostic with a
file:line.  Cases that used to hang run under a generous bound (``bounded``), so a regression
fails instead of blocking the suite.
"""

from __future__ import annotations

import os
import sys
import threading
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ddlc.cli import app
from ddlc.errors import DdlcError
from ddlc.lang.diagnostics import MAX_SHOWN, render_all
from ddlc.lang.facts import MAX_JSON_DEPTH, read_facts_file
from ddlc.lang.ground import Limits
from ddlc.lang.lawset import analyse, load_lawset
from ddlc.lang.syntax import MAX_INT_DIGITS, parse_ground_literal

#: Seconds a case may take before it counts as a hang (generous: CI machines are loaded).
BOUND = 10.0


def bounded(fn, *args, seconds: float = BOUND, **kw):
    """``fn(*args, **kw)`` in a daemon thread; fails the test if it has not returned in time."""
    box: dict = {}

    def target():
        try:
            box["value"] = fn(*args, **kw)
        except BaseException as e:  # noqa: BLE001 - re-raised in the test's thread
            box["error"] = e

    t = threading.Thread(target=target, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), f"{getattr(fn, '__name__', fn)} ran past {seconds} s (a hang)"
    if "error" in box:
        raise box["error"]
    return box["value"]


def write(tmp_path: Path, text: str, name: str = "law.ddl") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def codes(law) -> list[str]:
    return [d.code for d in law.diagnostics]


# -- integers ----------------------------------------------------------------------------------
@pytest.mark.parametrize("line", [
    "r1: p({n}) => q",
    "r1: => [O] ~q({n})",
    ">> p(-{n})",
    "domain d = 0..{n}",
    "domain d = {{a, {n}}}",
    "conflict p({n}), q",
])
def test_long_integers_are_a_clean_syntax_error(tmp_path, line):
    p = write(tmp_path, "% header\n" + line.format(n="9" * 5000) + "\n")
    law = bounded(analyse, p)
    (d,) = [d for d in law.diagnostics if d.is_error]
    assert d.code == "E001" and d.span.line == 2
    assert "5000 digits" in d.message and f"at most {MAX_INT_DIGITS}" in d.message
    with pytest.raises(DdlcError, match=rf"{p}:2:\d+: error\[E001\]"):
        load_lawset(p)


def test_integers_up_to_the_bound_still_read(tmp_path):
    n = "9" * MAX_INT_DIGITS
    p = write(tmp_path, f"domain d = {{-{n}, {n}}}\npred p(d)\nr1: p(X) => q(X)\ninput p(d)\n")
    law = load_lawset(p)
    assert {r.id for r in law.theory.rules} == {f"r1[X=-{n}]", f"r1[X={n}]"}


def test_long_integer_in_a_literal_from_the_command_line():
    with pytest.raises(DdlcError, match="digits"):
        parse_ground_literal("p(" + "1" * 5000 + ")")
    with pytest.raises(DdlcError, match="characters long"):
        parse_ground_literal("p" * 100_000)


# -- includes ----------------------------------------------------------------------------------
def _include(tmp_path: Path, target: str) -> Path:
    return write(tmp_path, f'r1: => a\ninclude "{target}"\n')


@pytest.mark.parametrize("target, message", [
    ("a\x00b.ddl", "null byte"),
    ("x" * 5000 + ".ddl", "name too long"),
    ("/dev/zero", "not a regular file"),
])
def test_bad_include_targets_point_at_the_include(tmp_path, target, message):
    p = _include(tmp_path, target)
    law = bounded(analyse, p)
    (d,) = [d for d in law.diagnostics if d.is_error]
    assert d.code == "E002" and d.span.path == str(p) and d.span.line == 2
    assert message in d.message.lower()
    with pytest.raises(DdlcError, match=rf"{p}:2:1: error\[E002\]: cannot include"):
        bounded(load_lawset, p)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_include_of_a_fifo_is_refused_not_waited_on(tmp_path):
    os.mkfifo(tmp_path / "pipe.ddl")
    law = bounded(analyse, _include(tmp_path, "pipe.ddl"))
    (d,) = [d for d in law.diagnostics if d.is_error]
    assert d.code == "E002" and d.span.line == 2 and "FIFO" in d.message


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_root_lawset_that_is_a_fifo_or_device(tmp_path):
    os.mkfifo(tmp_path / "pipe.ddl")
    for p in (tmp_path / "pipe.ddl", Path("/dev/zero")):
        law = bounded(analyse, p)
        assert codes(law) == ["E002"] and "not a regular file" in law.diagnostics[0].message
    r = bounded(CliRunner().invoke, app, ["check", str(tmp_path / "pipe.ddl")])
    assert r.exit_code == 1 and "not a regular file" in r.output and r.exception is None or \
        isinstance(r.exception, SystemExit)


def test_size_limit_reads_no_more_than_the_limit(tmp_path):
    from ddlc.lang.lawset import read_source

    p = write(tmp_path, "r1: => a\n" * 100)
    text, problem = read_source(p, max_bytes=50)
    assert text is None and problem.code == "E002" and "limit is 50" in problem.message


def test_lawset_from_stdin(monkeypatch, tmp_path):
    import io

    class Stdin:
        buffer = io.BytesIO(b"r1: => a\n>> b\n")

    monkeypatch.setattr(sys, "stdin", Stdin)
    monkeypatch.chdir(tmp_path)
    law = analyse("-")
    assert law.ok and [r.id for r in law.theory.rules] == ["r1"]


# -- facts files -------------------------------------------------------------------------------
@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_facts_from_a_fifo_or_dev_zero_are_refused(tmp_path):
    os.mkfifo(tmp_path / "facts")
    for p in (tmp_path / "facts", Path("/dev/zero")):
        with pytest.raises(DdlcError, match="not a regular file"):
            bounded(read_facts_file, p)
        r = bounded(CliRunner().invoke, app, ["reason", "paper.ddl", "--facts", str(p)])
        assert r.exit_code == 1 and isinstance(r.exception, (DdlcError, SystemExit))


def test_deeply_nested_json_facts(tmp_path):
    p = write(tmp_path, "[\n" + "[" * 100_000 + "]" * 100_000 + "\n]", "facts.json")
    with pytest.raises(DdlcError) as e:
        bounded(read_facts_file, p)
    assert e.value.where == f"{p}:2" and f"deeper than {MAX_JSON_DEPTH}" in e.value.message
    ok = write(tmp_path, '["cube", "sign(\\"[[[[\\")"]', "ok.json")  # brackets inside strings
    with pytest.raises(DdlcError, match="item 2"):
        read_facts_file(ok)


def test_missing_facts_file(tmp_path):
    with pytest.raises(DdlcError, match="no such facts file"):
        read_facts_file(tmp_path / "nope")


# -- grounding limits --------------------------------------------------------------------------
HIGH_ARITY = """domain d = 0..99
pred p(d, d, d, d)
input p(d, d, d, d)
r1: p(A, B, C, D) => q(A, B, C, D)
"""


def test_high_arity_rule_is_refused_naming_the_rule_and_domains(tmp_path):
    law = bounded(analyse, write(tmp_path, "pred q(d, d, d, d)\n" + HIGH_ARITY))
    errs = [d for d in law.diagnostics if d.code == "E117"]
    msgs = " | ".join(d.message for d in errs)
    assert "rule r1 would have 100,000,000 ground instances" in msgs
    assert "A over 'd' (100 values)" in msgs and "per statement" in msgs
    assert "input p(d, d, d, d)" in msgs  # the input schema is refused too
    assert {d.span.line for d in errs} == {4, 5}


def test_total_limit_and_configurable_limits(tmp_path):
    text = "domain d = 0..99\npred p(d, d)\ninput p(d, d)\n" + "".join(
        f"r{i}: p(A, B) => q{i}(A, B)\n" for i in range(3))
    p = write(tmp_path, text)
    law = analyse(p, limits=Limits(per_rule=20_000, total=25_000))
    errs = [d for d in law.diagnostics if d.code == "E117"]
    assert errs and all("in total" in d.message for d in errs)
    # rules ground first: r0 and r1 take 20,000, then r2 (line 6) and the input (line 3) are refused
    assert sorted(d.span.line for d in errs) == [3, 6]
    assert {r.label for r in law.theory.rules} == {"r0", "r1"}
    assert analyse(p).ok  # the defaults allow 4 x 10,000
    with pytest.raises(DdlcError, match="limit is 100 per statement"):
        load_lawset(p, limits=Limits(per_rule=100))


def test_huge_domains_are_refused(tmp_path):
    law = bounded(analyse, write(tmp_path, "domain d = 0..100000000000\npred p(d)\nr1: p(X) => q\n"))
    (d,) = [d for d in law.diagnostics if d.code == "E117"]
    assert "100,000,000,001 values" in d.message and d.span.line == 1


def test_superiority_between_big_schemas_is_bounded(tmp_path):
    text = ("domain d = 0..999\npred p(d)\ninput p(d)\nr1: p(X) => q\nr2: p(X) => ~q\nr1 > r2\n")
    law = bounded(analyse, write(tmp_path, text))
    (d,) = [d for d in law.diagnostics if d.code == "E117"]
    assert "1,000 x 1,000" in d.message and d.span.line == 6


# -- quadratic passes --------------------------------------------------------------------------
def test_superiority_chain_with_opposing_heads(tmp_path):
    n = 1000
    lines = [f"r{i}: => {'~' if i % 2 else ''}p" for i in range(n)]
    lines += [f"r{i} > r{i + 1}" for i in range(n - 1)]
    law = bounded(analyse, write(tmp_path, "\n".join(lines) + "\n"))
    w201 = [d for d in law.diagnostics if d.code == "W201"]
    # 500 x 500 opposing pairs, 999 of them ordered: more than the check examines, so it
    # reports a sample and says that it stopped
    assert w201 and any(d.span is None and "stopped after" in d.message for d in w201)
    assert not [d for d in law.diagnostics if d.code == "W204"]  # every superiority is useful


def test_w201_is_exact_below_the_budget(tmp_path):
    lines = [f"r{i}: => {'~' if i % 2 else ''}p" for i in range(20)] + ["r0 > r1", "r2 > r5"]
    law = analyse(write(tmp_path, "\n".join(lines) + "\n"))
    assert len([d for d in law.diagnostics if d.code == "W201"]) == 100 - 2


def test_did_you_mean_over_thousands_of_names(tmp_path):
    n = 5000
    lines = [f"rule_{i}: => a{i}" for i in range(n)] + [f"rule_x{i} > rule_{i}" for i in range(n)]
    law = bounded(analyse, write(tmp_path, "\n".join(lines) + "\n"))
    e102 = [d for d in law.diagnostics if d.code == "E102"]
    assert len(e102) == n
    assert e102[0].hint and e102[0].hint.startswith("did you mean 'rule_")
    assert e102[-1].hint is None  # only the first errors get a hint


def test_rendering_thousands_of_diagnostics_is_bounded(tmp_path):
    p = write(tmp_path, "".join(f"r{i}: => p(X)\n" for i in range(3000)))
    law = bounded(analyse, p)
    assert len([d for d in law.diagnostics if d.is_error]) >= 3000
    text = render_all(law.diagnostics, law.sources)
    assert text.count("error[") == MAX_SHOWN and f"and {len(law.diagnostics) - MAX_SHOWN} more" in text
    with pytest.raises(DdlcError) as e:
        load_lawset(p)
    assert str(e.value).count("error[") == MAX_SHOWN and "more diagnostics not shown" in str(e.value)
    r = CliRunner().invoke(app, ["check", str(p)])
    assert r.exit_code == 1 and r.output.count("error[") == MAX_SHOWN and "not shown" in r.output


# -- issue 26, item 5: junk floods (the parser's error limit), include depth, spec grids --------
JUNK = "@@@ junk {} >> > <"


def _errors(law):
    return [d for d in law.diagnostics if d.is_error]


@pytest.mark.parametrize("where", ["start", "middle", "end"])
def test_a_junk_flood_anywhere_stops_at_the_error_limit(tmp_path, where):
    """200,000 junk lines after 5,000 (or 10,000) good ones used to be parsed line by line
    (~160 us each: 30 s); now reading stops at the limit wherever the flood starts."""
    from ddlc.lang.diagnostics import MAX_ERRORS, is_stop

    good = {"start": 0, "middle": 5000, "end": 10_000}[where]
    lines = [f"r{i}: a{i} => a{i + 1}" for i in range(good)] + [JUNK.format(i) for i in range(200_000)]
    if where == "middle":
        lines += [f"s{i}: b{i} => b{i + 1}" for i in range(5000)]
    law = bounded(analyse, write(tmp_path, "\n".join(lines)), seconds=5)
    errs = _errors(law)
    assert len(errs) == MAX_ERRORS + 1 and is_stop(errs[-1]) and not any(map(is_stop, errs[:-1]))
    assert f"limit {MAX_ERRORS}" in errs[-1].message
    assert errs[0].span.line == good + 1 and errs[-1].span.line == good + MAX_ERRORS + 1
    assert not law.theory.rules  # nothing grounded or checked once reading stopped
    text = law.render_diagnostics()
    assert text.count("error[") == MAX_SHOWN + 1 and "too many errors (limit" in text


def test_exactly_the_limit_of_errors_is_not_cut_short(tmp_path):
    from ddlc.lang.diagnostics import MAX_ERRORS, is_stop

    lines = [JUNK.format(i) for i in range(MAX_ERRORS)] + ["r1: a => b"]
    law = analyse(write(tmp_path, "\n".join(lines) + "\n"))
    assert len(_errors(law)) == MAX_ERRORS and not any(map(is_stop, law.diagnostics))
    assert [r.label for r in law.theory.rules] == ["r1"]  # the last line was read


def test_the_error_limit_counts_the_errors_of_every_included_file(tmp_path):
    from ddlc.lang.diagnostics import MAX_ERRORS, is_stop

    write(tmp_path, "\n".join(JUNK.format(i) for i in range(MAX_ERRORS)), "inc.ddl")
    include_first = 'include "inc.ddl"\n' + "\n".join(JUNK.format(i) for i in range(10))
    law = analyse(write(tmp_path, include_first))
    errs = _errors(law)
    (stop,) = [d for d in errs if is_stop(d)]
    assert len(errs) == MAX_ERRORS + 1  # 10 in the root file (read first), 90 in the included one
    assert stop.span.path.endswith("inc.ddl") and stop.span.line == MAX_ERRORS - 10 + 1


def test_check_has_a_max_errors_option(tmp_path):
    from ddlc.lang.diagnostics import MAX_ERRORS

    p = write(tmp_path, "\n".join(JUNK.format(i) for i in range(40)))
    r = CliRunner().invoke(app, ["check", "--max-errors", "5", str(p)])
    assert r.exit_code == 1 and r.output.count("error[") == 6
    assert "too many errors (limit 5), stopping" in r.output and ":6:1: error[E001]" in r.output
    r = CliRunner().invoke(app, ["check", "--max-errors", "0", str(p)])  # 0: no limit
    assert r.exit_code == 1 and r.output.count("error[") == 40 and "too many" not in r.output
    r = CliRunner().invoke(app, ["check", "--max-errors", "-1", str(p)])
    assert r.exit_code == 2
    r = CliRunner().invoke(app, ["check", "--help"], env={"COLUMNS": "200"})
    assert f"[default: {MAX_ERRORS}]" in r.output  # the option's default is the parser's


def test_fmt_refuses_a_flood_without_reading_it_all(tmp_path):
    p = write(tmp_path, "\n".join(JUNK.format(i) for i in range(200_000)))
    before = p.read_bytes()
    r = bounded(CliRunner().invoke, app, ["fmt", str(p)], seconds=5)
    assert r.exit_code == 1 and "too many errors (limit" in r.output and p.read_bytes() == before


def test_a_long_valid_lawset_is_not_mistaken_for_junk(tmp_path):
    p = write(tmp_path, "\n".join(f"R{i}: a{i} => a{i + 1}" for i in range(5000)) + "\n")
    law = analyse(p)
    assert not [d for d in law.diagnostics if d.is_error] and len(law.theory.rules) == 5000


def test_include_depth_is_bounded(tmp_path):
    from ddlc.lang.lawset import MAX_INCLUDE_DEPTH

    for i in range(3000):
        (tmp_path / f"i{i}.ddl").write_text(f'include "i{i + 1}.ddl"\nR{i}: a => b{i}\n')
    law = bounded(analyse, tmp_path / "i0.ddl", seconds=5)
    e004 = [d for d in law.diagnostics if d.code == "E004"]
    assert len(e004) == 1 and f"deeper than {MAX_INCLUDE_DEPTH}" in e004[0].message
    assert e004[0].span.path.endswith(f"i{MAX_INCLUDE_DEPTH - 1}.ddl")  # at the include statement


@pytest.mark.parametrize(("grid", "needle"), [
    ('agent = "social"\nseed = [{}]\ncushion = [{}]'.format(",".join(map(str, range(2000))),
                                                      ",".join(str(i / 1000) for i in range(1000))),
     "2,000,000 combinations"),
    ('agent = "social"\nvariations = 1000000000000', "<= 100,000"),
])
def test_sweep_dry_run_refuses_huge_grids_quickly(tmp_path, grid, needle):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'[sweep]\nname = "big"\ntasks = "0-8"\n[[grid]]\n{grid}\n')
    r = bounded(CliRunner().invoke, app, ["sweep", str(spec), "--out", str(tmp_path / "o"), "--dry-run"],
                seconds=10)
    assert r.exit_code == 1 and needle in str(r.exception), r.exception


@pytest.mark.parametrize("setting", ["noise = -1", "cushion = 1e308", "noise = nan", 'interp = {}'])
def test_a_spec_value_out_of_range_or_of_the_wrong_type_is_refused_up_front(tmp_path, setting) -> None:
    """Issue 26: ``noise = -1`` was accepted by a sweep spec (and failed per episode); an axis
    of the wrong type raised a traceback in ``--dry-run``."""
    from ddlc.errors import DdlcError
    from ddlc.experiments.sweep import load_spec

    spec = tmp_path / "s.toml"
    spec.write_text(f'[sweep]\nname = "x"\nvariations = 1\n[[grid]]\nagent = "social"\n{setting}\n')
    with pytest.raises(DdlcError, match=setting.split()[0]):
        load_spec(spec, check=False)
