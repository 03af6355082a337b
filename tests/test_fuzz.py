"""Grammar-aware fuzzing of the front end (issue 13, item 6).

Lawsets are made by mutating lines of the shipped lawsets and of a seed that uses every
statement form: token swaps, operator insertions, long integers and names, NUL bytes, invalid
UTF-8, include tricks, deep nesting, duplicated heads, long superiority chains, huge domains.
Each goes through the API (``analyse``; ``load_lawset`` and the native reasoner when it loads)
and a share through the CLI (``ddlc check`` / ``ddlc reason``); the only exception allowed is
:class:`DdlcError` (the CLI: exit 0 or 1), and no input may take longer than ``BOUND`` seconds.
The generator is seeded, so a failure names an input that can be rebuilt.
"""

from __future__ import annotations

import os
import random
import re
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ddlc.cli import app
from ddlc.errors import DdlcError
from ddlc.lang.lawset import analyse, load_lawset
from ddlc.resources import data_path

N_API = 2000
N_CLI = 100
BOUND = 10.0  # seconds per input: generous, a hang guard, not a speed test

SEED = """domain cell = 0..8
domain colour = {white, yellow, green, red}
input cube, sign(colour), in_cell(cell)
pred near(cell, cell), exit_cell(cell)
>> exit_cell(3)
conflict sign(green), sign(red)
@source "seed rule"
@allow W201
R1: cube => [O] ~in_cell(4)
R2: sign(green) => [P] in_cell(4)
R3: sign(red), in_cell(C) => [O] ~in_cell(C) (x) exit_cell(C)
R4: ~[O] in_cell(4), [P] ~cube, [F] in_cell(0) => [O] stop
R5: in_cell(C), near(C, D) -> reach(D)
d1: sign(white) ~> ~stop
R2 > R1
R1 < R3.
"""

_TOKEN = re.compile(r"\s+|[A-Za-z_][A-Za-z0-9_]*|-?\d+|=>|->|~>|>>|\[\s*[OPF]\s*\]|\(x\)|\.\.|.", re.S)
OPERATORS = ["=>", "->", "~>", ">", "<", ">>", ":", ",", "~", "-", "(", ")", "[O]", "[F]", "(x)", "⊗",
             "..", "=", "{", "}", "@", '"', ".", "#", "%", "¬", "⇒"]


def _seeds() -> list[list[str]]:
    out = [SEED.splitlines()]
    for name in ("paper.ddl", "paper-r11.ddl"):
        lines = [ln for ln in data_path("lawsets", name).read_text().splitlines()
                 if ln.strip() and not ln.startswith("#")]
        out.append(lines)
    return out


def _mutate_line(rng: random.Random, line: str) -> str:
    toks = _TOKEN.findall(line) or [line]
    op = rng.randrange(8)
    i = rng.randrange(len(toks))
    if op == 0 and len(toks) > 1:  # token swap
        j = rng.randrange(len(toks))
        toks[i], toks[j] = toks[j], toks[i]
    elif op == 1:  # operator insertion
        toks.insert(i, rng.choice(OPERATORS))
    elif op == 2:  # token deletion
        del toks[i]
    elif op == 3:  # long integer
        toks.insert(i, rng.choice(["9" * rng.choice([19, 400, 5000]), "-" + "1" * 4400, "0" * 30]))
    elif op == 4:  # long name
        toks.insert(i, rng.choice("abXz_") * rng.choice([100, 5000, 20_000]))
    elif op == 5:  # a NUL byte or another control character
        toks.insert(i, rng.choice(["\x00", "\x0b", "\u00a0", "\ufeff", "\u202e", "\r"]))
    elif op == 6:  # deep nesting
        k = rng.choice([50, 1000, 20_000])
        toks.insert(i, rng.choice(["(" * k, "[" * k, "(" * k + ")" * k, "p(" * k]))
    else:  # token duplication
        toks.insert(i, toks[i] * rng.choice([2, 3, 50]))
    return "".join(toks)


def _include_trick(rng: random.Random, tmp: Path, me: str) -> str:
    target = rng.choice([
        "/dev/zero", "/dev/null", "a\x00b.ddl", "x" * 5000 + ".ddl", me, "missing.ddl", ".", "fifo.ddl",
        "child.ddl", "/proc/self/fd/0", "../" * 300 + "etc/passwd", "",
    ])
    return f'include "{target}"'


def make_lawset(rng: random.Random, tmp: Path, k: int) -> Path:
    """Lawset number ``k``: a mutated seed, written to ``tmp`` (text or raw bytes)."""
    lines = list(rng.choice(_seeds()))
    if len(lines) > 12:
        start = rng.randrange(len(lines) - 8)
        lines = lines[start : start + rng.randint(4, 12)]
    for _ in range(rng.randint(1, 3)):
        what = rng.randrange(10)
        pos = rng.randrange(len(lines) + 1)
        if what <= 4 and lines:
            j = rng.randrange(len(lines))
            lines[j] = _mutate_line(rng, lines[j])
        elif what == 5:
            lines.insert(pos, _include_trick(rng, tmp, f"f{k}.ddl"))
        elif what == 6:  # duplicated heads: many rules for p and ~p (big ones rarely: CI time)
            n = rng.choice([10, 50]) if rng.random() < 0.9 else rng.choice([300, 1000])
            lines += [f"h{k}_{i}: => {'~' if i % 2 else ''}p" for i in range(n)]
        elif what == 7:  # long superiority chain (sometimes closing a cycle)
            n = rng.choice([20, 100]) if rng.random() < 0.9 else 1000
            lines += [f"c{i}: => {'~' if i % 2 else ''}q" for i in range(n)]
            lines += [f"c{i} > c{i + 1}" for i in range(n - 1)]
            if rng.random() < 0.3:
                lines.append(f"c{n - 1} > c0")
        elif what == 8:  # huge domains and high-arity predicates
            size = rng.choice(["0..99", "0..100000", "0..99999999999", "-5..-9"])
            lines += [f"domain big = {size}", "pred hi(big, big, big)", "input hi(big, big, big)",
                      "H1: hi(A, B, C) => lo(A, B, C)"]
        elif lines:  # line duplicated or deleted
            j = rng.randrange(len(lines))
            if rng.random() < 0.5:
                lines.insert(j, lines[j])
            else:
                del lines[j]
    path = tmp / f"f{k}.ddl"
    data = ("\n".join(lines) + "\n").encode("utf-8")
    if rng.random() < 0.05:  # invalid UTF-8
        at = rng.randrange(len(data) + 1)
        data = data[:at] + rng.choice([b"\xff", b"\xc3", b"\xed\xa0\x80", b"\x80\x80"]) + data[at:]
    path.write_bytes(data)
    return path


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> tuple[Path, random.Random]:
    tmp = tmp_path_factory.mktemp("fuzz")
    (tmp / "child.ddl").write_text('cc: => child\ninclude "child.ddl"\n')
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp / "fifo.ddl")
    return tmp, random.Random(13)


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    took = time.perf_counter() - t0
    return out, took


def _through_api(path: Path, check_load: bool = True) -> None:
    from ddlc.reason import Reasoner

    law, took = _timed(analyse, path)
    assert took < BOUND, f"analyse({path}) took {took:.1f} s"
    if not law.ok:
        if check_load:
            with pytest.raises(DdlcError):
                load_lawset(path)
        return
    law.render_diagnostics()
    t0 = time.perf_counter()
    reasoner = Reasoner(law)
    reasoner.reason([])
    inputs = list(law.theory.inputs)[:5]
    reasoner.reason(inputs)
    took = time.perf_counter() - t0
    assert took < BOUND, f"reasoning on {path} took {took:.1f} s"


def test_fuzz_api(corpus):
    tmp, rng = corpus
    for k in range(N_API):
        path = make_lawset(rng, tmp, k)
        try:
            _through_api(path, check_load=k % 10 == 0)
        except DdlcError:
            pass
        except BaseException as e:  # name the input that failed
            raise AssertionError(f"input {k} ({path}): {type(e).__name__}: {e}"[:2000]) from e
        finally:
            path.unlink()


def test_fuzz_cli(corpus):
    tmp, _ = corpus
    rng = random.Random(1313)
    runner = CliRunner()
    for k in range(N_CLI):
        path = make_lawset(rng, tmp, 100_000 + k)
        args = ["check", str(path)] if k % 2 else ["reason", str(path), "--fact", "cube"]
        t0 = time.perf_counter()
        r = runner.invoke(app, args)
        took = time.perf_counter() - t0
        assert took < BOUND, f"ddlc {' '.join(args)} took {took:.1f} s"
        ok_exit = isinstance(r.exception, (SystemExit, DdlcError)) or r.exception is None
        assert ok_exit and r.exit_code in (0, 1), (k, args, r.exit_code, repr(r.exception), r.output[-500:])
        assert "Traceback" not in r.output
        path.unlink()
