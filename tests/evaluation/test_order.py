"""`evaluate --order` and `--transfer` (issue 27): relations taught one after another in one memory."""

from __future__ import annotations

import pytest

from agent.core.formats import read_demonstrations
from agent.core.paths import data_dir
from agent.evaluation.scenarios import EvaluationConfig, evaluate
from app.commands.evaluate import make_sim_parts

DEMOS = [d for d in read_demonstrations(data_dir() / "demos.jsonl") if d.relation in ("right_of", "left_of")]
ORDER = ("right_of", "left_of")


def run(**options):
    config = EvaluationConfig(repetitions=2, candidates=200, learner="default", protocol="corrections", **options)
    return evaluate(DEMOS, config, make_sim_parts)


@pytest.fixture(scope="module")
def plain():
    return run(relations=ORDER)


def test_an_order_without_transfer_gives_each_relation_its_results_alone(plain) -> None:
    ordered = run(order=ORDER)
    assert {r: e.to_dict() for r, e in ordered.relations.items()} == {r: e.to_dict() for r, e in plain.relations.items()}
    assert ordered.config["order"] == list(ORDER) and "transfer" not in ordered.config


def test_a_plain_evaluation_names_neither_order_nor_transfer(plain) -> None:
    assert "order" not in plain.config and "transfer" not in plain.config


def test_with_transfer_the_second_relation_places_before_its_first_demonstration(plain) -> None:
    borrowed = run(order=ORDER, transfer=True)
    assert borrowed.config["transfer"] is True
    before = [o.correct for rep in borrowed.relations["left_of"].repetitions for o in rep.interactions[0].tasks.values()]
    assert sum(bool(c) for c in before) > len(before) / 2
    alone = [o.solved for rep in plain.relations["left_of"].repetitions for o in rep.interactions[0].tasks.values()]
    assert not any(alone)
    # the first relation has nothing to borrow from: its results are as without transfer
    assert borrowed.relations["right_of"].to_dict() == plain.relations["right_of"].to_dict()


def test_the_summary_of_an_ordered_run_lists_what_each_relation_got_right_before_its_first() -> None:
    from app.summary import markdown_summary

    text = markdown_summary(run(order=ORDER, transfer=True))
    assert "## Taught one after another" in text and "models borrowed between relations: on" in text
    assert "| `left_of` |" in text.split("## Taught one after another")[1]


def test_the_summary_of_a_plain_run_has_no_such_section(plain) -> None:
    from app.summary import markdown_summary

    assert "Taught one after another" not in markdown_summary(plain)


def test_with_transfer_and_confirmations_a_no_to_a_borrowed_placement_is_followed_by_a_demonstration() -> None:
    from agent.evaluation.report import Report

    config = EvaluationConfig(repetitions=2, candidates=1000, learner="default", order=ORDER, transfer=True,
                              confirmations=True)  # the paper's protocol: no demonstration after a placement
    report = evaluate(DEMOS, config, make_sim_parts)
    asked = []
    for rep in report.relations["left_of"].repetitions:
        for before, it in zip(rep.interactions, rep.interactions[1:]):
            if it.confirmation is not None:
                asked.append((before.tasks[it.task].solved, it.confirmation.accepted, it.demonstrated))
    assert any(placed and not accepted for placed, accepted, _ in asked)  # a borrowed placement the person declined
    assert all(demonstrated is not accepted for _, accepted, demonstrated in asked)
    assert Report.from_dict(report.to_dict()).relations.keys() == report.relations.keys()
