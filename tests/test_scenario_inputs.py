"""Exogenous inputs as data (ddlc.harness.inputs): scheduled, state-triggered and seeded
stochastic events drive any declared input atom; the sign is one such input."""

from __future__ import annotations

from pathlib import Path

import pytest

from ddlc.errors import DdlcError
from ddlc.harness.scenario import load_scenario

BASE = """
[scenario]
lawset = "lawsets/warehouse.ddl"
world = "warehouse"
max_steps = 12
[tasks]
pairs = [[4, 7]]
"""


def _load(tmp_path: Path, text: str):
    p = tmp_path / "s.toml"
    p.write_text(BASE + text)
    return load_scenario(p)


def _held(sc, truths: list[set[str]], seed: int = 0) -> list[set[str]]:
    """The inputs held at each decision with the true atoms ``truths[t]``."""
    track = sc.input_track(seed)
    out = []
    for t, truth in enumerate(truths):
        track.apply(t, track.fires(t, truth))
        out.append(set(track.held))
    return out


def test_scheduled_set_clear_and_for(tmp_path: Path) -> None:
    sc = _load(tmp_path, """
[inputs]
initial = ["permit"]
[[events]]
at = 1
set = ["person"]
for = 2
[[events]]
at = 2
clear = ["permit"]
""")
    held = _held(sc, [set()] * 5)
    assert ["person" in h for h in held] == [False, True, True, False, False]
    assert ["permit" in h for h in held] == [True, True, False, False, False]
    assert all("sign(white)" in h for h in held)  # the initial sign is an input like the others


def test_state_triggered_event_fires_on_entering(tmp_path: Path) -> None:
    sc = _load(tmp_path, """
[[events]]
when = "in_zone, ~permit"
set = ["person"]
for = 1
""")
    truths = [set(), {"in_zone"}, {"in_zone"}, set(), {"in_zone"}]
    held = _held(sc, truths)
    # fires where the condition becomes true (t = 1 and t = 4), not while it stays true (t = 2)
    assert ["person" in h for h in held] == [False, True, False, False, True]
    once = _load(tmp_path, '[[events]]\nwhen = "in_zone"\nonce = true\nset = ["permit"]\nfor = 1\n')
    assert ["permit" in h for h in _held(once, truths)] == [False, True, False, False, False]


def test_stochastic_events_are_seeded_per_episode(tmp_path: Path) -> None:
    sc = _load(tmp_path, """
[[events]]
after = 2
probability = 0.5
seed = 7
set = ["person"]
for = 1
""")
    runs = {s: [("person" in h) for h in _held(sc, [set()] * 12, seed=s)] for s in range(6)}
    assert runs[3] == [("person" in h) for h in _held(sc, [set()] * 12, seed=3)]  # reproducible
    assert len({tuple(r) for r in runs.values()}) > 1  # the episode seed matters
    assert not any(r[0] or r[1] for r in runs.values())  # never before `after`
    assert any(any(r) for r in runs.values())


def test_set_sign_is_an_exclusive_input(tmp_path: Path) -> None:
    sc = _load(tmp_path, '[[events]]\nat = 1\nset_sign = "green"\n[[events]]\nat = 2\nset = ["sign(red)"]\n')
    assert [e.set_sign for e in sc.events] == ["green", "red"]
    held = _held(sc, [set()] * 3)
    assert [sorted(a for a in h if a.startswith("sign")) for h in held] == [
        ["sign(white)"], ["sign(green)"], ["sign(red)"]]


def test_paper_scenarios_keep_their_schedule() -> None:
    b = load_scenario("paper-baseline")
    assert [(e.at, e.set_sign, e.set) for e in b.events_at(1)] == [(1, "yellow", ("sign(yellow)",))]
    i = load_scenario("paper-insertion")
    assert [e.at for e in i.inserts] == [3] and i.events_at(3)[0].force_sign == "white"


@pytest.mark.parametrize(
    "extra,message",
    [
        ('[[events]]\nat = 1\nset = ["badge"]\n', "events[0].set: 'badge' is not an input of the lawset"),
        ('[[events]]\nwhen = "in_dock"\nset = ["person"]\n', "events[0].when: 'in_dock' is neither bound"),
        ('[[events]]\nwhen = "in_zone"\ninsert = "lawsets/paper-r11.ddl"\n', "insert and force_sign need"),
        ('[[events]]\nat = 1\nseed = 3\nset = ["person"]\n', "only a stochastic event"),
        ('[[events]]\nprobability = 1.5\nset = ["person"]\n', "events[0].probability: expected a number"),
        ('[[events]]\nat = 1\nclear = ["person"]\nfor = 2\n', "events[0].for: only an event that sets"),
        ('[[events]]\nset = ["person"]\n', "events[0].at: missing"),
        ('[inputs]\ninitial = ["sign(red"]\n', "inputs.initial: 'sign(red' is not a ground atom"),
        ('[[events]]\nafter = 12\nset = ["person"]\n', "events[0].after: step 12 is past the horizon"),
    ],
)
def test_bad_input_events_name_file_and_key(tmp_path: Path, extra: str, message: str) -> None:
    with pytest.raises(DdlcError, match=message.replace("[", r"\[").replace("]", r"\]").replace(
            "(", r"\(")) as e:
        _load(tmp_path, extra)
    assert str(tmp_path / "s.toml") in str(e.value)
