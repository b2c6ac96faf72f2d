"""Grounding on its own: mentions as the NER would give them, no spaCy involved."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from agent.core.outcomes import GroundedCommand, NluError
from agent.core.relations import RelationRegistry, RelationSpec
from nlu.grounding import Lexicon, ground, match_relation
from nlu.names import SceneNames, edit_distance, find_objects, singulars, word_distance, words_of
from nlu.mentions import Mention, Parsed
from nlu.templates import Templates

TEMPLATES = Templates.load()
LEX = Lexicon.build(TEMPLATES, RelationRegistry())
SCENE = SceneNames.from_objects(["cup", "plate", "milk", "bowl", "fork", "spoon", "cereal box"])


def parsed(text: str, *roles: tuple[str, str]) -> Parsed:
    """text with (label, phrase) mentions, each phrase located after the previous one."""
    words = words_of(text)
    mentions, at = [], 0
    for label, phrase in roles:
        p = words_of(phrase)
        i = next(i for i in range(at, len(words)) if words[i:i + len(p)] == p)
        mentions.append(Mention(label, i, i + len(p)))
        at = i + len(p)
    return Parsed(text, words, tuple(mentions))


def cmd(text: str, *roles: tuple[str, str], scene: SceneNames = SCENE, context: str | None = None):
    return ground(parsed(text, *roles), scene, LEX, context)


T, R, F = "TARGET", "RELATION", "REFERENCE"


def test_a_plain_command_grounds_to_target_relation_reference():
    out = cmd("put the cup to the right of the plate", (T, "cup"), (R, "to the right of"), (F, "plate"))
    assert out == GroundedCommand("cup", "right_of", ("plate",))


def test_determiners_and_adjectives_are_skipped():
    out = cmd("put the small red cup behind the big plate", (T, "small red cup"), (R, "behind"), (F, "big plate"))
    assert out == GroundedCommand("cup", "behind", ("plate",))


def test_plurals_ground_to_the_singular_name():
    out = cmd("put the cups behind the forks", (T, "cups"), (R, "behind"), (F, "forks"))
    assert out == GroundedCommand("cup", "behind", ("fork",))


def test_catalogue_aliases_ground_to_the_scene_name():
    out = cmd("put the mug behind the milk carton", (T, "mug"), (R, "behind"), (F, "milk carton"))
    assert out == GroundedCommand("cup", "behind", ("milk",))


def test_an_alias_grounds_only_to_objects_in_the_scene():
    scene = SceneNames.from_objects(["plate", "bowl"])
    out = cmd("put the mug behind the plate", (T, "mug"), (R, "behind"), (F, "plate"), scene=scene)
    assert isinstance(out, NluError) and out.error == "unknown_object"


def test_small_typos_are_forgiven():
    out = cmd("put the cupp left of the plaet", (T, "cupp"), (R, "left of"), (F, "plaet"))
    assert out == GroundedCommand("cup", "left_of", ("plate",))


def test_a_replaced_letter_in_a_three_letter_word_is_another_word():
    assert word_distance("cap", "cup") is None
    assert word_distance("cpu", "cup") == 1


def test_multi_word_names_ground_whole_and_by_their_head_noun():
    assert cmd("put the cereal box behind the cup", (T, "cereal box"), (R, "behind"), (F, "cup")) \
        == GroundedCommand("cereal box", "behind", ("cup",))
    assert cmd("put the box behind the cup", (T, "box"), (R, "behind"), (F, "cup")) \
        == GroundedCommand("cereal box", "behind", ("cup",))


def test_a_name_said_in_the_scene_beats_an_alias_of_another_object():
    scene = SceneNames.from_objects(["cup", "mug", "plate"])
    assert cmd("put the mug behind the plate", (T, "mug"), (R, "behind"), (F, "plate"), scene=scene).target == "mug"


def test_references_keep_the_order_they_are_named_in():
    a = cmd("put the cup between the fork and the spoon", (T, "cup"), (R, "between"), (F, "fork"), (F, "spoon"))
    b = cmd("put the cup between the spoon and the fork", (T, "cup"), (R, "between"), (F, "spoon"), (F, "fork"))
    assert a.references == ("fork", "spoon") and b.references == ("spoon", "fork")


def test_one_reference_mention_naming_several_objects_is_split():
    out = cmd("put the cup among the fork the spoon and the milk", (T, "cup"), (R, "among"),
              (F, "fork the spoon and the milk"))
    assert out == GroundedCommand("cup", "among", ("fork", "spoon", "milk"))


def test_objects_the_ner_missed_are_found_by_their_names():
    out = cmd("put the cup to the right of the plate", (R, "to the right of"))
    assert out == GroundedCommand("cup", "right_of", ("plate",))


def test_fronted_relation_the_target_comes_last():
    out = cmd("between the fork and the spoon put the plate", (R, "between"))
    assert out == GroundedCommand("plate", "between", ("fork", "spoon"))


def test_it_is_the_context_target():
    out = cmd("now put it behind the milk", (T, "it"), (R, "behind"), (F, "milk"), context="cup")
    assert out == GroundedCommand("cup", "behind", ("milk",))


def test_it_without_context_is_a_missing_target():
    out = cmd("now put it behind the milk", (T, "it"), (R, "behind"), (F, "milk"))
    assert isinstance(out, NluError) and out.error == "missing_target" and "'it'" in out.message


def test_it_as_reference_is_the_context_target():
    out = cmd("put the plate close to it", (T, "plate"), (R, "close to"), context="cup")
    assert out == GroundedCommand("plate", "close_to", ("cup",))


@pytest.mark.parametrize("text,roles,code", [
    ("put the banana behind the plate", [(T, "banana"), (R, "behind"), (F, "plate")], "unknown_object"),
    ("put the cup under the plate", [(T, "cup"), (R, "under"), (F, "plate")], "unknown_relation"),
    ("to the left of the bowl", [(R, "to the left of"), (F, "bowl")], "missing_target"),
    ("put the plate between the fork", [(T, "plate"), (R, "between"), (F, "fork")], "missing_reference"),
    ("put the cup to the right of", [(T, "cup"), (R, "to the right of")], "missing_reference"),
    ("put the cup right of the cup", [(T, "cup"), (R, "right of"), (F, "cup")], "target_is_reference"),
    ("put the cup right of the plate and the bowl", [(T, "cup"), (R, "right of"), (F, "plate"), (F, "bowl")],
     "not_understood"),
    ("tell me a joke", [], "not_understood"),
    ("", [], "empty_input"),
], ids=["unknown_object", "unknown_relation", "missing_target", "missing_reference_none",
        "missing_reference_one_of_two", "target_is_reference", "too_many_references", "not_understood", "empty"])
def test_error_codes(text, roles, code):
    out = cmd(text, *roles)
    assert isinstance(out, NluError) and out.error == code
    assert out.message.endswith((".", "?")) and len(out.message.split()) >= 4


def test_unknown_object_message_names_the_word_and_the_scene():
    out = cmd("put the big banana behind the plate", (T, "big banana"), (R, "behind"), (F, "plate"))
    assert out.message == ("I don't know an object called 'banana'. "
                           "I can see: cup, plate, milk, bowl, fork, spoon, cereal box.")


def test_unknown_relation_message_names_the_phrase():
    out = cmd("put the cup under the plate", (T, "cup"), (R, "under"), (F, "plate"))
    assert "'under'" in out.message and "right of" in out.message


@pytest.mark.parametrize("words,rid", [
    ("to the right of", "right_of"), ("on the right hand side of", "right_of"), ("a bit to the left of", "left_of"),
    ("rigth of", "right_of"), ("infront of", "in_front_of"), ("ontop of", "on_top_of"), ("closr to", "closer"),
    ("further away from", "farther"), ("far away from", "far_from"), ("opposite", "other_side"),
    ("in between", "between"), ("in the middle of", "between"), ("amid", "among"), ("next to", "close_to"),
    ("right next to", "close_to"), ("nowhere near", "far_from"), ("towards", "closer"),
])
def test_relation_phrases_ground_by_phrase_keyword_or_typo(words, rid):
    assert match_relation(words_of(words), LEX) == rid


def test_a_new_relation_phrase_is_not_taken_for_a_keyword_around_it():
    assert match_relation(words_of("right under"), LEX) is None


def test_relations_added_at_run_time_ground_by_their_phrase():
    registry = RelationRegistry()
    registry.add(RelationSpec("next_to", "next to"))
    lex = Lexicon.build(TEMPLATES, registry)
    assert match_relation(words_of("next to"), lex) == "next_to"
    assert match_relation(words_of("next to"), LEX) == "close_to"  # until a person redefines it


def test_relations_missing_from_the_registry_are_not_grounded():
    lex = Lexicon.build(TEMPLATES, RelationRegistry([s for s in RelationRegistry() if s.id != "behind"]))
    assert match_relation(words_of("behind"), lex) is None


def test_singulars_cover_the_english_plural_rules():
    assert "knife" in singulars("knives") and "box" in singulars("boxes") and "berry" in singulars("berries")
    assert singulars("glass") == {"glass"}


def test_edit_distance_counts_a_swap_as_one():
    assert edit_distance("behnid", "behind") == 1 and edit_distance("plate", "plate") == 0


def _full_edit_distance(a: str, b: str) -> int:
    """Optimal string alignment without any cut-off (the reference for the capped one)."""
    d = [[max(i, j) if 0 in (i, j) else 0 for j in range(len(b) + 1)] for i in range(len(a) + 1)]
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            d[i][j] = min(d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1]))
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                d[i][j] = min(d[i][j], d[i - 2][j - 2] + 1)
    return d[-1][-1]


@given(st.text("abc", max_size=9), st.text("abc", max_size=9), st.integers(0, 3))
def test_edit_distance_stopping_early_gives_the_capped_distance(a, b, limit):
    assert edit_distance(a, b, limit) == min(_full_edit_distance(a, b), limit + 1)


def test_find_objects_remembers_words_per_scene_with_the_same_matches():
    scene = SceneNames.from_objects(["cup", "plate", "cereal box"])
    words = words_of("put the cupp left of the cereal boxes")
    first = find_objects(words, scene, fuzzy=True)
    assert find_objects(words, scene, fuzzy=True) == first and [m.name for m in first] == ["cup", "cereal box"]
    assert scene == SceneNames.from_objects(["cup", "plate", "cereal box"])  # the memo is no part of the value


def test_find_objects_prefers_the_longest_name():
    scene = SceneNames.from_objects(["box", "cereal box"])
    assert [m.name for m in find_objects(words_of("the cereal box"), scene, fuzzy=False)] == ["cereal box"]
