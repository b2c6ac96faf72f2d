"""The teacher's protocol: the paper's (a demonstration only when the robot finds no place) and
"corrections" (also when the person judges its placement wrong), on the real memory, learners,
planner, pybullet feasibility and judge."""

from __future__ import annotations

import dataclasses

import pytest

from app.cli import main
from app.commands.evaluate import DEFAULT_DEMOS, make_sim_parts
from agent.core.formats import read_demonstrations
from agent.core.world import Demonstration
from agent.evaluation.report import Report, validate_report
from app.summary import markdown_summary
from agent.evaluation.scenarios import EvaluationConfig, evaluate, results_part, task_order

RIGHT_OF = dict(relations=("right_of",), repetitions=1, seed=0, learner="default", candidates=1000, workers=1)


def mirrored(d: Demonstration) -> Demonstration:
    """The demonstration with the target set on the reference's other side: "right of" shown as left of."""
    ref, final = d.scene.position(d.references[0]), d.target_final_position
    x, y = 2 * ref[:2] - final[:2]
    return dataclasses.replace(d, final={**d.final, d.target: ((float(x), float(y), float(final[2])), d.final[d.target][1])})


@pytest.fixture(scope="module")
def mistaken_first() -> list[Demonstration]:
    """Four "right of" demonstrations; the one the scenario's order asks first shows left of, so
    the robot learns a wrong model it can place with."""
    demos = [d for d in read_demonstrations(DEFAULT_DEMOS) if d.relation == "right_of"][:4]
    first = task_order(RIGHT_OF["seed"], "right_of", 0, [d.id for d in demos])[0]
    return [mirrored(d) if d.id == first else d for d in demos]


def scenario(demos: list[Demonstration], **kw: object) -> dict:
    return evaluate(demos, EvaluationConfig(**(RIGHT_OF | kw)), make_sim_parts).to_dict()  # type: ignore[arg-type]


def attempts(report: dict) -> list[tuple[dict, dict]]:
    """(the robot's attempt at T_k, interaction k) for k = 1..n."""
    rep = report["relations"]["right_of"]["repetitions"][0]
    its = rep["interactions"]
    return [(its[k - 1]["tasks"][its[k]["task"]], its[k]) for k in range(1, len(its))]


@pytest.fixture(scope="module")
def corrections(mistaken_first: list[Demonstration]) -> dict:
    return scenario(mistaken_first, protocol="corrections")


@pytest.fixture(scope="module")
def paper(mistaken_first: list[Demonstration]) -> dict:
    return scenario(mistaken_first)


def test_with_corrections_a_feasible_but_wrong_placement_brings_a_demonstration(corrections):
    wrong = [it for attempt, it in attempts(corrections) if attempt["solved"] and not attempt["correct"]]
    assert wrong, "the mistaken first demonstration should make the robot place wrong"
    assert all(it["demonstrated"] and it["corrected"] for it in wrong)


def test_with_corrections_a_demonstration_follows_exactly_a_failed_or_wrong_attempt(corrections):
    for attempt, it in attempts(corrections):
        assert it["demonstrated"] is (not attempt["solved"] or not attempt["correct"])
        assert it.get("corrected", False) is (it["demonstrated"] and attempt["solved"])


def test_with_the_papers_teacher_the_same_wrong_placements_pass_uncorrected(paper):
    wrong = [it for attempt, it in attempts(paper) if attempt["solved"] and not attempt["correct"]]
    assert wrong and not any(it["demonstrated"] for it in wrong)
    assert not any("corrected" in it for _, it in attempts(paper))


def test_corrections_undo_the_mistaken_demonstration_where_the_papers_teacher_leaves_it(paper, corrections):
    last = lambda r: r["summary"]["relations"]["right_of"]["all_correct"]["mean"][-1]  # noqa: E731
    assert last(corrections) > last(paper)


def test_the_report_names_the_corrections_protocol_and_validates(corrections):
    assert corrections["config"]["protocol"] == "corrections"
    assert validate_report(corrections) == []
    assert Report.from_dict(corrections).to_dict() == corrections  # "corrected" survives a round trip


def test_the_papers_protocol_is_the_default_and_leaves_the_report_as_it_was(mistaken_first, paper):
    assert "protocol" not in paper["config"]
    assert results_part(scenario(mistaken_first, protocol="paper")) == results_part(paper)


def test_the_summary_counts_the_corrections_and_says_the_protocol(corrections, paper):
    md = markdown_summary(Report.from_dict(corrections))
    assert "Protocol: corrections." in md
    assert "| relation | claimed | correct | claimed − correct | demonstrations | corrections |" in md
    plain = markdown_summary(Report.from_dict(paper))
    assert "Protocol" not in plain and "| relation | claimed | correct | claimed − correct | demonstrations |" in plain


def test_batch_learning_gives_the_identical_report_under_corrections(mistaken_first, corrections):
    batch = scenario(mistaken_first, protocol="corrections", mode="batch")
    assert results_part(batch) == results_part(corrections)


def test_two_workers_give_the_identical_report_under_corrections():
    demos = read_demonstrations(DEFAULT_DEMOS)
    config = dict(relations=("left_of", "among"), repetitions=2, seed=0, learner="default", candidates=1000,
                  protocol="corrections")
    one = evaluate(demos, EvaluationConfig(**config, workers=1), make_sim_parts).to_dict()  # type: ignore[arg-type]
    two = evaluate(demos, EvaluationConfig(**config, workers=2), make_sim_parts).to_dict()  # type: ignore[arg-type]
    assert results_part(two) == results_part(one)


def test_an_unknown_protocol_is_refused_before_any_work(mistaken_first):
    with pytest.raises(ValueError, match="protocol must be paper or corrections, got 'lenient'"):
        evaluate(mistaken_first, EvaluationConfig(protocol="lenient"), make_sim_parts)


def test_the_command_refuses_an_unknown_protocol_in_a_sentence(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--protocol", "lenient", "--out", str(tmp_path)])
    assert exit_.value.code == 2
    assert "--protocol: invalid choice: 'lenient'" in capsys.readouterr().err
