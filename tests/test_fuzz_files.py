"""A CI-sized run of the file fuzzer (benchmarks/fuzz_files.py; issue 26, item 7): every file
kind the tools read, mutated, handed to its loader; the only outcomes allowed are a load and a
clean DdlcError -- no traceback, no hang.  The release run is the script with ``--cases
100000`` (docs/interfaces.md gives its counts)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


def test_every_file_kind_survives_mutation(tmp_path: Path) -> None:
    pytest.importorskip("torch")  # the checkpoint kind
    from fuzz_files import run

    counts = run(800, seed=11, out=tmp_path / "failures")
    assert set(counts) >= {"lawset", "world", "interpretation", "scenario", "sweep", "calibration",
                           "episodes", "checkpoint", "engines"}
    kept = sorted(p.name for p in (tmp_path / "failures").glob("*"))
    for kind, c in counts.items():
        assert c["traceback"] == 0 and c["hang"] == 0 and c["divergence"] == 0, (kind, dict(c), kept)
        assert c["loaded"] and c["clean error"], (kind, dict(c))  # the mutations reach both sides


def test_the_engines_kind_reasons_multi_shot_and_keeps_a_divergence(tmp_path: Path, monkeypatch) -> None:
    """Each loaded case is reasoned on by both engines (its facts, then 3 fact changes on one
    live engine); an engine that loses a conclusion makes the case a divergence, kept on disk."""
    import dataclasses
    import random

    from fuzz_files import compare_engines, run

    from ddlc import load_lawset
    from ddlc.reason.asp import ClingoEngine

    paper = load_lawset("lawsets/paper.ddl").theory
    assert compare_engines(paper, random.Random(0)) == 4
    honest = ClingoEngine.reason

    def lossy(self, facts):  # a fault injected into the clingo engine: one conclusion dropped
        c = honest(self, facts)
        proved = dict(c.proved)
        if proved:
            proved.pop(min(proved))
        return dataclasses.replace(c, proved=proved)

    monkeypatch.setattr(ClingoEngine, "reason", lossy)
    counts = run(20, seed=1, kinds=["engines"], out=tmp_path / "kept")
    c = counts["engines"]
    assert c["divergence"] > 0 and c["traceback"] == 0, dict(c)
    kept = sorted((tmp_path / "kept").glob("engines-1-*.txt"))
    assert len(kept) == c["divergence"] and all("(native, clingo)" in k.read_text() for k in kept)
    assert all(k.with_suffix(".ddl").is_file() for k in kept)  # the case, to rebuild it from


FOUND = sorted((Path(__file__).resolve().parent / "data" / "fuzz").glob("*.toml"))


@pytest.mark.parametrize("case", FOUND, ids=lambda p: p.name)
def test_cases_the_release_run_found_are_clean_errors(case: Path) -> None:
    """Inputs of the 10^5-case run (seed 2) that raised a traceback before their fix: a world's
    ``where`` that is not a list, a scenario's ``tasks.exclude`` of lists, a file name too long
    for the file system."""
    from fuzz_files import loaders

    from ddlc.errors import DdlcError

    with pytest.raises(DdlcError):
        loaders()[case.name.split("-")[0]](case)


def test_a_checkpoint_whose_frame_blocks_are_ragged_is_a_clean_error(tmp_path: Path) -> None:
    torch = pytest.importorskip("torch")
    from ddlc.errors import DdlcError
    from ddlc.harness.wm.checkpoint import FORMAT, load_checkpoint, read_checkpoint, resolve_checkpoint

    header, state = read_checkpoint(resolve_checkpoint("paper-error"))
    header["fingerprint"]["frame_blocks"][0] = [1, [2, 3]]
    import json

    torch.save({"format": FORMAT, "header": json.dumps(header), "state": state}, tmp_path / "x.pt")
    with pytest.raises(DdlcError, match="frame_blocks"):
        load_checkpoint(tmp_path / "x.pt")


@pytest.mark.parametrize("value", [10_000_000, -1, "16", 1.5, None])
def test_a_checkpoint_asking_for_huge_or_mistyped_nets_is_refused_before_allocating(tmp_path: Path,
                                                                                   value) -> None:
    """Issue 26: ``keypoints = 1e7`` in a header allocated 11.5 GB."""
    torch = pytest.importorskip("torch")
    import json

    from ddlc.errors import DdlcError
    from ddlc.harness.wm.checkpoint import FORMAT, load_checkpoint, read_checkpoint, resolve_checkpoint

    header, state = read_checkpoint(resolve_checkpoint("paper-error"))
    header["args"]["keypoints"] = value
    torch.save({"format": FORMAT, "header": json.dumps(header), "state": state}, tmp_path / "x.pt")
    with pytest.raises(DdlcError, match="args.keypoints"):
        load_checkpoint(tmp_path / "x.pt")


@pytest.mark.parametrize("field, value", [("fingerprint", "x"), ("fingerprint", {"image_size": 10**9}),
                                          (None, [1, 2])])
def test_a_checkpoint_header_of_the_wrong_shape_is_a_clean_error(tmp_path: Path, field, value) -> None:
    """Found by the 10^5-case run (seed 3): a fingerprint that is not an object, and a header
    that is not one, raised AttributeError; a huge image size would render a huge frame."""
    torch = pytest.importorskip("torch")
    import json

    from ddlc.errors import DdlcError
    from ddlc.harness.wm.checkpoint import FORMAT, load_checkpoint, read_checkpoint, resolve_checkpoint

    header, state = read_checkpoint(resolve_checkpoint("paper-error"))
    if field is None:
        header = value
    else:
        header[field] = value
    torch.save({"format": FORMAT, "header": json.dumps(header), "state": state}, tmp_path / "x.pt")
    with pytest.raises(DdlcError):
        load_checkpoint(tmp_path / "x.pt")
