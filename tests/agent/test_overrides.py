"""FIELD=VALUE settings of a learner's configuration (app/overrides.py), as benchmarks take them."""

from __future__ import annotations

import re

import pytest

from agent.model.learning import LEARNERS
from app.overrides import apply_overrides

DEFAULT, PAPER = LEARNERS["default"], LEARNERS["paper"]


def test_a_nested_field_is_set_with_its_own_type():
    config = apply_overrides(DEFAULT, ["planning.gate=0.99", "planning.budget=1000", "frame.gap=footprint"])
    assert config.planning is not None and config.planning.gate == 0.99 and config.planning.budget == 1000
    assert config.frame.gap == "footprint"


def test_a_field_of_the_model_configuration_itself_is_set():
    assert apply_overrides(DEFAULT, ["augment_copies=2"]).augment_copies == 2


def test_the_preset_itself_is_left_as_it_was():
    apply_overrides(DEFAULT, ["prior.weight=0"])
    assert DEFAULT.prior is not None and DEFAULT.prior.weight == 1.0


def test_none_drops_a_part_that_may_be_none():
    assert apply_overrides(DEFAULT, ["planning=none"]).planning is None


def test_booleans_are_true_or_false():
    config = apply_overrides(DEFAULT, ["planning.retry_untypical=false"])
    assert config.planning is not None and config.planning.retry_untypical is False


@pytest.mark.parametrize("assignment, message", [
    ("planning.gatee=1", "unknown field 'planning.gatee'; PlanningConfig has candidates"),
    ("gate=1", "unknown field 'gate'; ModelConfig has frame"),
    ("planning.gate=high", "planning.gate='high': expected float | None"),
    ("prior.weight=-1", "prior.weight=-1: weight must be >= 0"),
    ("planning.redraw=sideways", "planning.redraw=sideways: redraw must be one of"),
    ("frame.gap=none", "frame.gap cannot be none"),
    ("frame=size_aware", "frame is a FrameConfig: set its fields"),
    ("planning.gate", "'planning.gate': expected FIELD=VALUE"),
])
def test_a_bad_setting_is_refused_naming_the_field(assignment, message):
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        apply_overrides(DEFAULT, [assignment])


def test_a_part_the_learner_does_not_have_cannot_be_set():
    with pytest.raises(ValueError, match="planning is none in this learner"):
        apply_overrides(PAPER, ["planning.gate=0.9"])
