"""The summary (means and deviations per interaction), report validation, and the Markdown table."""

from __future__ import annotations

import copy

import pytest

from agent.evaluation.report import Report, mean_std, validate_report
from app.summary import comparison_rows, markdown_summary

NO = {"solved": False, "position": None, "correct": None}
YES = {"solved": True, "position": [0.2, 0.0, 0.05], "correct": True}
WRONG = {"solved": True, "position": [-0.2, 0.0, 0.05], "correct": False}


def hand_made_report() -> dict:
    """Two tasks a, b; repetition 0 asks a then b, repetition 1 asks b then a."""
    rep0 = {"order": ["a", "b"], "interactions": [
        {"after": 0, "demonstrations": 0, "tasks": {"a": NO, "b": NO}},
        {"after": 1, "task": "a", "demonstrated": True, "demonstrations": 1, "tasks": {"a": WRONG, "b": NO}},
        {"after": 2, "task": "b", "demonstrated": True, "demonstrations": 2, "tasks": {"a": YES, "b": YES}},
    ]}
    rep1 = {"order": ["b", "a"], "interactions": [
        {"after": 0, "demonstrations": 0, "tasks": {"a": NO, "b": NO}},
        {"after": 1, "task": "b", "demonstrated": True, "demonstrations": 1, "tasks": {"a": YES, "b": YES}},
        {"after": 2, "task": "a", "demonstrated": False, "demonstrations": 1, "tasks": {"a": YES, "b": YES}},
    ]}
    report = {"config": {"seed": 0, "repetitions": 2, "candidates": 50},
              "relations": {"right_of": {"baseline": {"tasks": {"a": YES, "b": NO}}, "repetitions": [rep0, rep1]}}}
    return Report.from_dict(report, summarize=True).to_dict()


def rel_summary(report=None):
    return (report or hand_made_report())["summary"]["relations"]["right_of"]


def test_seen_is_undefined_before_the_first_interaction_and_unseen_after_the_last():
    s = rel_summary()
    assert s["seen"]["mean"][0] is None and s["seen"]["std"][0] is None
    assert s["unseen"]["mean"][-1] is None and s["unseen"]["std"][-1] is None


def test_ratios_are_averaged_over_repetitions():
    s = rel_summary()
    assert s["seen"]["mean"] == [None, 1.0, 1.0]
    assert s["unseen"]["mean"] == [0.0, 0.5, None] and s["unseen"]["std"] == [0.0, 0.5, None]
    assert s["all"]["mean"] == [0.0, 0.75, 1.0] and s["all"]["std"] == [0.0, 0.25, 0.0]


def test_demonstrations_are_counted_per_interaction():
    s = rel_summary()
    assert s["demonstrations"]["mean"] == [0.0, 1.0, 1.5] and s["demonstrations"]["std"] == [0.0, 0.0, 0.5]


def test_correct_ratios_count_only_placements_the_judge_accepts():
    s = rel_summary()
    assert s["seen_correct"]["mean"] == [None, 0.5, 1.0]
    assert s["all_correct"]["mean"] == [0.0, 0.5, 1.0]


def test_the_baseline_ratio_is_over_its_tasks():
    assert rel_summary()["baseline"] == {"all": 0.5, "all_correct": 0.5}


def test_overall_pools_scenarios_and_also_gives_the_spread_between_relations():
    report = hand_made_report()
    other = copy.deepcopy(report["relations"]["right_of"])
    for rep in other["repetitions"]:
        for it in rep["interactions"][1:]:
            it["tasks"] = {"a": YES, "b": YES}
    report["relations"]["left_of"] = other
    o = Report.from_dict(report, summarize=True).summary["overall"]
    assert o["scenarios"] == 4 and o["relations"] == 2
    # after 1 interaction: all = 0.5, 1 (right_of) and 1, 1 (left_of)
    assert o["all"]["mean"][1] == 0.875
    assert o["all"]["std"][1] == pytest.approx(0.216506, abs=1e-6)
    assert o["all"]["std_relations"][1] == 0.125


def test_mean_std_uses_the_population_deviation_and_skips_undefined_values():
    assert mean_std([1, 1, 1, 1, 1, 1, 1, 0, 0, 0]) == (0.7, pytest.approx(0.458258, abs=1e-6))
    assert mean_std([None, 1.0]) == (1.0, 0.0)
    assert mean_std([None]) == (None, None)


def test_a_well_formed_report_validates():
    assert validate_report(hand_made_report()) == []


@pytest.mark.parametrize("break_it, field", [
    (lambda r: r["relations"]["right_of"]["repetitions"][0]["interactions"][0]["tasks"].update(a=YES | {"position": None}), "position"),
    (lambda r: r["relations"]["right_of"]["repetitions"][0]["interactions"][1]["tasks"].update(b=NO | {"correct": False}), "correct"),
    (lambda r: r["relations"]["right_of"]["repetitions"][0]["interactions"].pop(), "interactions"),
    (lambda r: r["relations"]["right_of"]["repetitions"][1]["interactions"][2].update(demonstrations=3), "demonstrations"),
    (lambda r: r["relations"]["right_of"]["repetitions"][0]["interactions"][1]["tasks"].pop("b"), "task ids"),
    (lambda r: r["relations"]["right_of"]["repetitions"].pop(), "expected 2"),
    (lambda r: r["relations"]["right_of"].pop("baseline"), "baseline"),
    (lambda r: r["config"].update(seed="0"), "config.seed"),
    (lambda r: r.pop("summary"), "summary"),
])
def test_a_malformed_report_is_rejected_naming_the_field(break_it, field):
    report = hand_made_report()
    break_it(report)
    problems = validate_report(report)
    assert problems and any(field in p for p in problems), problems


def test_a_summary_that_does_not_match_the_outcomes_is_rejected():
    report = hand_made_report()
    report["summary"]["relations"]["right_of"]["all"]["mean"][1] = 0.9
    assert validate_report(report) == ["summary: does not match the per-task outcomes (recompute with agent.evaluation.report.summarize)"]


def test_the_markdown_summary_has_a_row_per_interaction_and_per_relation():
    md = markdown_summary(Report.from_dict(hand_made_report()))
    assert "| 1 | 1.00 ± 0.00 | 100.0 ± 0.0 % | 50.0 ± 50.0 % | 75.0 ± 25.0 % |" in md
    assert "| `right_of` | 2 |" in md


def test_the_comparison_puts_the_paper_figures_next_to_ours():
    rows = {r[0]: r for r in comparison_rows(hand_made_report()["summary"])}
    assert rows["baseline, all tasks (over relations)"][1:3] == ("52.5 ± 24.9 %", "50.0 ± 0.0 %")
    assert rows["seen after 1 interaction"][2] == "100.0 ± 0.0 %"


def corrections_report() -> dict:
    """Tasks a, b asked in that order: a is demonstrated, the robot then places b wrong and is corrected."""
    rep = {"order": ["a", "b"], "interactions": [
        {"after": 0, "demonstrations": 0, "tasks": {"a": NO, "b": NO}},
        {"after": 1, "task": "a", "demonstrated": True, "demonstrations": 1, "tasks": {"a": WRONG, "b": WRONG}},
        {"after": 2, "task": "b", "demonstrated": True, "corrected": True, "demonstrations": 2, "tasks": {"a": YES, "b": YES}},
    ]}
    report = {"config": {"seed": 0, "repetitions": 1, "candidates": 50, "protocol": "corrections"},
              "relations": {"right_of": {"baseline": None, "repetitions": [rep]}}}
    return Report.from_dict(report, summarize=True).to_dict()


def test_a_correction_is_read_back_from_the_report():
    report = corrections_report()
    assert validate_report(report) == []
    assert report["relations"]["right_of"]["repetitions"][0]["interactions"][2]["corrected"] is True


def test_a_correction_after_no_placement_is_rejected_naming_the_field():
    report = corrections_report()
    report["relations"]["right_of"]["repetitions"][0]["interactions"][1]["corrected"] = True  # the attempt found no place
    assert any("interactions[1].corrected" in p for p in validate_report(report))


def test_the_markdown_summary_gives_claimed_minus_correct_overall_and_per_relation():
    md = markdown_summary(Report.from_dict(hand_made_report()))
    # after the last interaction (2 < 10): all tasks claimed; correct: 100 %
    assert "| all relations | 100.0 % | 100.0 % | 0.0 | 1.50 |" in md
    first = Report.from_dict(corrections_report())
    assert "| `right_of` | 100.0 % | 100.0 % | 0.0 | 2.00 | 1.00 |" in markdown_summary(first)


def test_claimed_minus_correct_counts_the_placements_the_person_rejects():
    from agent.evaluation.report import claimed_rows

    report = Report.from_dict(hand_made_report())
    _, claimed, correct, _, _ = claimed_rows(report, k=1)[0]
    assert (claimed, correct) == (0.75, 0.5)  # after 1: rep 0 places a wrong, b not at all; rep 1 both right
