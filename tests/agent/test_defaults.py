"""Defaults defined once (agent.core.defaults): the library reproduces the paper, the command line the default learner."""

from __future__ import annotations

import argparse
import inspect

from agent.core.defaults import DEFAULT_LEARNER, LEARNER_NAMES, MAX_CANDIDATES, PAPER_CANDIDATES, PAPER_LEARNER
from agent.dialogue.manager import DialogueConfig
from app.session import SessionOptions
from agent.evaluation.scenarios import EvaluationConfig
from agent.model import placement
from agent.model.learning import LEARNERS, ModelConfig, default_candidates


def test_the_learners_a_user_can_name_are_the_presets() -> None:
    assert sorted(LEARNER_NAMES) == sorted(LEARNERS) and {DEFAULT_LEARNER, PAPER_LEARNER} <= set(LEARNERS)


def test_the_library_defaults_to_the_paper_with_the_papers_candidates() -> None:
    assert LEARNERS[PAPER_LEARNER] == ModelConfig() and default_candidates(ModelConfig()) == PAPER_CANDIDATES
    assert SessionOptions().learner == EvaluationConfig().learner == PAPER_LEARNER
    assert SessionOptions().candidates == EvaluationConfig().candidates == DialogueConfig().candidates == PAPER_CANDIDATES
    assert inspect.signature(placement.plan).parameters["n"].default == PAPER_CANDIDATES


def test_the_command_line_defaults_to_the_default_learner_and_caps_the_candidates() -> None:
    from app.commands import evaluate
    from app.commands._options import add_session_arguments

    for add in (add_session_arguments, evaluate.add_arguments):
        parser = argparse.ArgumentParser()
        add(parser)
        assert parser.parse_args([]).learner == DEFAULT_LEARNER
    assert LEARNERS[DEFAULT_LEARNER].planning is not None
    assert default_candidates(LEARNERS[DEFAULT_LEARNER]) <= MAX_CANDIDATES
