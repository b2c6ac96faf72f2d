"""Requests (formats.md kind "request"): what a person says that is not a placing command."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli import main
from agent.core.outcomes import REQUESTS, Cue, GroundedCommand, NluError, Request
from agent.core.paths import templates_dir
from nlu.requests import RequestGrammar

from .conftest import SCENE

SAID = [
    ("hello", Request("greeting")),
    ("Hi there, robot!", Request("greeting")),
    ("thanks", Request("thanks")),
    ("Thank you very much!", Request("thanks")),
    ("help", Request("help")),
    ("what can you do?", Request("help")),
    ("never mind", Request("cancel")),
    ("Stop!", Request("cancel")),
    ("forget it", Request("cancel")),
    ("yes", Request("yes")),
    ("yeah sure", Request("yes")),
    ("no", Request("no")),
    ("nope", Request("no")),
    ("what do you know?", Request("what_known")),
    ("What have you learned so far?", Request("what_known")),
    ("what does left of mean?", Request("what_means", relation="left_of")),
    ("What does “in front of” mean?", Request("what_means", relation="in_front_of")),
    ("is the milk behind the bowl?", Request("holds", relation="behind", target="milk", references=("bowl",))),
    ("Is the cup between the fork and the spoon?",
     Request("holds", relation="between", target="cup", references=("fork", "spoon"))),
    ("where is the spoon?", Request("where_is", target="spoon")),
    ("where's the box", Request("where_is", target="cereal box")),
    ("undo", Request("undo")),
    ("undo the last demonstration please", Request("undo")),
    ("forget 'left of'", Request("forget", relation="left_of")),
    ("Forget the last demonstration.", Request("forget")),
    ("That one was wrong.", Request("forget", count=1)),
    ("No, that was wrong.", Request("forget", count=1)),
    ("I made a mistake", Request("forget", count=1)),
    ("that's wrong", Request("no")),
    ("forget the last two demonstrations of left of", Request("forget", relation="left_of", count=2)),
    ("Forget the last 3 demonstrations of 'right of'.", Request("forget", relation="right_of", count=3)),
    ("forget the last demonstration of behind", Request("forget", relation="behind", count=1)),
    ("Yeah.", Request("yes")),
    ("stop stop stop", Request("cancel")),
    ("Oh, never mind, cancel it.", Request("cancel")),
    ("'Kitty-corner from' is a new relation", Request("new_relation", phrase="kitty-corner from")),
    ("please forget what far from means", Request("forget", relation="far_from")),
    ("'next to' is a new relation", Request("new_relation", phrase="next to")),
    ("'amid' is a new relation with two objects", Request("new_relation", phrase="amid", reference_count=2)),
    ("'next to' is like 'close to'", Request("new_relation", phrase="next to", relation="close_to")),
    ("beside is just like close to", Request("new_relation", phrase="beside", relation="close_to")),
    ("put it back", Request("put_back")),
    ("Put the cup back where it was.", Request("put_back")),
    ("bye", Request("goodbye")),
    ("Goodbye, robot!", Request("goodbye")),
    ("where would you put the milk behind the bowl?", Request("where_would", relation="behind", target="milk",
                                                           references=("bowl",))),
    ("How would you place the cup between the fork and the spoon?",
     Request("where_would", relation="between", target="cup", references=("fork", "spoon"))),
]


def test_every_request_of_formats_md_has_an_example_here():
    assert {r.request for _, r in SAID} == set(REQUESTS)


@pytest.mark.parametrize("text,expected", SAID, ids=[t for t, _ in SAID])
def test_a_request_is_understood_with_its_arguments(understander, text, expected):
    assert understander.understand(text, list(SCENE)) == expected


def test_a_likeness_that_names_no_relation_is_no_new_relation(understander):
    out = understander.understand("the cup is like a mug", list(SCENE))
    assert not (isinstance(out, Request) and out.request == "new_relation")


def test_a_request_about_it_means_the_previous_target(understander):
    assert understander.understand("is it left of the plate?", list(SCENE), context_target="cup") == \
        Request("holds", relation="left_of", target="cup", references=("plate",))
    assert understander.understand("where is it?", list(SCENE), context_target="milk") == \
        Request("where_is", target="milk")


def test_asking_about_an_unknown_relation_is_an_unknown_relation(understander):
    out = understander.understand("what does diagonal to mean?", list(SCENE))
    assert isinstance(out, NluError) and out.error == "unknown_relation" and "diagonal to" in out.message


def test_asking_where_an_unknown_object_is_names_it(understander):
    out = understander.understand("where is the banana?", list(SCENE))
    assert isinstance(out, NluError) and out.error == "unknown_object" and "banana" in out.message


def test_a_question_that_is_no_placement_falls_back_to_the_ordinary_reading(understander):
    assert isinstance(understander.understand("is it raining?", list(SCENE)), NluError)


def test_commands_and_cues_are_not_requests(understander):
    assert isinstance(understander.understand("no, put it here", list(SCENE)), Cue)
    assert isinstance(understander.understand("put the cup left of the plate, thanks", list(SCENE)), GroundedCommand)


def test_a_request_name_outside_formats_md_is_refused(tmp_path: Path):
    bad = tmp_path / "requests.toml"
    bad.write_text('[requests.dance]\npatterns = ["dance"]\n', encoding="utf-8")
    with pytest.raises(ValueError, match="dance"):
        RequestGrammar.load(bad)


def test_the_shipped_grammar_knows_only_formats_md_requests():
    grammar = RequestGrammar.load(templates_dir() / "requests.toml")
    assert {name for name, _ in grammar.patterns} == set(REQUESTS)


def test_parse_jsonl_prints_requests_in_the_formats_md_shape(tmp_path: Path, capsys):
    lines = [
        {"id": "r1", "text": "what does left of mean?", "objects": list(SCENE)},
        {"id": "r2", "text": "is the milk behind the bowl?", "objects": list(SCENE)},
        {"id": "r3", "text": "where is the spoon?", "objects": list(SCENE)},
        {"id": "r4", "text": "hello", "objects": list(SCENE)},
    ]
    path = tmp_path / "in.jsonl"
    path.write_text("\n".join(json.dumps(r) for r in lines) + "\n", encoding="utf-8")
    assert main(["parse", "--jsonl", str(path)]) == 0
    assert [json.loads(line) for line in capsys.readouterr().out.splitlines()] == [
        {"id": "r1", "kind": "request", "request": "what_means", "relation": "left_of"},
        {"id": "r2", "kind": "request", "request": "holds", "target": "milk", "relation": "behind", "references": ["bowl"]},
        {"id": "r3", "kind": "request", "request": "where_is", "target": "spoon"},
        {"id": "r4", "kind": "request", "request": "greeting"},
    ]


@pytest.mark.parametrize("text", ["what is the meaning of life?", "tell me about yourself", "do you know a joke?",
                                  "explain quantum physics"])
def test_a_question_about_no_relation_is_not_understood_rather_than_answered_with_the_relations(understander, text):
    out = understander.understand(text, list(SCENE))
    assert isinstance(out, NluError) and out.error == "not_understood" and "I know" not in out.message


@pytest.mark.parametrize("text, phrase", [("what does 'zorp' mean?", "zorp"), ("what does kitty-corner from mean?",
                                                                              "kitty-corner from")])
def test_a_quoted_or_relation_like_phrase_asked_about_is_an_unknown_relation(understander, text, phrase):
    out = understander.understand(text, list(SCENE))
    assert isinstance(out, NluError) and out.error == "unknown_relation" and f"'{phrase}'" in out.message


@pytest.mark.parametrize("text, word", [("what does zorp mean?", "zorp"), ("forget zorp", "zorp"),
                                        ("what does kitty-corner mean?", "kitty-corner")])
def test_one_unknown_word_asked_about_is_an_unknown_relation(understander, text, word):
    """A newcomer asks about a word as it is, without quotes: the robot says it does not know it."""
    out = understander.understand(text, list(SCENE))
    assert isinstance(out, NluError) and out.error == "unknown_relation" and f"'{word}'" in out.message


def test_a_word_pointing_back_is_no_term_asked_about(understander):
    out = understander.understand("what does that mean?", list(SCENE))
    assert isinstance(out, NluError) and out.error == "not_understood"


@pytest.mark.parametrize("text", ["where would you put the cup?", "where would you put it?",
                                  "where would you put the cup left of the plate and the spoon right of it?"])
def test_where_would_you_put_is_never_a_command_even_when_it_names_no_one_placement(understander, text):
    out = understander.understand(text, list(SCENE), context_target="cup")
    assert isinstance(out, NluError), out


@pytest.mark.parametrize("text,relation", [("where'd you put the mug if I wanted it behind the bowl?", "behind"),
                                           ("so, where wuold you put the cup beside the plate?", "close_to"),
                                           ("how would you arrange the cup on the other side of the bowl?", "other_side"),
                                           ("what would you do if I told you to put the cup left of the plate?", "left_of")])
def test_a_where_would_frame_anywhere_asks_about_the_command_the_rest_makes(understander, text, relation):
    out = understander.understand(text, list(SCENE) + ["mug"])
    assert isinstance(out, Request) and out.request == "where_would" and out.relation == relation, out


def test_how_do_you_do_is_still_a_greeting(understander):
    assert understander.understand("how do you do?", list(SCENE)) == Request("greeting")


def test_where_you_would_put_it_is_asked_not_where_it_is(understander):
    assert understander.understand("Could you show me where you would put the cup right of the plate?", list(SCENE)) == \
        Request("where_would", relation="right_of", target="cup", references=("plate",))


def test_a_command_said_as_a_question_stays_a_command(understander):
    out = understander.understand("would you put the cup to the right of the plate?", list(SCENE))
    assert isinstance(out, GroundedCommand) and out.relation == "right_of"


def test_where_would_is_read_by_its_frame_not_by_the_kind_classifier():
    from nlu.kinds import FRAMED, KINDS

    assert "where_would" in FRAMED and "where_would" not in KINDS


@pytest.mark.parametrize("text", ["tell me where you'd put the cup right of the plate",
                                  "where'd you put the cup right of the plate?"])
def test_where_you_would_put_said_with_a_contraction_is_asked_not_a_command(understander, text):
    assert understander.understand(text, list(SCENE)) == \
        Request("where_would", relation="right_of", target="cup", references=("plate",))


def test_where_did_you_put_it_contracted_still_asks_where_it_is(understander):
    out = understander.understand("where'd you put the cup?", list(SCENE))
    assert isinstance(out, Request) and out.request == "where_is" and out.target == "cup"


def test_where_would_keeps_the_small_degree_the_command_inside_it_has(understander):
    assert understander.understand("where would you put the cup a little farther from the plate?", list(SCENE)) == \
        Request("where_would", relation="farther", target="cup", references=("plate",), degree="small")


@pytest.mark.parametrize("text", ["where would you put the cup left of the plate, then the spoon behind the bowl?",
                                  "where would you put the cup left of the plate and the spoon right of it?"])
def test_where_would_about_two_tasks_says_it_answers_for_one_thing_not_which_relation(understander, text):
    out = understander.understand(text, list(SCENE))
    assert isinstance(out, NluError) and out.error == "not_understood"
    assert "where I would put one thing" in out.message and "Should I put" not in out.message
