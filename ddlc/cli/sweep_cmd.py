"""``ddlc calibrate`` (a conformal cushion), ``ddlc sweep`` (grids of runs) and ``ddlc reproduce``."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import typer
from rich.console import Console

from ddlc.cli.apps import app
from ddlc.cli.extras import MAX_JOBS, MAX_SEED, require
from ddlc.cli.output import FORMAT, FORMAT_TJ, JSON, Format, TableJson, pick, print_json, write_csv
from ddlc.cli.paths import EPISODES, out_file
from ddlc.errors import DdlcError


@app.command()
def calibrate(
    episodes: list[Path] = EPISODES,
    coverage: float = typer.Option(0.9, "--coverage", help="Target coverage 1 - alpha, in (0, 1)."),
    out: Path = typer.Option(None, "--out", "-o", help="Write the calibrated interpretation TOML here."),
    base: str = typer.Option(
        "footprint-full-path", "--interp", help="Interpretation to calibrate (its body and timing)."
    ),
    body: str = typer.Option(None, "--body", help="Body of the written interpretation: center or footprint."),
    score: str = typer.Option(
        None, "--score", help="rest (predicted vs true rest pose) or path (also along the stroke); "
        "default: path for full_path interpretations, else rest.",
    ),
    holdout: float = typer.Option(
        0.5, "--holdout", help="Share of the episodes held out to measure coverage."
    ),
    seed: int = typer.Option(
        0, "--seed", min=0, max=MAX_SEED, help="Seed of the calibration/held-out split."
    ),
    agent: str = typer.Option(None, "--agent", help="Use only these agents' episodes (comma-separated)."),
    check: Path = typer.Option(
        None, "--check", help="Instead: measure the coverage of this calibrated TOML on EPISODES (fresh)."
    ),
    name: str = typer.Option(None, "--name", help="Name of the written interpretation."),
    skip_bad: bool = typer.Option(False, "--skip-bad", help="Skip bad lines (counted) instead of failing."),
    fmt: TableJson | None = FORMAT_TJ,
    as_json: bool = JSON,
) -> None:
    """Split-conformal cushion: the smallest δ that covers the logged prediction errors.

    δ is the ⌈(n+1)(1-α)⌉-th smallest L∞ error of n calibration actions; the held-out split's
    coverage is measured and recorded in the TOML's [calibration] table.
    """
    from ddlc.analysis.calibrate import (
        SCORES,
        check_coverage,
        episode_errors,
        interpretation_toml,
        read_calibration,
    )
    from ddlc.analysis.calibrate import calibrate as run_cal
    from ddlc.lower.interpret import BODIES, load_interpretation

    shown = pick(fmt, as_json, (Format.table, Format.json))
    con = Console(highlight=False, soft_wrap=True, stderr=shown is Format.json)
    agents = [a.strip() for a in agent.split(",") if a.strip()] if agent else None
    if check is not None:
        rec = read_calibration(check)
        delta, target, n_cal = _record(rec, check)
        errs = episode_errors(episodes, str(rec.get("score", "rest")), agents, skip_bad)
        res = check_coverage(errs, delta, target, n_cal)
        if shown is Format.json:
            print_json({"file": str(check), "delta": delta, "coverage_target": target, **res},
                       "ddlc.calibration-check/1")
            if not res["consistent"]:
                raise typer.Exit(1)
            return
        lo, hi = res["ci95"]
        b_lo, b_hi = res["bound"]
        con.print(
            f"{check}: δ = {delta:.4f} m covers {res['covered']}/{res['n']} fresh actions "
            f"({len(errs.scores)} episodes): {res['coverage']:.3f} [95% CI {lo:.3f}, {hi:.3f}]; "
            f"conformal bound on the expected coverage [{b_lo:.3f}, {b_hi:.3f}]: "
            + ("consistent with the guarantee" if res["consistent"] else "NOT consistent: below the target")
            + ("" if res["tight"] or not res["consistent"] else
               " (above the upper bound: conservative; actions of one episode are correlated)")
        )
        if not res["consistent"]:
            raise typer.Exit(1)
        return
    interp = load_interpretation(base)
    if body is not None and body not in BODIES:
        raise DdlcError(f"--body: expected one of {', '.join(BODIES)}, got {body!r}")
    sc = score or ("path" if interp.timing == "full_path" else "rest")
    if sc not in SCORES:
        raise DdlcError(f"--score: expected one of {', '.join(SCORES)}, got {sc!r}")
    if out is not None:
        out_file(out)
    errs = episode_errors(episodes, sc, agents, skip_bad)
    cal = run_cal(errs, coverage, holdout, seed)
    msg = (
        f"δ = {cal.delta:.4f} m: the {cal.rank}-th of {cal.n_calibration} calibration errors "
        f"({sc}, L∞; {cal.n_episodes} episodes, {', '.join(cal.models)}); "
        f"expected coverage in [{cal.bound[0]:.3f}, {cal.bound[1]:.3f}]"
    )
    if cal.holdout_coverage is not None and cal.holdout_interval is not None:
        lo, hi = cal.holdout_interval
        msg += (
            f"; held out: {cal.holdout_coverage:.3f} [95% CI {lo:.3f}, {hi:.3f}]"
            f" of {cal.n_holdout} actions"
        )
    con.print(msg)
    text = interpretation_toml(interp, cal, name=name, body=body)
    if out is not None:
        import tomllib

        from ddlc.files import write_text

        tomllib.loads(text)  # what we write must parse ...
        write_text(out, text)
        load_interpretation(out)  # ... and load
    if shown is Format.json:
        print_json({**cal.to_toml_table(), "file": None if out is None else str(out), "toml": text},
                   "ddlc.calibration/1")
    elif out is None:
        con.print(text, markup=False)
    else:
        con.print(f"-> {out}")


def _record(rec: dict, path: Path) -> tuple[float, float, int]:
    """δ, the coverage target and n of a ``[calibration]`` table; a missing or mistyped key is
    a clean error naming it."""
    out = []
    for key, kind in (("delta", float), ("coverage_target", float), ("n_calibration", int)):
        v = rec.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or (kind is int and not isinstance(v, int)):
            got = "missing" if v is None else f"{type(v).__name__} {v!r}"[:60]
            raise DdlcError(f"[calibration] {key}: expected {'an integer' if kind is int else 'a number'}, "
                            f"got {got}", where=str(path))
        out.append(kind(v))
    delta, target, n = out
    if not (delta >= 0 and delta == delta and delta != float("inf")) or not 0 < target < 1 or n < 1:
        raise DdlcError("[calibration]: delta must be finite and >= 0, coverage_target in (0, 1), "
                        "n_calibration >= 1", where=str(path))
    return float(delta), float(target), int(n)


@app.command()
def sweep(
    spec: Path = typer.Argument(..., help="Sweep spec (TOML): [sweep], [[grid]] tables, [resources]."),
    out: Path = typer.Option(..., "--out", "-o", help="Folder of the unit logs (resumed if it exists)."),
    executor: str = typer.Option("local", "--executor", "-x", help="local (process pool) or ray."),
    address: str = typer.Option(
        None, "--address", help="Ray: join this cluster (ray start --head); default: a local Ray."
    ),
    jobs: int = typer.Option(
        2, "--jobs", "-j", min=1, max=MAX_JOBS, help="Worker processes (local) / CPUs (local Ray)."
    ),
    dry_run: bool = typer.Option(False, "--dry-run", help="List the units and what is left; run nothing."),
    fmt: Format | None = FORMAT,
    as_json: bool = JSON,
) -> None:
    """Run a grid of `sim run` units; every unit writes its own log; reruns skip finished episodes."""
    from ddlc.cli.paths import out_dir
    from ddlc.experiments.sweep import load_spec, make_executor

    shown = pick(fmt, as_json)
    if shown is not Format.table and not dry_run:
        raise DdlcError(f"--format {shown.value} applies to --dry-run (a sweep prints a progress bar)")
    sp = load_spec(spec)
    if dry_run:
        out_dir(out)
        _print_units(sp, out, shown)
        return
    _require(executor, "ddlc sweep")
    ex = make_executor(executor, jobs, address)
    out_dir(out)
    res = run_with_bar(sp, out, ex)
    if res.failed:
        raise DdlcError(f"{len(res.failed)} episode(s) failed after retries; rerun to retry them")


def _require(executor: str, command: str) -> None:
    """The extras a sweep needs: the simulator, and Ray for ``--executor ray``."""
    require("sim", command, ("mujoco",))
    if executor == "ray":
        require("cluster", f"{command} --executor ray")


def _print_units(sp, out: Path, shown: Format = Format.table) -> None:
    """The units, their logs (the run key is in the name) and what is logged; fits 80 columns
    for every shipped spec (log names are never cut: they are what a user types next)."""
    from rich import box
    from rich.table import Table

    from ddlc.experiments.sweep import finished

    if shown is not Format.table:
        units = [{"log": u.file, "episodes": len(u.episodes), "logged": len(finished(out / u.file) &
                  set(u.episodes)), "resources": dict(u.resources)} for u in sp.units.values()]
        if shown is Format.json:
            print_json({"sweep": sp.name, "episodes": sp.n_episodes, "units": units}, "ddlc.sweep-plan/1")
        else:
            keys = sorted({k for u in units for k in u["resources"]})
            write_csv([("units", (["log", "episodes", "logged", *keys],
                                  [[u["log"], str(u["episodes"]), str(u["logged"]),
                                    *(f"{u['resources'].get(k, '')}" for k in keys)] for u in units]))])
        return
    res = {u.file: ", ".join(f"{k}={v:g}" for k, v in u.resources.items()) for u in sp.units.values()}
    same = len(set(res.values())) <= 1
    t = Table(title=f"sweep {sp.name}: {len(sp.units)} unit(s), {sp.n_episodes} episodes",
              box=box.SIMPLE_HEAD, caption=f"resources per task: {next(iter(res.values()), '')}"
              if same else None)
    t.add_column("log (agent-experiment-run key)", no_wrap=True, overflow="fold")
    t.add_column("episodes", justify="right")
    t.add_column("logged", justify="right")
    if not same:
        t.add_column("resources")
    for u in sp.units.values():
        done = len(finished(out / u.file) & set(u.episodes))
        row = [u.file, str(len(u.episodes)), str(done)] + ([] if same else [res[u.file]])
        t.add_row(*row)
    Console(highlight=False).print(t)


def run_with_bar(sp, out: Path, ex, console: Console | None = None):
    """Run a sweep with one rich progress bar over all its episodes; prints a summary line.
    Ctrl-C (or SIGTERM) stops it at once, keeps every logged episode and exits 130."""
    from ddlc.experiments.sweep import LocalExecutor, run_sweep

    con = console or Console(stderr=True, highlight=False)
    done = [0]
    try:
        return _run_with_bar(sp, out, ex, con, run_sweep, done)
    except KeyboardInterrupt:
        con.print(f"interrupted: {done[0]} episode(s) written this sitting; the logs in {out}/ are "
                  "intact; rerun the same command to resume", markup=False, soft_wrap=True)
        if isinstance(ex, LocalExecutor):
            # the logs are closed (run_sweep's finally); leave now rather than let the
            # interpreter's exit hooks join the terminated pool's manager thread
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(130)
        raise typer.Exit(130) from None


def _run_with_bar(sp, out: Path, ex, con: Console, run_sweep, done: list[int]):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn, TimeRemainingColumn

    with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=con) as bar:
        task = bar.add_task(f"{sp.name} ({ex.name})", total=None)

        def start(todo: int, skipped: int) -> None:
            bar.update(task, total=todo)
            if skipped:
                bar.console.print(f"{skipped} episode(s) already logged: skipped", markup=False)

        def progress(ok: int, bad: int) -> None:
            done[0] += ok
            bar.advance(task, ok + bad)

        def failed(eid: str, err: str) -> None:
            bar.console.print(f"failed {eid}: {err}", markup=False)

        res = run_sweep(sp, out, ex, on_progress=progress, on_start=start, on_failed=failed)
    con.print(
        f"{res.written} episodes written, {res.skipped} already logged, {len(res.failed)} failed, "
        f"{res.retried} retried, in {res.seconds:.1f} s ({ex.name}) -> {out}/ ({len(res.files)} logs)",
        markup=False,
    )
    return res


@app.command()
def reproduce(
    scale: str = typer.Option("smoke", "--scale", help="smoke (minutes, CI) or paper (400 per arm, hours)."),
    out: Path = typer.Option(
        Path("reproduction"), "--out", "-o", help="Output folder (resumed if it exists)."
    ),
    executor: str = typer.Option("local", "--executor", "-x", help="local (process pool) or ray."),
    address: str = typer.Option(None, "--address", help="Ray: join this cluster; default: a local Ray."),
    jobs: int = typer.Option(
        2, "--jobs", "-j", min=1, max=MAX_JOBS, help="Worker processes (local) / CPUs (local Ray)."
    ),
    analyse_only: bool = typer.Option(
        False, "--analyse-only", help="Run nothing: analyse the episodes logged so far (a partial "
        "sweep; the table says which arms are short)."),
) -> None:
    """The paper's protocol as a sweep, then rescore, audit, report and reproduction.md."""
    from ddlc.cli.paths import out_dir
    from ddlc.experiments.reproduce import reproduce as run_repro
    from ddlc.experiments.reproduce import spec_path
    from ddlc.experiments.sweep import make_executor

    spec_path(scale)
    if not analyse_only:
        _require(executor, "ddlc reproduce")
    ex = make_executor(executor, jobs, address)
    out_dir(out)
    con = Console(highlight=False, soft_wrap=True)
    res = run_repro(scale, out, ex, run=lambda sp, d, e: run_with_bar(sp, d, e),
                    analyse_only=analyse_only)
    n_out = sum(1 for r in res["rows"] if r.outside)
    con.print(
        f"{len(res['rows'])} results ({n_out} with the paper's value outside our 95% interval) -> "
        f"{res['reproduction']}; figures and report.md in {out / 'report'}; in {res['seconds']:.0f} s",
        markup=False,
    )
