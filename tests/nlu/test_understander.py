"""The whole language front end: trained NER + relation ruler + grounding + cue spotting."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agent.core.outcomes import Cue, GroundedCommand, NluError
from agent.core.ports import Understander
from agent.core.relations import RelationRegistry, RelationSpec
from nlu.templates import Templates
from nlu.understander import SpacyUnderstander

from .conftest import SCENE

TEMPLATES = Templates.load()


def _refs(rid: str) -> tuple[str, ...]:
    return {"between": ("fork", "spoon"), "among": ("fork", "spoon", "milk")}.get(rid, ("plate",))


def _said(refs: tuple[str, ...]) -> str:
    names = [f"the {r}" for r in refs]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


PHRASINGS = [(rid, p) for rid, r in sorted(TEMPLATES.relations.items()) for p in r.phrases]


def test_it_has_the_understander_ports_signatures():
    import inspect

    for name in ("setup", "understand"):
        port = inspect.signature(getattr(Understander, name))
        ours = inspect.signature(getattr(SpacyUnderstander, name))
        assert list(ours.parameters) == list(port.parameters)


def test_construction_loads_nothing():
    u = SpacyUnderstander()
    assert u._nlp is None


@pytest.mark.parametrize("rid,phrase", PHRASINGS, ids=[f"{r}:{p}" for r, p in PHRASINGS])
def test_every_phrasing_of_every_relation_is_understood(understander, rid, phrase):
    refs = _refs(rid)
    out = understander.understand(f"Put the cup {phrase} {_said(refs)}.", SCENE)
    assert out == GroundedCommand("cup", rid, refs, out.degree)  # "a bit closer" also says how much (degree)


@pytest.mark.parametrize("rid,phrase", PHRASINGS[::3], ids=[f"{r}:{p}" for r, p in PHRASINGS[::3]])
def test_every_relation_is_understood_with_the_relation_first(understander, rid, phrase):
    refs = _refs(rid)
    out = understander.understand(f"{phrase} {_said(refs)}, place the bowl", SCENE)
    assert out == GroundedCommand("bowl", rid, refs, out.degree)


def test_word_order_does_not_matter(understander):
    a = understander.understand("put the plate between the fork and the spoon", SCENE)
    b = understander.understand("Between the fork and the spoon, put the plate", SCENE)
    assert a == b == GroundedCommand("plate", "between", ("fork", "spoon"))


def test_asr_style_transcripts(understander):
    out = understander.understand("uh so um put the the cup uh to the left of the bowl", SCENE)
    assert out == GroundedCommand("cup", "left_of", ("bowl",))


def test_plural_typo_adjective_and_alias_forms(understander):
    out = understander.understand("place the small red mug behind the milk cartons", SCENE)
    assert out == GroundedCommand("cup", "behind", ("milk",))
    assert understander.understand("put the cupp rigth of the plaet", SCENE) == \
        GroundedCommand("cup", "right_of", ("plate",))


def test_objects_unknown_to_the_ner_are_grounded_when_in_the_scene(understander):
    out = understander.understand("put the teapot to the right of the stapler", ["teapot", "stapler", "cup"])
    assert out == GroundedCommand("teapot", "right_of", ("stapler",))


def test_multi_word_run_time_objects(understander):
    out = understander.understand("put the coffee maker behind the fruit basket", ["coffee maker", "fruit basket"])
    assert out == GroundedCommand("coffee maker", "behind", ("fruit basket",))


def test_it_means_the_previous_target(understander):
    out = understander.understand("now put it behind the milk", SCENE, context_target="cup")
    assert out == GroundedCommand("cup", "behind", ("milk",))


def test_it_without_a_previous_command_is_a_missing_target(understander):
    out = understander.understand("now put it behind the milk", SCENE)
    assert isinstance(out, NluError) and out.error == "missing_target"


@pytest.mark.parametrize("text,code", [
    ("", "empty_input"),
    ("  uh  ", "empty_input"),
    ("put the banana to the right of the plate", "unknown_object"),
    ("put the cup under the plate", "unknown_relation"),
    ("to the left of the bowl", "missing_target"),
    ("put the plate between the fork", "missing_reference"),
    ("put the cup to the right of the cup", "target_is_reference"),
    ("what's the weather like", "not_understood"),
])
def test_every_error_code_comes_with_a_sentence(understander, text, code):
    out = understander.understand(text, SCENE)
    assert isinstance(out, NluError) and out.error == code
    assert out.message[0].isupper() and out.message.endswith((".", "?"))


def test_unknown_object_sentence_lists_what_the_robot_sees(understander):
    out = understander.understand("put the banana to the right of the plate", ["cup", "plate", "milk"])
    assert out == NluError("unknown_object", "I don't know an object called 'banana'. I can see: cup, plate, milk.")


@pytest.mark.parametrize("text", ["put it here", "Place it here.", "here", "like this", "there you go", "done"])
def test_cues(understander, text):
    assert understander.understand(text, SCENE) == Cue(correction=False)


@pytest.mark.parametrize("text", ["No, put it here.", "no no here", "nope, like this", "not there, here"])
def test_corrections(understander, text):
    assert understander.understand(text, SCENE) == Cue(correction=True)


def test_a_command_mentioning_here_is_still_a_command(understander):
    out = understander.understand("put the cup here to the right of the plate", SCENE)
    assert out == GroundedCommand("cup", "right_of", ("plate",))


def test_relations_taught_at_run_time_are_recognised_without_retraining():
    registry = RelationRegistry()
    u = SpacyUnderstander(relations=registry)
    assert u.understand("put the cup next to the plate", SCENE) == GroundedCommand("cup", "close_to", ("plate",))
    registry.add(RelationSpec("next_to", "next to"))  # a word redefined on purpose takes the phrase over
    u.set_relations(registry)
    assert u.understand("put the cup next to the plate", SCENE) == GroundedCommand("cup", "next_to", ("plate",))
    registry.add(RelationSpec("kitty_corner", "kitty corner from"))
    u.set_relations(registry)
    assert u.understand("place the bowl kitty corner from the milk", SCENE) == \
        GroundedCommand("bowl", "kitty_corner", ("milk",))


def test_the_understander_hears_of_relations_only_through_set_relations():
    registry = RelationRegistry()
    u = SpacyUnderstander(relations=registry)
    registry.add(RelationSpec("under", "under"))
    assert u.understand("put the cup under the plate", SCENE).error == "unknown_relation"


def test_only_objects_in_the_scene_are_grounded(understander):
    out = understander.understand("put the cup to the right of the plate", ["cup", "bowl"])
    assert isinstance(out, NluError) and out.error == "unknown_object" and "'plate'" in out.message


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(max_size=80), objects=st.lists(st.text(max_size=12), max_size=5),
       context=st.none() | st.text(max_size=8))
def test_any_text_yields_one_of_the_three_kinds_and_never_raises(understander, text, objects, context):
    out = understander.understand(text, objects, context)
    assert isinstance(out, (GroundedCommand, Cue, NluError))
    if isinstance(out, GroundedCommand):
        assert out.target in objects and set(out.references) <= set(objects)
        assert out.target not in out.references


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(words=st.lists(st.sampled_from(["put", "the", "cup", "plate", "right", "of", "it", "here", "no", "between",
                                       "and", "fork", ",", "uh", "to", "left", "behind", "among", "milk", "bowl"]),
                      max_size=14))
def test_command_like_word_salad_never_raises(understander, words):
    out = understander.understand(" ".join(words), SCENE, "cup")
    assert out.kind in ("command", "cue", "request", "error")


def test_a_command_with_a_cue_word_and_a_new_relation_is_not_a_cue(understander):
    out = understander.understand("put the cup over there under the plate", SCENE)
    assert isinstance(out, NluError) and out.error == "unknown_relation"


def test_text_in_other_scripts_is_not_understood_rather_than_empty(understander):
    out = understander.understand("把杯子放在盘子右边", SCENE)
    assert isinstance(out, NluError) and out.error == "not_understood"


def test_names_with_accents_are_grounded(understander):
    out = understander.understand("put the crème brûlée to the left of the plate", ["crème brûlée", "plate"])
    assert out == GroundedCommand("crème brûlée", "left_of", ("plate",))


def test_two_targets_are_refused_one_at_a_time(understander):
    out = understander.understand("put the knife and the fork right of the plate", ["knife", "fork", "plate"])
    assert out == NluError("not_understood", "I can move only one object at a time. Which one first: the knife "
                                             "or the fork?")


def test_a_cue_with_a_relation_word_but_no_reference_is_a_cue(understander):
    assert understander.understand("put it back here", SCENE) == Cue(correction=False)


def test_a_correction_before_a_command_does_not_hide_it(understander):
    out = understander.understand("no, that's wrong. put it to the left of the plate", SCENE, context_target="cup")
    assert out == GroundedCommand("cup", "left_of", ("plate",))


def test_the_unknown_relation_is_quoted_as_said(understander):
    out = understander.understand("put the cup over there under the plate", SCENE)
    assert out.error == "unknown_relation" and "'under'" in out.message


def test_speech_recogniser_homophones_are_read_as_meant(understander):
    assert understander.understand("put the serial box rite of the bowl", SCENE) == \
        GroundedCommand("cereal box", "right_of", ("bowl",))
    assert understander.understand("no put it hear", SCENE) == Cue(correction=True)


def test_importing_nlu_does_not_import_spacy():
    import subprocess
    import sys

    code = "import sys, nlu; print('spacy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"
