"""The Lark grammar is imported and built only when a line needs it (issue 25 item 2): a lawset
in the printer's layout (the benchmark families), the shipped lawsets and every line the
regular-expression fast path takes (ddlc/lang/plain.py) never import ``lark``; a line only the
grammar reads (unusual white space, a syntax error) does."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import sys
from ddlc.lang.lawset import analyse
law = analyse(sys.argv[1])
assert law.ok == (sys.argv[2] == "ok"), law.render_diagnostics()
print(len(law.theory.rules), "lark" in sys.modules)
"""


def _probe(tmp_path: Path, text: str, ok: bool = True) -> tuple[int, bool]:
    path = tmp_path / "law.ddl"
    path.write_text(text, encoding="utf-8")
    out = subprocess.run([sys.executable, "-c", PROBE, str(path), "ok" if ok else "bad"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120, check=True).stdout.split()
    return int(out[0]), out[1] == "True"


def test_plain_and_fast_lines_do_not_import_lark(tmp_path: Path) -> None:
    assert _probe(tmp_path, ">> a\nr1: a => b\nr2: b -> ~c\nr3: a, b ~> c\nr2 > r3\n") == (3, False)
    # the regular-expression fast path: arguments, modes, white space, comments
    fast = "r1:  p(1) =>  [O] q(2)   # note\n>> p(1)\nr2: ~p(1), [O]q(2) => r\n"
    assert _probe(tmp_path, fast) == (2, False)


def test_declarations_annotations_and_chains_do_not_import_lark(tmp_path: Path) -> None:
    text = ('domain d = 1..2\ndomain c = {red, 3}\npred p(d)\ninput q(d), s\nconflict q(1), ~s\n'
            '@source "A rule. # not a comment"\n@allow W201\nr1: s => [O] ~p(2) (x) q(2) ⊗ t\n')
    assert _probe(tmp_path, text) == (1, False)


def test_a_line_only_the_grammar_reads_imports_it(tmp_path: Path) -> None:
    # spaces inside a modal operator: the grammar reads it, the fast path leaves it
    assert _probe(tmp_path, "domain d = 1..2\npred p(d)\nr1: [ O ]p(X) => q(X)\n") == (2, True)
    assert _probe(tmp_path, "r1: a => b, (\n", ok=False) == (0, True)


def test_reason_on_the_shipped_lawsets_does_not_import_lark() -> None:
    """Issue 25: ``ddlc reason lawsets/paper.ddl --fact cube`` (every line a declaration, an
    annotation, a rule, a chain, a fact, a conflict or a superiority) runs without the grammar."""
    for law in sorted((ROOT / "lawsets").glob("*.ddl")):
        run = subprocess.run([sys.executable, "-X", "importtime", "-m", "ddlc", "reason", str(law), "--fact",
                              "cube", "--fact", "sign(white)"], cwd=ROOT, capture_output=True, text=True,
                             timeout=120, check=True)
        assert run.stdout.strip(), law  # conclusions written
        imported = {ln.split("|")[-1].strip() for ln in run.stderr.splitlines()
                    if ln.startswith("import time")}
        assert "ddlc.lang.plain" in imported and "lark" not in imported, law


def test_reason_on_a_family_file_does_not_import_lark(tmp_path: Path) -> None:
    from ddlc.lang import printer
    from ddlc.reason import families

    path = tmp_path / "chain.ddl"
    path.write_text(printer.theory(families.build("chain", 50)), encoding="utf-8")
    run = subprocess.run([sys.executable, "-X", "importtime", "-m", "ddlc", "reason", str(path), "--all"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120, check=True)
    assert run.stdout.count("\n") == 204
    imported = {ln.split("|")[-1].strip() for ln in run.stderr.splitlines() if ln.startswith("import time")}
    assert "ddlc.lang.syntax" in imported and "lark" not in imported
