"""Quality on the hand-written held-out commands (tests/data/nlu_heldout.jsonl); see docs/nlu.md."""

from __future__ import annotations

import pytest

from agent.core.paths import ROOT
from nlu.heldout import evaluate, read_labelled

HELDOUT = ROOT / "tests" / "data" / "nlu_heldout.jsonl"


def test_the_heldout_set_is_large_and_covers_every_relation_cues_and_errors():
    rows = read_labelled(HELDOUT)
    groups = {r.group for r in rows}
    assert len(rows) >= 300
    assert {"cue", "error"} <= groups and len(groups - {"cue", "error", "request"}) == 12
    assert any(r.context_target for r in rows)
    assert {r.gold["error"] for r in rows if r.group == "error"} >= {
        "empty_input", "unknown_object", "unknown_relation", "missing_target", "missing_reference",
        "target_is_reference", "not_understood"}


def test_heldout_accuracy_is_at_least_95_percent_for_every_relation(understander):
    report = evaluate(understander, read_labelled(HELDOUT))
    assert report.accuracy() >= 0.95
    low = {g: round(report.accuracy(g), 3) for g in report.totals if report.accuracy(g) < 0.95}
    assert not low, report.wrong


BLIND_V2 = ROOT / "tests" / "data" / "nlu_heldout_blind_v2.jsonl"


def test_the_second_blind_set_stays_at_97_percent_with_no_class_below_90(understander):
    # Blind only on its first run (docs/nlu.md); kept as a regression test since.
    report = evaluate(understander, read_labelled(BLIND_V2))
    assert report.accuracy() >= 0.97
    assert min(report.class_accuracy(c) for c in report.class_totals) >= 0.90


def test_the_development_sets_have_no_misreads(understander):
    for name in ("nlu_heldout.jsonl", "nlu_heldout_fresh.jsonl"):
        assert evaluate(understander, read_labelled(ROOT / "tests" / "data" / name)).misreads == []


def test_several_tasks_and_degree_are_compared_as_commands_are():
    from nlu.heldout import comparable

    gold = {"kind": "command", "target": "cup", "relation": "left_of", "references": ["plate"],
            "then": [{"target": "fork", "relation": "closer", "references": ["plate"], "degree": "small"}]}
    assert comparable(gold) == comparable(dict(gold))
    assert comparable(gold) != comparable({**gold, "then": []})
    assert comparable(gold) != comparable({**gold, "then": [{**gold["then"][0], "degree": None}]})


BLIND_V3 = ROOT / "tests" / "data" / "nlu_heldout_blind_v3.jsonl"
HELD_OUT_V3B = ROOT / "tests" / "data" / "nlu_heldout_blind_v3b.jsonl"
HELD_OUT_V3B_FLOOR = 0.95
"""Its one run after issue 30's fixes: 239/250 = 95.6 % (docs/nlu.md)."""


def test_the_third_blind_set_stays_at_97_percent_with_no_class_below_92_and_no_misreads(understander):
    # Issue 30's blind set (448 lines, another author; docs/nlu.md): blind on its first run only.
    report = evaluate(understander, read_labelled(BLIND_V3))
    assert report.accuracy() >= 0.97
    low = {c: round(report.class_accuracy(c), 3) for c in report.class_totals if report.class_accuracy(c) < 0.92}
    assert not low, low
    assert report.misreads == [], report.misreads


def test_the_set_held_out_from_issue_30s_fixes_stays_where_its_one_run_put_it(understander):
    # Written by a third author and run once, after the fixes (docs/nlu.md); a floor, not a target.
    report = evaluate(understander, read_labelled(HELD_OUT_V3B))
    assert report.accuracy() >= HELD_OUT_V3B_FLOOR


WOULD = (ROOT / "tests" / "data" / "nlu_heldout_would.jsonl", ROOT / "tests" / "data" / "nlu_heldout_would2.jsonl")
""""Where would you put ...?" and its near misses, two sets written blind by helper sessions (60 and 50
lines; first runs 75.0 % with 12 misreads and, after the first set's fixes, 88.0 % with 5, every misread
a where-question read as a command; both used for the fixes since, docs/nlu.md)."""
WOULD_HELD_OUT = ROOT / "tests" / "data" / "nlu_heldout_would3.jsonl"
WOULD_HELD_OUT_FLOOR = 0.925
"""A third (40 lines), written blind after those fixes and run once: 37/40 = 92.5 %, no misreads."""


@pytest.mark.parametrize("path", WOULD, ids=[p.stem for p in WOULD])
def test_where_would_questions_are_never_acted_on_and_commands_near_them_still_are(understander, path):
    report = evaluate(understander, read_labelled(path))
    assert report.misreads == [], report.misreads
    assert report.class_accuracy("would") >= 0.95 and report.class_accuracy("command") >= 0.9


def test_the_where_would_set_held_out_from_the_fixes_stays_where_its_one_run_put_it(understander):
    report = evaluate(understander, read_labelled(WOULD_HELD_OUT))
    assert report.misreads == [], report.misreads
    assert report.accuracy() >= WOULD_HELD_OUT_FLOOR
