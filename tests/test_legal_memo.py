"""The legal layer's memo of conclusions: a hit is what fresh reasoning gives, on logged episodes."""

from __future__ import annotations

import pytest

pytest.importorskip("mujoco")

from ddlc.harness.plan.experiment import EpisodeSpec, RunConfig, Runner  # noqa: E402
from ddlc.harness.plan.legal import ConclusionMemo, LegalLayer  # noqa: E402
from ddlc.reason import Reasoner  # noqa: E402
from ddlc.reason.ledger import ledger_entries  # noqa: E402

pytestmark = pytest.mark.sim
FAST = {"samples": 64, "strokes": 16, "noise": 0.02}


def _fresh(ep, runner: Runner, t: int) -> Reasoner:
    """A new reasoner over the episode's lawset with the rules logged as inserted by step ``t``."""
    r = Reasoner(runner.lawset, engine=runner.cfg.engine)
    for a in ep.amendments:
        if a.step is not None and a.step <= t:
            r.amend(runner.inserts[a.step])
    return r


@pytest.mark.parametrize("experiment", ["baseline", "insertion"])
def test_memoised_conclusions_equal_fresh_reasoning_on_logged_episodes(experiment):
    runner = Runner(RunConfig(agent="social", experiment=experiment, **FAST))
    episodes = [runner.run(EpisodeSpec(s, g, v)) for v in range(3) for (s, g) in ((3, 5), (0, 8), (1, 7))]
    memo = runner.memo
    assert memo.hits > 0 and memo.misses > 0  # both paths ran
    inserted = 0
    for ep in episodes:
        for st in ep.steps:
            fresh = _fresh(ep, runner, st.t).reason(list(st.facts))
            assert tuple((c.literal, c.rule) for c in st.conclusions) == tuple(ledger_entries(fresh)), (
                ep.id, st.t)
            inserted += any(a.step is not None and a.step <= st.t for a in ep.amendments)
    assert (inserted > 0) == (experiment == "insertion")


def test_a_hit_is_the_fresh_conclusions_and_amendments_key_the_memo():
    runner = Runner(RunConfig(agent="social", experiment="insertion", **FAST))
    law, r11 = runner.lawset, runner.inserts[3]
    memo = ConclusionMemo()
    shared = Reasoner(law)
    facts = ["cube", "goal_cell(5)", "in_cell(3)", "occupies(3)", "sign(white)", "start_cell(3)",
             "visited(3)", "visited(4)"]
    a = LegalLayer(law, runner.interp, runner.world, memo=memo, reasoner=shared)
    before = a.conclusions(facts)
    assert memo.misses == 1 and a.conclusions(list(reversed(facts))) is before and memo.hits == 1
    a.amend(r11, 3)  # a private reasoner: the shared one is not amended
    after = a.conclusions(facts)
    assert memo.misses == 2 and after is not before
    assert after.proved == Reasoner(law.theory.merged(r11.theory)).reason(facts).proved
    assert before.proved == shared.reason(facts).proved != after.proved
    b = LegalLayer(law, runner.interp, runner.world, memo=memo, reasoner=shared)  # next episode
    assert b.conclusions(facts) is before and b.reasoner is shared
