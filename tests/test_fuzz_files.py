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
                           "episodes", "checkpoint"}
    kept = sorted(p.name for p in (tmp_path / "failures").glob("*"))
    for kind, c in counts.items():
        assert c["traceback"] == 0 and c["hang"] == 0, (kind, dict(c), kept)
        assert c["loaded"] and c["clean error"], (kind, dict(c))  # the mutations reach both sides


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
