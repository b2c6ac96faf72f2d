"""templates/relations.toml: one record per relation, read by the registry, the NLU, the baselines and the judge."""

from __future__ import annotations

import dataclasses

import pytest

from agent.core.paths import templates_dir
from agent.core.relations import DEFAULT_RELATIONS, FrameMode, load_definitions, parse_definitions
from agent.model.baselines import BASELINES
from sim.person import RULES, PersonConfig, judge_thresholds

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
