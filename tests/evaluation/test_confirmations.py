""""Like this?" in the evaluation (issue 27): where the robot is unsure it places and the person's judge
answers; a yes is learned without a demonstration, a no is followed by one. The loop and the
counting run on test doubles (a gated planner over the offset model); one run on the real parts."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from agent.core.ports import Reason
from agent.core.world import Task
from agent.evaluation.report import Report, confirmation_rows, validate_report
from agent.evaluation.scenarios import EvaluationConfig, Parts, evaluate, results_part
from agent.model import placement
from app.cli import main
from app.summary import markdown_summary

from .doubles import OffsetMemory, OffsetModel, WallChecker, demo, right_of_judge

REF_X = (-0.2, 0.0, 0.12, 0.2, -0.1, 0.05, 0.15, 0.1)
"""With the wall at x = 0.3, the plates at 0.12 and up leave free places only short of the model's mean."""

GATE = 0.01
"""The double's acceptance test: within 1 cm of the mean demonstrated offset."""


def gated_plan(task: Task, model: OffsetModel | None, checker: WallChecker, n: int, rng: np.random.Generator) -> placement.Plan:
    """The default learner's statuses on the double: ok (densest feasible and accepted), untypical
    (feasible ones, none accepted), insufficient (none feasible), no model."""
    if model is None:
        return placement.Plan(placement.NO_MODEL, None, np.zeros((0, 3)), np.zeros(0), [], None)
    check = checker.check(task, model.propose(task, n, rng))
    scores = model.log_density(task, check.positions)
    feasible = np.asarray(check.feasible, bool)
    ok = feasible & model.accepts(task, check.positions, GATE - 0.05)
    status = placement.OK if ok.any() else placement.UNTYPICAL if feasible.any() else placement.INSUFFICIENT_MODEL
    best = int(np.flatnonzero(ok)[np.argmax(scores[ok])]) if ok.any() else None
    return placement.Plan(status, None if best is None else check.positions[best].copy(), check.positions, scores,
                          list(check.reasons), best)


def double_parts() -> Parts:
    return Parts(WallChecker(), right_of_judge, new_memory=OffsetMemory, plan=gated_plan, baseline=lambda rel: None)


def run(**kw: object) -> dict:
    config = EvaluationConfig(**({"repetitions": 4, "candidates": 16} | kw))  # type: ignore[arg-type]
    return evaluate([demo(i, dx=0.2, ref_x=x) for i, x in enumerate(REF_X)], config, double_parts).to_dict()


@pytest.fixture(scope="module")
def on() -> dict:
    return run(confirmations=True, confirmation_weight=0.25)


def steps(report: dict):
    """(attempt at T_k, interaction k - 1, interaction k) over every scenario."""
    for rep in report["relations"]["right_of"]["repetitions"]:
        its = rep["interactions"]
        for k in range(1, len(its)):
            yield its[k - 1]["tasks"][its[k]["task"]], its[k - 1], its[k]


def test_the_robot_asks_only_about_tasks_it_did_not_place(on) -> None:
    asked = [(attempt, it) for attempt, _, it in steps(on) if "confirmation" in it]
    assert asked, "the wall should leave the robot unsure of some task"
    assert all(not attempt["solved"] for attempt, _ in asked)


def test_a_yes_adds_no_demonstration_and_a_no_is_followed_by_one(on) -> None:
    answers = set()
    for _, before, it in steps(on):
        if "confirmation" in it:
            yes = it["confirmation"]["accepted"]
            answers.add(yes)
            assert it["demonstrated"] is (not yes)
            assert it["demonstrations"] == before["demonstrations"] + (0 if yes else 1)
    assert answers == {True, False}, "the double's tasks should bring both answers"


def test_the_answer_is_the_judges_verdict_on_where_the_robot_put_it(on) -> None:
    tasks = {demo(i, dx=0.2, ref_x=x).id: demo(i, dx=0.2, ref_x=x).task for i, x in enumerate(REF_X)}
    for _, _, it in steps(on):
        if "confirmation" in it:
            c = it["confirmation"]
            assert c["accepted"] is bool(right_of_judge(tasks[it["task"]], c["position"]))


def test_a_yes_is_learned_so_the_evaluation_after_it_changes(on) -> None:
    accepted = [(before, it) for _, before, it in steps(on) if it.get("confirmation", {}).get("accepted")]
    assert accepted and any(before["tasks"] != it["tasks"] for before, it in accepted)


def test_the_summary_counts_confirmations_and_their_cost(on) -> None:
    reps = on["relations"]["right_of"]["repetitions"]
    last = len(REF_X)
    asked = [sum("confirmation" in it for it in rep["interactions"]) for rep in reps]
    demos = [rep["interactions"][last]["demonstrations"] for rep in reps]
    s = on["summary"]["relations"]["right_of"]
    assert s["confirmations"]["mean"][last] == pytest.approx(np.mean(asked))
    assert s["cost"]["mean"][last] == pytest.approx(np.mean(demos) + 0.25 * np.mean(asked))
    assert on["config"]["confirmations"] == {"weight": 0.25}


def test_confirmation_rows_count_the_yes_answers_apart(on) -> None:
    report = Report.from_dict(on)
    (name, demonstrations, asked, yes, cost), *_ = confirmation_rows(report, k=len(REF_X))
    reps = on["relations"]["right_of"]["repetitions"]
    assert name == "all relations"
    assert yes == pytest.approx(np.mean([sum(it.get("confirmation", {}).get("accepted", False) for it in rep["interactions"])
                                         for rep in reps]))
    assert 0 < yes < asked and cost == pytest.approx(demonstrations + 0.25 * asked)


def test_without_confirmations_the_report_has_none_of_their_fields() -> None:
    off = run()
    assert "confirmations" not in off["config"]
    assert not any("confirmation" in it for _, _, it in steps(off))
    assert "confirmations" not in off["summary"]["overall"] and "cost" not in off["summary"]["overall"]
    assert confirmation_rows(Report.from_dict(off)) == []


def test_confirmations_save_demonstrations_on_the_double(on) -> None:
    off = run()
    demos = lambda r: r["summary"]["overall"]["demonstrations"]["mean"][-1]  # noqa: E731
    assert demos(on) < demos(off)


def test_a_report_with_confirmations_reads_back_and_a_tampered_one_is_refused(on) -> None:
    assert validate_report(on) == []
    flipped = copy.deepcopy(on)
    where = next(it for _, _, it in steps(flipped) if "confirmation" in it)
    where["confirmation"]["accepted"] = not where["confirmation"]["accepted"]
    assert any(p.endswith(".confirmation.accepted: a yes adds no demonstration, a no is followed by one")
               for p in validate_report(flipped))
    unweighted = copy.deepcopy(on)
    del unweighted["config"]["confirmations"]
    assert "config.confirmations: the interactions hold confirmations; the config must give their weight" in validate_report(unweighted)
    solved = copy.deepcopy(on)
    _, _, it = next((a, b, i) for a, b, i in steps(solved) if a["solved"])
    it["confirmation"] = {"position": [0.1, 0.0, 0.05], "accepted": True}
    assert any("the robot asks only about a task it did not place" in p for p in validate_report(solved))


def test_a_confirmation_weight_outside_0_to_1_is_refused() -> None:
    with pytest.raises(ValueError, match="weight must be in"):
        run(confirmations=True, confirmation_weight=1.5)


def test_the_tentative_place_is_the_densest_feasible_candidate_of_an_untypical_plan() -> None:
    candidates = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    plan = placement.Plan(placement.UNTYPICAL, None, candidates, np.array([-1.0, -3.0, -2.0]),
                          [Reason.COLLISION, Reason.OK, Reason.OK], None)
    assert placement.tentative_position(plan) == pytest.approx([2.0, 0, 0])
    assert placement.tentative_position(placement.Plan(placement.UNTYPICAL, None, np.zeros((0, 3)), np.zeros(0), [], None)) is None
    ok = placement.Plan(placement.OK, candidates[1], candidates, np.zeros(3), [Reason.OK] * 3, 1)
    assert placement.tentative_position(ok) is None


# --- the real parts: pybullet feasibility, the simulated person's judge, the default learner --------


def test_evaluate_with_confirmations_writes_them_and_batch_is_incremental(tmp_path: Path, capsys) -> None:
    args = ["evaluate", "--learner", "default", "--relations", "left_of", "--repetitions", "2", "--workers", "1",
            "--no-plots", "--confirmations", "on"]
    assert main(args + ["--out", str(tmp_path / "inc")]) == 0
    assert "confirmations (" in capsys.readouterr().out
    assert main(args + ["--mode", "batch", "--out", str(tmp_path / "batch")]) == 0
    inc, batch = (json.loads((tmp_path / d / "report.json").read_text()) for d in ("inc", "batch"))
    assert results_part(inc) == results_part(batch)
    assert validate_report(inc) == [] and inc["config"]["confirmations"] == {"weight": 0.2}
    assert any("confirmation" in it for rep in inc["relations"]["left_of"]["repetitions"] for it in rep["interactions"])
    summary = (tmp_path / "inc" / "summary.md").read_text()
    assert "## Demonstrations and confirmations" in summary
    assert summary == markdown_summary(Report.from_dict(inc))


def test_a_confirmation_weight_without_confirmations_is_refused(tmp_path: Path, capsys) -> None:
    assert main(["evaluate", "--confirmation-weight", "0.3", "--out", str(tmp_path / "x")]) != 0
    assert "give it with --confirmations on" in capsys.readouterr().err
