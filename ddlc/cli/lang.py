"""Language commands: ``ddlc check``, ``ddlc fmt``, ``ddlc inputs``, ``ddlc dump``."""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from ddlc.cli.apps import app
from ddlc.cli.output import FORMAT, JSON, Format, error, pick, pick_table, print_json, write_csv


class Stage(str, Enum):
    ast = "ast"
    ground = "ground"


def _shipped_default() -> list[Path]:
    from ddlc.resources import data_path

    return [data_path("lawsets", "paper.ddl"), data_path("lawsets", "paper-r11.ddl")]


def _lawset_path(p: Path) -> Path:
    """A lawset named on the command line: the file, else the shipped lawset of that name."""
    from ddlc.resources import find_shipped

    return find_shipped("lawsets", p)


CHECK_TABLES = ("files", "diagnostics")


@app.command()
def check(
    lawsets: list[Path] = typer.Argument(
        None, help="Lawset files or shipped names (default: the bundled paper lawsets)."),
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
    table: str | None = typer.Option(
        None, "--table", help="With --format csv: which table, files (default) or diagnostics."),
    allow: list[str] = typer.Option([], "--allow", "-A", help="Silence a warning code (repeatable)."),
    werror: bool = typer.Option(False, "--werror", help="Treat warnings as errors."),
    max_errors: int = typer.Option(
        100, "--max-errors", min=0, max=10**7,
        help="Stop reading a lawset after this many errors (0: no limit)."),
) -> None:
    """Check lawsets like a compiler: every error and warning of each file, with line and column.

    Exit code 0 when clean, 1 when a lawset has errors, 2 on misuse of the command line.
    """
    from ddlc.lang.diagnostics import CODES, render_all, summary
    from ddlc.lang.lawset import analyse

    out_fmt = pick(fmt, as_json)
    paths = [_lawset_path(p) for p in lawsets] if lawsets else _shipped_default()
    unknown = [c for c in allow if c not in CODES]
    if unknown:
        error(f"unknown diagnostic code(s): {', '.join(unknown)}")
        raise typer.Exit(2)
    failed = False
    report = []
    out = Console(highlight=False, soft_wrap=True)
    for p in paths:
        law = analyse(p, max_errors=max_errors or None)
        diags = [d for d in law.diagnostics if d.code not in allow]
        bad = any(d.is_error or werror for d in diags)
        failed |= bad
        n_rules = len({r.label for r in law.theory.rules})
        if out_fmt is not Format.table:
            report.append({"path": str(p), "ok": not bad, "rules": n_rules,
                           "ground_rules": len(law.theory.rules),
                           "errors": sum(d.is_error for d in diags),
                           "warnings": sum(not d.is_error for d in diags),
                           "diagnostics": [d.to_json() for d in diags]})
            continue
        if diags:
            out.print(render_all(diags, law.sources), markup=False)
        status = "error" if bad else "ok"
        out.print(f"{p}: {status}: {n_rules} rules, {len(law.theory.rules)} ground; {summary(diags)}",
                  markup=False)
    if out_fmt is Format.json:
        print_json({"files": report}, "ddlc.check/1")
    elif out_fmt is Format.csv:
        files = (["path", "ok", "rules", "ground_rules", "errors", "warnings"],
                 [[f["path"], str(f["ok"]).lower(), str(f["rules"]), str(f["ground_rules"]),
                   str(f["errors"]), str(f["warnings"])] for f in report])
        cols = ["path", "line", "column", "severity", "code", "message"]
        diag_rows = (cols, [["" if d[c] is None else str(d[c]) for c in cols]
                            for f in report for d in f["diagnostics"]])
        write_csv(pick_table([("files", files), ("diagnostics", diag_rows)], table))
    raise typer.Exit(1 if failed else 0)


@app.command()
def fmt(
    files: list[Path] = typer.Argument(
        ..., help="Lawset files to format in place; '-' formats standard input to standard output."),
    check_only: bool = typer.Option(False, "--check", help="Only report files that would change."),
    stdout: bool = typer.Option(False, "--stdout", help="Print the formatted text instead of writing."),
) -> None:
    """Rewrite lawsets in canonical form (comments kept).  A file with syntax errors is left untouched."""
    from ddlc.files import write_text
    from ddlc.lang import printer
    from ddlc.lang.diagnostics import render, render_all
    from ddlc.lang.lawset import read_source
    from ddlc.lang.syntax import parse_module

    changed = 0
    failed = False
    for p in files:
        piped = str(p) == "-"
        text, problem = read_source(p)
        if problem is not None:
            print(render(problem), file=sys.stderr)
            failed = True
            continue
        name = "<stdin>" if piped else str(p)
        module, diags = parse_module(text, name)
        syntax = [d for d in diags if d.code == "E001"]
        if syntax:
            print(render_all(syntax, {name: text.split("\n")}), file=sys.stderr)
            print(f"{name}: not formatted (syntax errors)", file=sys.stderr)
            failed = True
            continue
        new = printer.module(module)
        if check_only:
            if new != text:
                changed += 1
                print(f"{name}: would reformat")
            continue
        if stdout or piped:
            sys.stdout.write(new)
            continue
        if new != text:
            changed += 1
            write_text(p, new, "fmt")
            print(f"{p}: reformatted")
    if failed:
        raise typer.Exit(1)
    if check_only and changed:
        raise typer.Exit(1)


@app.command()
def inputs(
    lawset: Path = typer.Argument(..., help="Lawset file or shipped name."),
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
) -> None:
    """List the atoms a lawset needs from perception each step (the probes a deployment needs)."""
    from ddlc.lang.diagnostics import render_all
    from ddlc.lang.lawset import analyse

    out_fmt = pick(fmt, as_json)
    lawset = _lawset_path(lawset)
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
    if out_fmt is Format.json:
        print_json({"lawset": str(lawset), "inputs": rows}, "ddlc.inputs/1")
        return
    if out_fmt is Format.csv:
        write_csv([("inputs", (["input", "signature", "ground_atoms", "read_by"],
                               [[r["input"], r["signature"], str(r["ground_atoms"]), " ".join(r["read_by"])]
                                for r in rows]))])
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
    lawset: Path = typer.Argument(..., help="Lawset file or shipped name."),
    stage: Stage = typer.Option(Stage.ground, "--stage", help="Which intermediate form to print."),
) -> None:
    """Print an intermediate form: the AST or the ground theory."""
    from ddlc.lang.diagnostics import render_all
    from ddlc.lang.lawset import analyse

    law = analyse(_lawset_path(lawset))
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

