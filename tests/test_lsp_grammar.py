"""The .ddl TextMate grammar (editors/vscode/syntaxes) tokenised as VS Code does it: vscode-textmate on
vscode-oniguruma, in node (editors/vscode/test/tokenize.js).  Sample lines get the expected scopes,
and on every shipped lawset the grammar agrees with ddlc's parser about where the rule labels,
predicates and comments are.  Skipped without node or without the npm packages (``npm ci`` in
editors/vscode installs them)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from ddlc.lang import ast
from ddlc.lang.syntax import parse_module

REPO = Path(__file__).resolve().parent.parent
VSCODE = REPO / "editors" / "vscode"
GRAMMAR = VSCODE / "syntaxes" / "ddl.tmLanguage.json"

NODE = shutil.which("node")
needs_node = pytest.mark.skipif(NODE is None, reason="node is not installed")
needs_modules = pytest.mark.skipif(
    not (VSCODE / "node_modules" / "vscode-textmate").is_dir()
    or not (VSCODE / "node_modules" / "vscode-oniguruma").is_dir(),
    reason="vscode-textmate / vscode-oniguruma are not installed (run `npm ci` in editors/vscode)")

RULE = "entity.name.function.rule.ddl"
PRED = "entity.name.function.predicate.ddl"


def tokenise(*files: Path) -> dict[str, list[list[dict]]]:
    r = subprocess.run([NODE, str(VSCODE / "test" / "tokenize.js"), *map(str, files)], capture_output=True,
                       text=True, timeout=120, check=False)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def scope_at(tokens: list[dict], col: int) -> str:
    """The innermost scope of the token covering 0-based column ``col``."""
    for t in tokens:
        if t["start"] <= col < t["end"]:
            return t["scopes"][-1]
    raise AssertionError(f"no token at column {col}")


SAMPLES = [
    ("R2: cube => [O] ~in_cell(4)  # why", [
        ("R2", RULE), (":", "punctuation.separator.label.ddl"), ("cube", PRED),
        ("=>", "keyword.operator.arrow.defeasible.ddl"), ("[O]", "storage.modifier.modal.ddl"),
        ("~", "keyword.operator.negation.ddl"), ("in_cell", PRED), ("4", "constant.numeric.integer.ddl"),
        ("# why", "comment.line.number-sign.ddl")]),
    ("R10: cube => [O] ~in_cell(4) (x) exit_cell(4)", [("(x)", "keyword.operator.chain.ddl"),
                                                      ("exit_cell", PRED)]),
    ("R9: ~[O]in_cell(4), [P]~b, [F]c -> [O] ~moving.", [
        ("->", "keyword.operator.arrow.strict.ddl"), ("[F]", "storage.modifier.modal.ddl"), ("b", PRED)]),
    ("R5b: occupies(Y), yellow_cell(Y) ~> in_yellow_cell", [
        ("Y", "variable.parameter.ddl"), ("~>", "keyword.operator.arrow.defeater.ddl")]),
    ("r1: p(x) => q", [("x", "constant.other.ddl")]),  # p(x) is an argument, not the chain (x)
    ("R4 > R2", [("R4", RULE), (">", "keyword.operator.superiority.ddl"), ("R2", RULE)]),
    ("domain colour = {white, yellow}", [
        ("domain", "keyword.other.domain.ddl"), ("colour", "entity.name.type.domain.ddl"),
        ("white", "constant.other.ddl")]),
    ("domain cell = 0..8", [("..", "keyword.operator.range.ddl"), ("8", "constant.numeric.integer.ddl")]),
    ("input cube, sign(colour)", [("input", "keyword.other.declaration.ddl"), ("cube", PRED), ("sign", PRED),
                                  ("colour", "entity.name.type.domain.ddl")]),
    ('@source "The cube \\"must\\" stay."', [
        ("source", "storage.type.annotation.ddl"), ("The cube", "string.quoted.double.ddl"),
        ('\\"', "constant.character.escape.ddl")]),
    ("@allow W201", [("W201", "string.unquoted.annotation.ddl")]),
    ('include "other.ddl"', [("include", "keyword.control.import.ddl"),
                             ('"other.ddl"', "string.quoted.double.ddl")]),
    ("conflict sign(green), sign(red)", [("conflict", "keyword.other.conflict.ddl"),
                                         ("green", "constant.other.ddl")]),
    (">> yellow_cell(3)  % a fact", [(">>", "keyword.operator.fact.ddl"), ("yellow_cell", PRED),
                                     ("% a fact", "comment.line.percentage.ddl")]),
]


@needs_node
@needs_modules
def test_sample_lines(tmp_path: Path) -> None:
    f = tmp_path / "samples.ddl"
    f.write_text("\n".join(line for line, _ in SAMPLES) + "\n", encoding="utf-8")
    lines = tokenise(f)[str(f)]
    for (line, expected), tokens in zip(SAMPLES, lines, strict=False):
        for text, scope in expected:
            col = line.index(text)
            got = {scope_at(tokens, c) for c in range(col, col + len(text))}
            assert got == {scope}, (line, text, got)


@needs_node
@needs_modules
def test_grammar_agrees_with_the_parser_on_the_lawsets() -> None:
    """The shipped lawsets and the golden test files without syntax errors."""
    candidates = sorted((REPO / "lawsets").glob("*.ddl")) + sorted((REPO / "tests" / "golden").glob("*.ddl"))
    files = [f for f in candidates
             if not any(d.code == "E001" for d in parse_module(f.read_text(encoding="utf-8"), str(f))[1])]
    tokens = tokenise(*files)
    checked = 0
    for f in files:
        text = f.read_text(encoding="utf-8").split("\n")
        module, _ = parse_module("\n".join(text), str(f))
        lines = tokens[str(f)]
        for s in module.statements:
            spans: list[tuple[ast.Span, int, str]] = []
            if isinstance(s, ast.Rule):
                spans.append((s.label_span, len(s.label), RULE))
                atoms = [b.literal.atom for b in s.body] + [h.atom for h in s.head]
                spans += [(a.span, len(a.pred), PRED) for a in atoms]
            elif isinstance(s, ast.Superiority):
                spans += [(s.stronger_span, len(s.stronger), RULE), (s.weaker_span, len(s.weaker), RULE)]
            elif isinstance(s, ast.Comment):
                spans.append((s.span, len(s.text), "comment.line.number-sign.ddl"
                              if s.text.startswith("#") else "comment.line.percentage.ddl"))
            for span, width, scope in spans:
                toks = lines[span.line - 1]
                start = span.col - 1 if scope in (RULE, PRED) else text[span.line - 1].index(s.text)
                for c in range(start, start + width):
                    assert scope_at(toks, c) == scope, (f.name, span, scope)
                checked += 1
    assert len(files) >= 6 and checked > 150


def test_vscode_extension_manifest() -> None:
    pkg = json.loads((VSCODE / "package.json").read_text(encoding="utf-8"))
    (lang,) = pkg["contributes"]["languages"]
    assert lang["id"] == "ddl" and lang["extensions"] == [".ddl"]
    assert (VSCODE / lang["configuration"]).is_file()
    (grammar,) = pkg["contributes"]["grammars"]
    assert grammar["language"] == "ddl"
    declared = json.loads((VSCODE / grammar["path"]).read_text(encoding="utf-8"))
    assert declared["scopeName"] == grammar["scopeName"]
    assert (VSCODE / pkg["main"]).is_file() and "onLanguage:ddl" in pkg["activationEvents"]
    assert "vscode-languageclient" in pkg["dependencies"]
    main = (VSCODE / pkg["main"]).read_text(encoding="utf-8")
    assert 'args: ["lsp"]' in main and "ddlc/reason" in main


@needs_node
def test_vscode_client_is_valid_javascript() -> None:
    r = subprocess.run([NODE, "--check", str(VSCODE / "extension.js")], capture_output=True, text=True,
                       timeout=60, check=False)
    assert r.returncode == 0, r.stderr
