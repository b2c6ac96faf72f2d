"""The evaluation of the default learner: batch = incremental, and the report names its learner."""

from __future__ import annotations

import pytest

from app.commands.evaluate import DEFAULT_DEMOS, make_sim_parts
from agent.core.formats import read_demonstrations
from agent.evaluation.report import validate_report
from agent.evaluation.scenarios import EvaluationConfig, evaluate, results_part

SMALL = dict(relations=("close_to", "among"), repetitions=2, candidates=200, seed=0, learner="default", workers=1)


@pytest.fixture(scope="module")
def demos():
    return read_demonstrations(DEFAULT_DEMOS)


@pytest.fixture(scope="module")
def report(demos):
    return evaluate(demos, EvaluationConfig(**SMALL), make_sim_parts)


def test_the_default_learners_report_is_valid_and_names_it(report):
    assert validate_report(report.to_dict()) == []
    assert report.config["learner"] == "default"


def test_the_paper_learners_report_has_no_learner_key(demos):
    paper = evaluate(demos, EvaluationConfig(relations=("close_to",), repetitions=1, candidates=50), make_sim_parts)
    assert "learner" not in paper.config


def test_batch_learning_gives_the_identical_report_with_the_default_learner(demos, report):
    batch = evaluate(demos, EvaluationConfig(**(SMALL | {"mode": "batch"})), make_sim_parts)
    assert results_part(batch.to_dict()) == results_part(report.to_dict())


def test_an_unknown_learner_is_refused_before_any_work(demos):
    with pytest.raises(ValueError, match="unknown learner"):
        evaluate(demos, EvaluationConfig(learner="clever"), make_sim_parts)
