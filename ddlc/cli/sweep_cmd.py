"""``ddlc calibrate`` (a conformal cushion), ``ddlc sweep`` (grids of runs) and ``ddlc reproduce``."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console

from ddlc.cli.app import app
from ddlc.cli.paths import out_file
from ddlc.errors import DdlcError

EPISODES = typer.Argument(
    ..., help="Episode logs (ddlc.episode/1 JSON-Lines files); a folder means every *.jsonl below it."
)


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
    seed: int = typer.Option(0, "--seed", help="Seed of the calibration/held-out split."),
    agent: str = typer.Option(None, "--agent", help="Use only these agents' episodes (comma-separated)."),
    check: Path = typer.Option(
        None, "--check", help="Instead: measure the coverage of this calibrated TOML on EPISODES (fresh)."
    ),
    name: str = typer.Option(None, "--name", help="Name of the written interpretation."),
    skip_bad: bool = typer.Option(False, "--skip-bad", help="Skip bad lines (counted) instead of failing."),
) -> None:
    """Split-conformal cushion: the smallest δ that covers the logged prediction errors.

    δ is the ⌈(n+1)(1-α)⌉-th smallest L∞ error of n calibration actions; the held-out split's
    coverage is measured and recorded in the TOML's [calibration] table.
    """
    from ddlc.calibrate import SCORES, check_coverage, episode_errors, interpretation_toml, read_calibration
    from ddlc.calibrate import calibrate as run_cal
    from ddlc.interpret import BODIES, load_interpretation

    con = Console(highlight=False, soft_wrap=True)
    agents = [a.strip() for a in agent.split(",") if a.strip()] if agent else None
    if check is not None:
        rec = read_calibration(check)
        errs = episode_errors(episodes, str(rec.get("score", "rest")), agents, skip_bad)
        target = float(rec["coverage_target"])
        res = check_coverage(errs, float(rec["delta"]), target, int(rec["n_calibration"]))
        lo, hi = res["ci95"]
        b_lo, b_hi = res["bound"]
        con.print(
            f"{check}: δ = {float(rec['delta']):.4f} m covers {res['covered']}/{res['n']} fresh actions "
            f"({len(errs.scores)} episodes): {res['coverage']:.3f} [95% CI {lo:.3f}, {hi:.3f}]; "
            f"conformal bound on the expected coverage [{b_lo:.3f}, {b_hi:.3f}]: "
            + ("consistent" if res["consistent"] else "NOT consistent")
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
    if out is None:
        con.print(text, markup=False)
        return
    out.write_text(text, encoding="utf-8")
    load_interpretation(out)  # what we wrote must load
    con.print(f"-> {out}")
