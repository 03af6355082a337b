"""Slow world-model tests: training from scratch, and the closed loop on the learned model."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("torch")

from ddlc.harness.sim.collect import CollectConfig, collect  # noqa: E402
from ddlc.harness.wm.train import TrainArgs, train  # noqa: E402

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_train_small_model_from_scratch(tmp_path):
    """~200 episodes, a shortened recipe; loose bounds (about 2-3x what was measured)."""
    collect(tmp_path / "data", 200, CollectConfig(steps=12, seed=5, p_aimed=0.75), workers=2,
            progress=False)
    args = TrainArgs(objective="sup", steps=600, probe_steps=800, transition_steps=800, state_steps=600)
    h = train(tmp_path / "data", tmp_path / "m.pt", args)
    m = h["metrics"]  # on the 20 held-out episodes
    assert m["encoded"]["mean"] < SLOW_BOUNDS["encoded"]
    assert m["step1"]["mean"] < SLOW_BOUNDS["step1"]
    assert m["step1"]["mean"] < m["step1_no_motion"]["mean"] / 3
    assert m["step3"]["mean"] < m["step3_no_motion"]["mean"] / 3
    assert m["cell_accuracy"] >= SLOW_BOUNDS["cell"]
    assert m["sign_accuracy"] >= SLOW_BOUNDS["sign"]


#: Measured with this recipe (08:06, held out: encoded 3.1 mm, 1-step 6.5 mm, cell 0.95, sign 1.0), x 2-3.
SLOW_BOUNDS = {"encoded": 0.009, "step1": 0.018, "cell": 0.85, "sign": 0.95}


def test_closed_loop_realistic_agent_on_the_learned_model():
    """8 tasks, the realistic agent planning on the shipped ``sup`` model (``--model wm``)."""
    from ddlc.harness.plan.experiment import EpisodeSpec, RunConfig, Runner
    from ddlc.harness.sim.tasks import load_task_spec

    runner = Runner(RunConfig(agent="realistic", experiment="baseline", model="wm"))
    ok = 0
    errors = []
    for s, g in load_task_spec().pairs:
        ep = runner.run(EpisodeSpec(s, g, 0))
        ok += int(ep.outcome.final_cell == g)
        for st in ep.steps:
            if st.action is not None:
                errors.append(np.linalg.norm(np.subtract(st.predicted_xy, st.xy_after)))
            # perception reads the current frame: near the true pose before the stroke
            assert np.linalg.norm(np.subtract(st.perceived_xy, st.xy_before)) < 0.03
    assert ok >= 7
    assert np.median(errors) < 0.01
