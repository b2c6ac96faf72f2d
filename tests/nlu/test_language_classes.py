"""How people really talk (issue 10): one behaviour per class of phrasing, each with a few members."""

from __future__ import annotations

import pytest

from agent.core.outcomes import GroundedCommand as C
from agent.core.outcomes import NluError
from agent.core.relations import RelationRegistry, RelationSpec
from nlu.understander import SpacyUnderstander

SCENE = ["cup", "plate", "milk", "bowl", "fork", "knife", "spoon", "tray", "cereal box", "teapot"]


def _check(understander, cases, context_target=None):
    for text, expected in cases:
        assert understander.understand(text, SCENE, context_target) == expected, text


def test_1_next_to_beside_by_and_near_mean_close_to(understander):
    _check(understander, [(f"put the cup {w} the plate", C("cup", "close_to", ("plate",)))
                          for w in ("next to", "beside", "by", "near", "adjacent to", "right next to", "close by")])


def test_1_a_word_we_lack_stays_unknown_and_a_word_may_be_redefined(understander):
    assert understander.understand("put the cup under the plate", SCENE).error == "unknown_relation"
    registry = RelationRegistry()
    registry.add(RelationSpec("next_to", "next to"))
    assert SpacyUnderstander(relations=registry).understand("put the cup next to the plate", SCENE) == \
        C("cup", "next_to", ("plate",))


def test_2_places_and_times_fill_no_role(understander):
    _check(understander, [
        ("put the cup on the counter in front of the milk", C("cup", "in_front_of", ("milk",))),
        ("on the table, put the cup left of the plate", C("cup", "left_of", ("plate",))),
        ("put the cup behind the bowl in about an hour", C("cup", "behind", ("bowl",))),
    ])


def test_2_an_unknown_noun_in_a_role_is_still_an_unknown_object(understander):
    out = understander.understand("put the banana on the counter in front of the milk", SCENE)
    assert isinstance(out, NluError) and out.error == "unknown_object" and "banana" in out.message


def test_3_middles_are_between_and_groups_are_among(understander):
    _check(understander, [
        ("put the cup in the middle of the fork and the knife", C("cup", "between", ("fork", "knife"))),
        ("put the cup in the centre of the fork and the knife", C("cup", "between", ("fork", "knife"))),
        ("put the cup in the space between the fork and the knife", C("cup", "between", ("fork", "knife"))),
        ("put the cup between the fork, the knife and the spoon", C("cup", "among", ("fork", "knife", "spoon"))),
        ("put the cup in the middle of the fork, the knife and the bowl", C("cup", "among", ("fork", "knife", "bowl"))),
    ])


def test_4_the_side_word_decides_after_a_possessor_or_a_vaguer_phrase(understander):
    _check(understander, [
        ("put the cup on the plate's left side", C("cup", "left_of", ("plate",))),
        ("put the cup to the bowl's right", C("cup", "right_of", ("bowl",))),
        ("put the milk on the cup's other side", C("milk", "other_side", ("cup",))),
        ("put the cup next to the plate, on its left", C("cup", "left_of", ("plate",))),
        ("put the cup beside the plate to the left", C("cup", "left_of", ("plate",))),
        ("put the cup left of the plate, right beside it", C("cup", "left_of", ("plate",))),
        ("put the cup next to the bowl, behind it", C("cup", "behind", ("bowl",))),
    ])


def test_5_the_asserted_relation_wins_over_a_negated_or_corrected_one(understander):
    _check(understander, [
        ("put the cup not on the plate but next to it", C("cup", "close_to", ("plate",))),
        ("put the cup behind the bowl, not next to it", C("cup", "behind", ("bowl",))),
        ("put the cup nowhere near the bowl", C("cup", "far_from", ("bowl",))),
        ("put the cup to the right \u2014 I mean left \u2014 of the tray", C("cup", "left_of", ("tray",))),
        ("put it left of the plate, on second thought, put it far from the bowl", C("cup", "far_from", ("bowl",))),
    ], context_target="cup")


def test_6_dynamic_relations_in_plain_words(understander):
    _check(understander, [
        ("move the cup towards the bowl", C("cup", "closer", ("bowl",))),
        ("move the cup a touch closer to the bowl", C("cup", "closer", ("bowl",), "small")),
        ("increase the gap between the fork and the knife", C("fork", "farther", ("knife",))),
        ("reduce the distance between the fork and the knife", C("fork", "closer", ("knife",))),
        ("make the gap between the fork and the knife bigger", C("fork", "farther", ("knife",))),
    ])


def test_6_away_from_after_a_verb_of_moving_is_farther_and_otherwise_far_from(understander):
    """"Move X away from Y" moves it farther than it is now; "put X away from Y" places it far from Y."""
    _check(understander, [
        ("move the fork away from the knife", C("fork", "farther", ("knife",))),
        ("Push the milk away from the bowl.", C("milk", "farther", ("bowl",))),
        ("could you slide the spoon a bit away from the plate", C("spoon", "farther", ("plate",), "small")),
        ("away from the tray, shift the cup", C("cup", "farther", ("tray",))),
        ("put the fork away from the knife", C("fork", "far_from", ("knife",))),
        ("keep the milk away from the bowl", C("milk", "far_from", ("bowl",))),
        ("move the fork far away from the knife", C("fork", "far_from", ("knife",))),
        ("move the fork well away from the knife", C("fork", "far_from", ("knife",))),
    ])
    assert understander.understand("is the fork away from the knife?", SCENE).relation == "far_from"


def test_6_a_relation_without_an_object_means_the_object_in_context(understander):
    assert understander.understand("Closer to the bowl, please.", SCENE, "cup") == C("cup", "closer", ("bowl",))
    assert understander.understand("Closer to the bowl, please.", SCENE).error == "missing_target"


def test_5_a_correction_may_say_the_preposition_again(understander):
    _check(understander, [
        ("Put the cup to the left, I mean to the right, of the tray.", C("cup", "right_of", ("tray",))),
        ("put the cup on the left, sorry, on the right of the bowl", C("cup", "right_of", ("bowl",))),
        # Words between the relation and the correction: the correction starts a new clause as before.
        ("put the cup left of the bowl, no, to the right of the plate", C("cup", "right_of", ("plate",))),
    ])


def test_7_the_last_complete_instruction_stands(understander):
    _check(understander, [
        ("Slide the spoon to the left. Place it in front of the cup.", C("spoon", "in_front_of", ("cup",))),
        ("Put the cup left of the plate. Thanks.", C("cup", "left_of", ("plate",))),
        ("Put the cup left of the plate. All done!", C("cup", "left_of", ("plate",))),
        ("Put the milk on the left of the bowl - no wait - on the right of it.", C("milk", "right_of", ("bowl",))),
        ("Put the cup next to the fork, sorry, I meant next to the knife.", C("cup", "close_to", ("knife",))),
    ])


def test_8_text_forms_do_not_matter(understander):
    _check(understander, [
        ("\uff30\uff55\uff54 the cup left of the plate", C("cup", "left_of", ("plate",))),
        ("PUT THE CUP \u201cLEFT OF\u201d THE PLATE", C("cup", "left_of", ("plate",))),
        ("so um put the cup uh left of the plate thank you", C("cup", "left_of", ("plate",))),
        ("put the tea pot left of the plate", C("teapot", "left_of", ("plate",))),
        ("put the cerealbox left of the plate", C("cereal box", "left_of", ("plate",))),
    ])


def test_8_a_modifier_that_contradicts_the_scene_is_an_unknown_object(understander):
    out = understander.understand("put the pizza box left of the plate", SCENE)
    assert isinstance(out, NluError) and out.error == "unknown_object" and "pizza box" in out.message
    out = understander.understand("put the tea towel left of the plate", SCENE + ["tea"])
    assert isinstance(out, NluError) and out.error == "unknown_object" and "tea towel" in out.message


@pytest.mark.parametrize("text,asked", [
    ("put the cup left of the plate and behind the bowl", "left of the plate or behind the bowl"),
    ("put the cup left or right of the plate", "left of the plate or right of the plate"),
    ("put the cup either to the left or to the right of the plate", "left of the plate or right of the plate"),
    ("put the cup on the plate or beside it", "on top of the plate or close to the plate"),
])
def test_9_two_different_relations_are_a_question_back(understander, text, asked):
    out = understander.understand(text, SCENE)
    assert isinstance(out, NluError) and out.error == "ambiguous_relation" and asked in out.message
