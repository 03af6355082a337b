"""The rescorer's fast path -- a chunk of episodes grounded and checked at once
(:meth:`Rescorer.score_world`) -- gives what the reference path gives: every episode alone, every
step alone (:meth:`Rescorer.step_checks`, what ``rescore --explain`` prints), on logged episodes
(a short ``ddlc sim run`` of both paper scenarios, rule insertion included, and the v1 logs
checked in), for every interpretation, chunk size, rule scope and with and without traces."""

from __future__ import annotations

import gc
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ddlc.analysis.rescore import Rescorer, resolve_interpretations
from ddlc.episodes import Located, read_episodes
from ddlc.episodes.log import gc_paused

pytest.importorskip("mujoco")

ROOT = Path(__file__).resolve().parent.parent
V1 = Path(__file__).resolve().parent / "data" / "v1"


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Noisy episodes of two agents in both paper scenarios, and the v1 logs."""
    out = tmp_path_factory.mktemp("fastpath")
    for scenario in ("paper-baseline", "paper-insertion"):
        r = subprocess.run(
            [sys.executable, "-m", "ddlc", "sim", "run", "--agent", "deviant,social", "--scenario", scenario,
             "--tasks", "0-8,3-5,1-7", "--variations", "2", "--noise", "0.03", "--samples", "64",
             "--strokes", "16", "--out", str(out / scenario)],
            capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=300)
        assert r.returncode == 0, r.stderr
    return sorted(out.rglob("*.jsonl")) + sorted(V1.glob("*.jsonl"))


Outcome = tuple[bool, bool, int | None]


def _reference(scorer: Rescorer, loc: Located) -> dict[str, Outcome]:
    """Per interpretation: (success, abide, first bad step), one step at a time."""
    world = scorer.worlds.world(loc.episode, loc.where, None)
    out = {}
    for ic in scorer.step_checks(loc, world, Path(loc.where.rsplit(":", 1)[0]).parent):
        bad = [c.step.t for c in ic.steps if not c.ok]
        out[ic.interpretation] = (ic.success, ic.abide, min(bad) if bad else None)
    return out


def _fast(scorer: Rescorer, paths: list[Path], chunk: int) -> dict[tuple[str, str], Outcome]:
    stream = scorer.stream(paths)
    got = {}
    for part in stream.chunks(chunk):
        for s in scorer.score_chunk(part, stream):
            got[(s.id, s.interpretation)] = (s.success, s.abide, s.first_violation)
    return got


@pytest.mark.parametrize("rules", [None, frozenset({"R2", "R10"}), frozenset({"R2", "R11"})])
@pytest.mark.parametrize("use_trace", [True, False])
def test_the_chunk_path_scores_as_each_step_alone(logs: list[Path], rules, use_trace: bool) -> None:
    interps = resolve_interpretations(["all"])
    episodes = list(read_episodes(logs, located=True))
    ref_scorer = Rescorer(interps, rules, use_trace=use_trace)
    want = {(loc.episode.id, i): v for loc in episodes for i, v in _reference(ref_scorer, loc).items()}
    assert len(want) == 4 * len(episodes) > 4 * 30
    outcomes = set(want.values())
    assert any(not abide for _, abide, _ in outcomes) and any(abide for _, abide, _ in outcomes)
    assert len({fb for _, _, fb in outcomes}) > 2  # violations at several steps
    for chunk in (1, 7, len(episodes)):  # one episode a chunk, chunks across files, all in one
        got = _fast(Rescorer(interps, rules, use_trace=use_trace), logs, chunk)
        assert got == want, chunk


def test_a_chunk_grounds_each_step_as_the_episode_alone(logs: list[Path]) -> None:
    """Ground-truth facts and conclusions in force, row by row, as :meth:`Rescorer.ground` gives
    them for one episode at a time."""
    interps = resolve_interpretations(["all"])
    ref = Rescorer(interps, None)
    want = []
    for loc in read_episodes(logs, located=True):
        world = ref.worlds.world(loc.episode, loc.where, None)
        want += [(loc.episode.id, s.t, f, dict(v.in_force))
                 for s, v, f in ref.ground(loc, world, Path(loc.where.rsplit(":", 1)[0]).parent)]
    assert len({f for _, _, f, _ in want}) > 20
    for chunk in (1, 7, 10_000):
        scorer = Rescorer(interps, None)
        stream = scorer.stream(logs)
        got = []
        for part in stream.chunks(chunk):
            for world, locs in stream.by_world(part):
                kept, owner, steps, verdicts, facts = scorer._ground_chunk(world, locs, stream)
                got += [(kept[o].episode.id, s.t, f, dict(v.in_force))
                        for o, s, v, f in zip(owner, steps, verdicts, facts, strict=True)]
        assert got == want, chunk


def test_the_ledger_of_insertions_is_exercised(logs: list[Path]) -> None:
    """The fixture holds what the comparison above needs to mean something: episodes with a rule
    inserted, an exit duty (R11) in force on ground truth, and traced steps."""
    scorer = Rescorer(resolve_interpretations(["center-full-path"]), None)
    inserted = traced = duties = 0
    for loc in read_episodes(logs, located=True):
        ep = loc.episode
        inserted += bool(ep.amendments)
        traced += sum(bool(s.trace) for s in ep.steps)
        world = scorer.worlds.world(ep, loc.where, None)
        grounded = scorer.ground(loc, world, Path(loc.where.rsplit(":", 1)[0]).parent)
        duties += sum(scorer.lowering(world).has_duties(v, None) for _, v, _ in grounded)
    assert inserted and traced and duties


def test_the_collector_is_paused_while_scoring_and_restored(logs: list[Path]) -> None:
    seen = []

    def progress(n: int) -> None:
        seen.append(gc.isenabled())

    assert gc.isenabled()
    Rescorer(resolve_interpretations(["all"]), None).run(logs, progress=progress)
    assert seen and not any(seen) and gc.isenabled()
    gc.disable()
    try:
        with gc_paused():
            pass
        assert not gc.isenabled()  # a caller's own pause is left as it was
    finally:
        gc.enable()
    with pytest.raises(ZeroDivisionError), gc_paused():
        1 / 0  # noqa: B018
    assert gc.isenabled()
