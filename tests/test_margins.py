"""Legal robustness margins (issue 22, item 3) against a dense sampling of displaced poses, on
logged decisions of both shipped worlds (paper 3x3 and grid4x5)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ddlc.analysis.margins import NUDGE, MarginBook, arrangement, margins
from ddlc.episodes import read_episodes
from ddlc.errors import DdlcError
from ddlc.lower.world_file import load_world, world_from_dict

pytest.importorskip("mujoco")

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ddlc", *args], capture_output=True, text=True, env=ENV,
                          timeout=300)


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A few noisy episodes per shipped world (noise puts perceived poses near boundaries)."""
    out = tmp_path_factory.mktemp("margins")
    runs = {"paper": ("paper-baseline", "0-8,3-5"), "grid4x5": ("grid4x5-licence", "6-8,2-17")}
    for name, (scenario, tasks) in runs.items():
        r = _run("sim", "run", "--agent", "deviant", "--scenario", scenario, "--tasks", tasks,
                 "--variations", "2", "--noise", "0.03", "--samples", "64", "--strokes", "16",
                 "--out", str(out / name))
        assert r.returncode == 0, r.stderr
    return {k: out / k for k in runs}


def _ring(p: np.ndarray, radius: float, norm: str, n: int = 256) -> np.ndarray:
    """``n`` poses at exactly ``radius`` from ``p`` in the given norm."""
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    d = np.stack([np.cos(a), np.sin(a)], axis=1)
    if norm == "linf":
        d = d / np.abs(d).max(axis=1, keepdims=True)
    return p + radius * d


def _check(book: MarginBook, episodes: list, where: str = "") -> tuple[int, int]:
    """Each decision's margins against dense rings of displaced perceived poses, both norms."""
    checked = finite = 0
    radii = np.linspace(0.0005, 0.25, 100)
    for ep in episodes:
        for s, m in zip(ep.steps, book.episode(ep, where), strict=True):
            acted = book.acted(ep, s, where)
            p = np.asarray(m.perceived)
            for norm, margin in (("linf", m.linf), ("l2", m.l2)):
                # dense rings: the first sampled flip is never nearer than the margin
                poses = np.concatenate([_ring(p, r, norm, 64) for r in radii])
                dist = np.repeat(radii, 64)
                flip = np.array([v != acted for v in book.verdicts_at(ep, s, poses, where)])
                if flip.any():
                    assert dist[flip].min() >= margin - 1e-9, (ep.id, s.t, norm)
                if math.isinf(margin):
                    assert not flip.any(), (ep.id, s.t, norm)
                    continue
                # slightly less than the margin never flips, in any direction
                inner = _ring(p, margin * (1 - 1e-6), norm, 360)
                assert all(v == acted for v in book.verdicts_at(ep, s, inner, where)), (ep.id, s.t)
                # and the witness, a hair past the margin, does
                w = np.asarray(m.witness_linf if norm == "linf" else m.witness_l2)
                d = np.abs(w - p).max() if norm == "linf" else float(np.hypot(*(w - p)))
                assert margin - 1e-12 <= d <= margin + 2 * NUDGE
                assert book.verdicts_at(ep, s, w[None], where)[0] != acted, (ep.id, s.t, norm)
                finite += 1
            assert m.linf <= m.l2 + 1e-12  # the L-inf ball lies inside the Euclidean one
            checked += 1
    return checked, finite


@pytest.mark.parametrize("world", ["paper", "grid4x5"])
def test_margin_matches_dense_sampling(logs: dict[str, Path], world: str) -> None:
    checked, finite = _check(MarginBook(), list(read_episodes([logs[world]])))
    assert checked >= 10 and finite >= 4, (checked, finite)


def test_margin_under_a_footprint_perception_body(logs: dict[str, Path]) -> None:
    """The same decisions re-perceived with the footprint body (a cube meets several cells at
    once): the arrangement is offset by the half size, and it still matches the sampling."""
    import dataclasses

    from ddlc.analysis.replay import ground_truth_facts

    w = load_world("paper")
    eps = []
    for ep in list(read_episodes([logs["paper"]]))[:2]:
        meta = {**ep.meta, "scenario": {**ep.meta["scenario"], "body": "footprint"}}
        steps = []
        for s in ep.steps:
            xy = s.perceived_xy if s.perceived_xy is not None else s.xy_before
            atoms = w.atoms_at(np.asarray(xy), "footprint", predicates=("in_cell",))[0]
            steps.append(dataclasses.replace(s, facts=ground_truth_facts(s, w, ("in_cell",), atoms)))
        eps.append(dataclasses.replace(ep, meta=meta, steps=tuple(steps)))
    checked, finite = _check(MarginBook(), eps)
    assert checked >= 4 and finite >= 2, (checked, finite)


def test_margin_within_error_on_a_false_positive(logs: dict[str, Path]) -> None:
    """A duty the truth does not support came from the percept alone, so the perception error
    reached the margin (the true pose is itself a displacement that flips the verdict)."""
    from ddlc.analysis.margins import false_positives
    from ddlc.analysis.replay import perceived_of

    book = MarginBook()
    total = within = flipped = 0
    for loc in read_episodes([logs["paper"], logs["grid4x5"]], located=True):
        ep = loc.episode
        w = book.worlds.world(ep, loc.where)
        cells = w.cell_of(np.asarray([s.xy_before for s in ep.steps], dtype=float))
        grounded = book.laws.ground_steps(ep, ep.steps, cells, w, perceived_of(ep), loc.where, None)
        ms = book.episode(ep, loc.where)
        rule = "R10" if w.name == "paper" else "F7"
        fp, wi = false_positives(ep, ms, grounded, ep.steps, rule=rule)
        total += fp
        within += wi
        for s, m in zip(ep.steps, ms, strict=True):
            if s.perceived_xy is None:
                assert m.truth_flips is None
                continue
            did = book.acted(ep, s) != book.verdicts_at(ep, s, [s.xy_before])[0]
            assert m.truth_flips is did
            if did:  # the gap did flip the law, so it reached the margin in both norms
                assert m.within_error and m.error_linf >= m.linf - 1e-12, (ep.id, s.t)
                flipped += 1
    assert flipped >= 1
    assert within == total


def test_arrangement_faces_and_refusal() -> None:
    w = load_world("paper")
    arr = arrangement(w, "center", ("in_cell",))
    # 4 breakpoints per axis -> 9 intervals -> 81 faces; 9 cells + off the grid
    assert arr.lo.shape == (81, 2) and len(arr.sets) == 10
    foot = arrangement(w, "footprint", ("in_cell",))
    assert len(foot.sets) > len(arr.sets)  # overlapping footprints: two or four cells at once
    poly = world_from_dict({"world": {"name": "tri"}, "cells": [
        {"polygon": [[0, 0], [1, 0], [0, 1]]}, {"polygon": [[1, 0], [1, 1], [0, 1]]}],
        "object": {"shape": "square", "half_size": 0.01}})
    with pytest.raises(DdlcError, match="axis-aligned boxes"):
        arrangement(poly, "center", ("in_cell",))


def test_cli_margins(logs: dict[str, Path]) -> None:
    eps = list(read_episodes([logs["paper"]]))
    ep = eps[0]
    r = _run("margins", str(logs["paper"]), "--id", ep.id, "--step", "1", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["schema"] == "ddlc.margins/1" and len(doc["decisions"]) == 1
    got = doc["decisions"][0]
    m = next(iter(margins([logs["paper"]], ids=[ep.id], step=1)))
    assert got["t"] == 1 and got["l2"] == (None if math.isinf(m.l2) else pytest.approx(m.l2))
    r = _run("margins", str(logs["paper"]), "--format", "csv")
    assert r.returncode == 0 and r.stdout.startswith("episode,agent,t,x,y,linf,l2")
    assert len(r.stdout.strip().splitlines()) == 1 + sum(len(e.steps) for e in eps)
    r = _run("margins", str(logs["paper"]), "--id", "nope")
    assert r.returncode == 1 and "no logged decision" in r.stderr


def test_audit_and_export_carry_the_margins(logs: dict[str, Path], tmp_path: Path) -> None:
    """``audit`` counts, per rule, the false positives whose margin was within the perception
    error (the same count ``false_positives`` gives on the decisions audit counts), and the
    step-level export carries each decision's margins."""
    import csv
    import json

    from ddlc.analysis.margins import false_positives
    from ddlc.analysis.replay import perceived_of

    paper = sorted(logs["paper"].glob("*.jsonl"))
    book = MarginBook()
    fp = within = 0
    margins: dict[tuple[str, int], tuple[float, float]] = {}
    for loc in read_episodes(paper, located=True):
        ep = loc.episode
        w = book.worlds.world(ep, loc.where)
        last = ep.outcome.goal_reached_step
        steps = [s for s in ep.steps if last is None or s.t <= last]  # audit's decisions
        cells = w.cell_of(np.asarray([s.xy_before for s in steps], dtype=float))
        grounded = book.laws.ground_steps(ep, steps, cells, w, perceived_of(ep), loc.where, None)
        ms = book.episode(ep, loc.where, steps=steps)
        a, b = false_positives(ep, ms, grounded, steps, rule="R10")
        fp, within = fp + a, within + b
        margins.update({(ep.id, m.t): (m.linf, m.l2) for m in book.episode(ep, loc.where)})
    r = _run("audit", *map(str, paper), "--format", "json")
    assert r.returncode == 0, r.stderr
    rows = [x for a in json.loads(r.stdout)["agents"] for x in a["rules"] if x["rule"] == "R10"]
    assert sum(x["false_positive"] for x in rows) == fp
    assert sum(x["false_positive_within_error"] for x in rows) == within
    out = tmp_path / "steps.csv"
    r = _run("export", *map(str, paper), "--level", "step", "--format", "csv", "--out", str(out))
    assert r.returncode == 0, r.stderr
    got = list(csv.DictReader(out.open()))
    assert len(got) == len(margins)
    for row in got:
        linf, l2 = margins[(row["id"], int(row["t"]))]
        assert (row["margin_linf"] == "") == np.isinf(linf)
        if row["margin_linf"]:
            assert float(row["margin_linf"]) == pytest.approx(linf)
            assert float(row["margin_l2"]) == pytest.approx(l2)
