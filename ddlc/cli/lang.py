"""Language commands: ``ddlc check``, ``ddlc fmt``, ``ddlc inputs``, ``ddlc dump``."""

from __future__ import annotations

import json
import sys
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from ddlc.cli.app import app
from ddlc.lang import printer
from ddlc.lang.diagnostics import CODES, render, render_all, summary
from ddlc.lang.lawset import analyse, read_source
from ddlc.lang.syntax import parse_module


class Format(str, Enum):
    human = "human"
    json = "json"


class Stage(str, Enum):
    ast = "ast"
    ground = "ground"


def _shipped_default() -> list[Path]:
    from ddlc.resources import data_path

    return [data_path("lawsets", "paper.ddl"), data_path("lawsets", "paper-r11.ddl")]


@app.command()
def check(
    lawsets: list[Path] = typer.Argument(None, help="Lawset files (default: the bundled paper lawsets)."),
    fmt: Format = typer.Option(Format.human, "--format", help="Output format."),
    allow: list[str] = typer.Option([], "--allow", "-A", help="Silence a warning code (repeatable)."),
    werror: bool = typer.Option(False, "--werror", help="Treat warnings as errors."),
) -> None:
    """Check lawsets like a compiler: every error and warning of each file, with line and column.

    Exit code 0 when clean, 1 when a lawset has errors, 2 on misuse of the command line.
    """
    paths = lawsets or _shipped_default()
    unknown = [c for c in allow if c not in CODES]
    if unknown:
        Console(stderr=True).print(f"error: unknown diagnostic code(s): {', '.join(unknown)}",
                                   markup=False)
        raise typer.Exit(2)
    failed = False
    report = []
    out = Console(highlight=False, soft_wrap=True)
    for p in paths:
        law = analyse(p)
        diags = [d for d in law.diagnostics if d.code not in allow]
        bad = any(d.is_error or werror for d in diags)
        failed |= bad
        if fmt is Format.json:
            report.append({"path": str(p), "ok": not bad, "rules": len(law.theory.rules),
                           "diagnostics": [d.to_json() for d in diags]})
            continue
        if diags:
            out.print(render_all(diags, law.sources), markup=False)
        n_rules = len({r.label for r in law.theory.rules})
        status = "error" if bad else "ok"
        out.print(f"{p}: {status}: {n_rules} rules, {len(law.theory.rules)} ground; {summary(diags)}",
                  markup=False)
    if fmt is Format.json:
        print(json.dumps({"schema": "ddlc.check/1", "files": report}, indent=2))
    raise typer.Exit(1 if failed else 0)


@app.command()
def fmt(
    files: list[Path] = typer.Argument(..., help="Lawset files to format in place."),
    check_only: bool = typer.Option(False, "--check", help="Only report files that would change."),
    stdout: bool = typer.Option(False, "--stdout", help="Print the formatted text instead of writing."),
) -> None:
    """Rewrite lawsets in canonical form (comments kept).  A file with syntax errors is left untouched."""
    changed = 0
    failed = False
    for p in files:
        text, problem = read_source(p)
        if problem is not None:
            print(render(problem), file=sys.stderr)
            failed = True
            continue
        module, diags = parse_module(text, str(p))
        syntax = [d for d in diags if d.code == "E001"]
        if syntax:
            print(render_all(syntax, {str(p): text.split("\n")}), file=sys.stderr)
            print(f"{p}: not formatted (syntax errors)", file=sys.stderr)
            failed = True
            continue
        new = printer.module(module)
        if stdout:
            sys.stdout.write(new)
            continue
        if new != text:
            changed += 1
            if check_only:
                print(f"{p}: would reformat")
            else:
                tmp = p.with_name(p.name + ".ddlc-fmt.tmp")
                tmp.write_text(new, encoding="utf-8")
                tmp.replace(p)
                print(f"{p}: reformatted")
    if failed:
        raise typer.Exit(1)
    if check_only and changed:
        raise typer.Exit(1)


@app.command()
def inputs(
    lawset: Path = typer.Argument(..., help="Lawset file."),
    as_json: bool = typer.Option(False, "--json", help="JSON output."),
) -> None:
    """List the atoms a lawset needs from perception each step (the probes a deployment needs)."""
    law = analyse(lawset)
    errors = [d for d in law.diagnostics if d.is_error]
    if errors:
        print(render_all(errors, law.sources), file=sys.stderr)
        raise typer.Exit(1)
    readers: dict[str, set[str]] = {}
    for r in law.theory.rules:
        for b in r.body:
            if b.modal is None:  # modal body elements read conclusions, not perception
                readers.setdefault(b.lit.atom, set()).add(r.label)
        for h in r.head[:-1]:  # a chain reads whether its earlier elements were violated
            readers.setdefault(h.atom, set()).add(r.label)
    rows = []
    for key, sig in law.inputs.items():
        atoms = [a for a in law.theory.inputs if a == sig.pred or a.startswith(sig.pred + "(")]
        used = sorted({lab for a in atoms for lab in readers.get(a, ())})
        doms = {d: [str(v) for v in law.declarations.members(d)] for d in sig.domains}
        rows.append({"input": str(sig), "signature": key, "domains": doms, "ground_atoms": len(atoms),
                     "read_by": used})
    if as_json:
        print(json.dumps({"schema": "ddlc.inputs/1", "lawset": str(lawset), "inputs": rows}, indent=2))
        return
    table = Table(title=f"Perception inputs of {lawset}")
    for col in ("input", "values", "ground atoms", "read by rules"):
        table.add_column(col)
    for row in rows:
        values = "; ".join(f"{d}: {', '.join(v) if len(v) <= 9 else f'{v[0]}..{v[-1]}'}"
                           for d, v in row["domains"].items())
        table.add_row(row["input"], values or "-", str(row["ground_atoms"]),
                      ", ".join(row["read_by"]) or "(none: used by the compiler only)")
    Console().print(table)


@app.command()
def dump(
    lawset: Path = typer.Argument(..., help="Lawset file."),
    stage: Stage = typer.Option(Stage.ground, "--stage", help="Which intermediate form to print."),
) -> None:
    """Print an intermediate form: the AST or the ground theory."""
    law = analyse(lawset)
    if stage is Stage.ast:
        for m in law.modules:
            print(f"# module {m.path}")
            for s in m.statements:
                print(repr(s))
        return
    errors = [d for d in law.diagnostics if d.is_error]
    if errors:
        print(render_all(errors, law.sources), file=sys.stderr)
        raise typer.Exit(1)
    t = law.theory
    for f in t.facts:
        print(f">> {f}")
    for r in t.rules:
        print(r)
    for a, b in t.superiority:
        print(f"{a} > {b}")
    for a, b in t.conflicts:
        print(f"conflict {a}, {b}")
    print(f"input {', '.join(t.inputs)}")

