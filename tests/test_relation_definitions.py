"""templates/relations.toml: one record per relation, read by agent/core/relations.py and asked by every other part."""

from __future__ import annotations

import dataclasses

import pytest

from agent.core.paths import templates_dir
from agent.core.relations import (DEFAULT_RELATIONS, STACKING, FrameMode, RelationRegistry, command_phrase,
                                  load_definitions, parse_definitions, stacks)
from agent.model.baselines import BASELINES
from agent.model.frame import FrameConfig
from sim.demos import check_task_conditions
from sim.person import RULES, PersonConfig, check_judge_rules, judge_thresholds

FORMATS_IDS = ["right_of", "left_of", "behind", "in_front_of", "on_top_of", "close_to", "far_from", "between",
               "among", "closer", "farther", "other_side"]


def test_the_records_are_the_twelve_relations_of_formats_md_in_order():
    assert [d.id for d in load_definitions()] == FORMATS_IDS == [s.id for s in DEFAULT_RELATIONS]


def test_every_record_has_its_phrasings_file():
    assert all((templates_dir() / "commands" / f"{d.id}.txt").is_file() for d in load_definitions())


def test_every_record_gives_a_baseline_and_a_judge():
    assert list(BASELINES) == FORMATS_IDS and list(RULES) == FORMATS_IDS


def test_an_omitted_maximum_means_any_number_of_references():
    among = next(d.spec for d in load_definitions() if d.id == "among")
    assert (among.min_references, among.max_references, among.frame_mode) == (2, None, FrameMode.TOWARD_TARGET)


def test_a_record_missing_a_key_is_rejected_naming_relation_and_key():
    with pytest.raises(ValueError, match=r"relation 'near': missing key 'frame'"):
        parse_definitions({"near": {"phrase": "near", "references": [1, 1], "judge": {"rule": "close_to"}}})


def test_a_judge_without_a_rule_is_rejected():
    with pytest.raises(ValueError, match="need a rule"):
        parse_definitions({"near": {"phrase": "near", "references": [1], "frame": "absolute", "judge": {}}})


def test_the_person_config_defaults_are_the_records_thresholds():
    close = next(d for d in load_definitions() if d.id == "close_to")
    assert PersonConfig().close_gap == close.judge["close_gap"]


def test_a_shared_threshold_must_agree_between_relations():
    a, b = (d for d in load_definitions() if d.id in ("right_of", "left_of"))
    b = dataclasses.replace(b, judge=b.judge | {"max_gap": 0.3})
    with pytest.raises(ValueError, match="max_gap"):
        judge_thresholds((a, b))


NEAR = {"phrase": "near", "references": [1, 1], "frame": "toward_target", "judge": {"rule": "close_to"}}


def test_a_misspelt_key_is_rejected_not_ignored():
    with pytest.raises(ValueError, match=r"relation 'near': unknown key 'stack'"):
        parse_definitions({"near": NEAR | {"stack": True}})


def test_stacks_must_be_true_or_false():
    with pytest.raises(ValueError, match=r"relation 'near': stacks must be true or false"):
        parse_definitions({"near": NEAR | {"stacks": "yes"}})


def test_only_on_top_of_stacks_and_the_frame_and_validity_ask_the_record():
    assert STACKING == ("on_top_of",) == FrameConfig().stacking
    assert stacks("on_top_of") and not stacks("right_of") and not stacks("under")  # "under": taught at run time


def test_the_command_phrase_is_the_records_else_the_phrase():
    registry = RelationRegistry()
    assert command_phrase(registry["right_of"]) == "to the right of"
    assert command_phrase(registry["behind"]) == "behind"


def test_an_unknown_task_condition_is_rejected_naming_relation_and_condition():
    (near,) = parse_definitions({"near": NEAR | {"task": {"min_gapp": 0.1}}})
    with pytest.raises(ValueError, match=r"relation 'near': unknown task condition 'min_gapp'"):
        check_task_conditions([near])


def test_a_judge_rule_the_person_does_not_have_is_rejected():
    (near,) = parse_definitions({"near": NEAR | {"judge": {"rule": "nearby"}}})
    with pytest.raises(ValueError, match=r"relation 'near': the person has no test 'nearby'"):
        check_judge_rules((near,), ["close_to"])


def test_the_on_top_of_rule_needs_a_relation_that_stacks():
    (on,) = parse_definitions({"on": NEAR | {"judge": {"rule": "on_top_of"}}})
    with pytest.raises(ValueError, match=r"relation 'on': the judge rule 'on_top_of' needs stacks = true"):
        check_judge_rules((on,), ["on_top_of"])
