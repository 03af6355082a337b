"""The shipped ``franka`` world model (``sim/wm/franka.pt``): trained on Franka frames, checked
against the Franka scene's fingerprint (and refused for the paddle's), better than no motion on
freshly collected Franka episodes."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")
torch = pytest.importorskip("torch")
pytest.importorskip("gymnasium_robotics")  # the Panda model (located, never imported)

from ddlc.errors import DdlcError  # noqa: E402
from ddlc.harness.sim.collect import CollectConfig, collect  # noqa: E402
from ddlc.harness.wm.checkpoint import (  # noqa: E402
    SHIPPED,
    check_fingerprint,
    load_checkpoint,
    read_checkpoint,
    resolve_checkpoint,
    scene_fingerprint,
    shipped_path,
)
from ddlc.harness.wm.data import load_data  # noqa: E402
from ddlc.harness.wm.evaluate import evaluate  # noqa: E402

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def fresh_franka(tmp_path_factory):
    """6 freshly collected Franka episodes (a seed the shipped data does not use)."""
    root = tmp_path_factory.mktemp("frankafresh")
    cfg = CollectConfig(steps=6, seed=20261224, p_aimed=0.75, embodiment="franka")
    collect(root, 6, cfg, workers=1, progress=False)
    return load_data(root)


def test_the_franka_model_ships_with_its_recipe():
    assert "franka" in SHIPPED
    p = resolve_checkpoint("franka")
    assert p == shipped_path("franka") and p.stat().st_size <= 2 * 1024 * 1024
    header, _ = read_checkpoint(p)
    assert header["args"]["objective"] == "sup"
    assert header["dataset"]["config"]["embodiment"] == "franka"
    assert header["dataset"]["episodes"] >= 200
    assert header["fingerprint"]["embodiment"] == "franka"
    assert header["torch"] == torch.__version__


def test_its_fingerprint_matches_franka_frames_not_the_paddles():
    load_checkpoint(resolve_checkpoint("franka"), embodiment="franka")  # renders the Franka reference frame
    with pytest.raises(DdlcError, match="embodiment .trained on franka frames, now paddle"):
        load_checkpoint(resolve_checkpoint("franka"))
    with pytest.raises(DdlcError, match="embodiment .trained on paddle frames, now franka"):
        load_checkpoint(resolve_checkpoint("sup"), embodiment="franka")


def test_the_franka_fingerprint_is_its_own_and_the_paddles_is_unchanged():
    paddle, franka = scene_fingerprint(), scene_fingerprint(embodiment="franka")
    assert "embodiment" not in paddle and franka["embodiment"] == "franka"
    assert paddle["id"] != franka["id"] and paddle["scene"] != franka["scene"]
    assert paddle["id"] == read_checkpoint(shipped_path("sup"))[0]["fingerprint"]["id"]
    # the arm is in the frame: the reference frames differ by more than the driver tolerance
    diff = np.abs(np.subtract(paddle["frame_blocks"], franka["frame_blocks"])).mean()
    assert diff > 2.0
    with pytest.raises(DdlcError, match="unknown embodiment"):
        scene_fingerprint(embodiment="hexapod")
    with pytest.raises(DdlcError, match="scene config .sim/pusher.toml, sim/franka.toml"):
        check_fingerprint(dict(franka, scene="0" * 64), franka, "m.pt")


def test_the_franka_model_reads_fresh_franka_episodes(fresh_franka):
    header, nets = load_checkpoint(resolve_checkpoint("franka"), embodiment=fresh_franka.embodiment)
    assert fresh_franka.hash != header["dataset"]["manifest_hash"]
    m = evaluate(nets, fresh_franka.arrays, fresh_franka.manifest)
    assert m["encoded"]["n"] == 6 * 7
    assert m["encoded"]["median"] < 0.01  # the cube centre read from the frame within a centimetre
    assert m["step1"]["mean"] < m["step1_no_motion"]["mean"]
    assert m["step1_moved"]["mean"] < m["step1_no_motion_moved"]["mean"]
    assert m["sign_accuracy"] >= 0.95
