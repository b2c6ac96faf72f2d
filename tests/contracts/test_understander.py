"""The Understander port (agent.core.ports): what the dialogue relies on, for the spaCy NLU and the regex double.

The dialogue's unit tests run on the double (tests/dialogue/doubles.py); these say that the
double and the real NLU agree on every outcome the dialogue branches on.
"""

from __future__ import annotations

from typing import Iterator

import pytest

from agent.core.outcomes import Cue, GroundedCommand, NluError, Request
from agent.core.ports import Understander
from agent.core.relations import RelationRegistry, RelationSpec
from tests.dialogue.doubles import RegexUnderstander, table_scene

OBJECTS = table_scene().names


@pytest.fixture(params=["spacy", "regex double"])
def understander(request: pytest.FixtureRequest) -> Iterator[Understander]:
    u: Understander = request.getfixturevalue("spacy_understander") if request.param == "spacy" else RegexUnderstander()
    u.setup()
    u.set_relations(RelationRegistry())
    yield u
    u.set_relations(RelationRegistry())  # the real one is shared by the session: leave it as it was


def test_a_command_is_grounded_to_target_relation_and_references(understander: Understander) -> None:
    assert understander.understand("put the cup right of the plate", OBJECTS) == GroundedCommand("cup", "right_of", ("plate",))


def test_a_command_with_two_references_keeps_their_order(understander: Understander) -> None:
    outcome = understander.understand("put the cup between the plate and the milk", OBJECTS)
    assert outcome == GroundedCommand("cup", "between", ("plate", "milk"))


def test_it_means_the_target_of_the_last_command(understander: Understander) -> None:
    outcome = understander.understand("put it right of the plate", OBJECTS, context_target="cup")
    assert outcome == GroundedCommand("cup", "right_of", ("plate",))


def test_the_cue_and_the_correction_are_told_apart(understander: Understander) -> None:
    assert understander.understand("put it here", OBJECTS) == Cue(False)
    assert understander.understand("no, put it here", OBJECTS) == Cue(True)


def test_an_object_not_on_the_table_is_an_unknown_object(understander: Understander) -> None:
    outcome = understander.understand("put the banana right of the plate", OBJECTS)
    assert isinstance(outcome, NluError) and outcome.error == "unknown_object" and "banana" in outcome.message


def test_a_relation_not_known_is_an_unknown_relation_naming_it(understander: Understander) -> None:
    outcome = understander.understand("put the cup under the plate", OBJECTS)
    assert isinstance(outcome, NluError) and outcome.error == "unknown_relation" and "under" in outcome.message


def test_a_relation_it_is_told_of_is_grounded_from_then_on(understander: Understander) -> None:
    relations = RelationRegistry()
    relations.add(RelationSpec("under", "under"))
    understander.set_relations(relations)
    assert understander.understand("put the cup under the plate", OBJECTS) == GroundedCommand("cup", "under", ("plate",))


def test_nonsense_is_answered_as_not_understood(understander: Understander) -> None:
    outcome = understander.understand("blorp zing", OBJECTS)
    assert isinstance(outcome, NluError) and outcome.error == "not_understood" and outcome.message


@pytest.mark.parametrize("text, request_kind", [
    ("hello", "greeting"), ("thanks", "thanks"), ("help", "help"), ("cancel", "cancel"), ("yes", "yes"), ("no", "no"),
    ("undo", "undo"), ("what do you know", "what_known"),
])
def test_a_request_without_arguments_is_named(understander: Understander, text: str, request_kind: str) -> None:
    assert understander.understand(text, OBJECTS) == Request(request_kind)


@pytest.mark.parametrize("text, expected", [
    ("what does 'right of' mean", Request("what_means", relation="right_of")),
    ("forget 'right of'", Request("forget", relation="right_of")),
    ("'next to' is a new relation", Request("new_relation", phrase="next to")),
    ("where is the cup", Request("where_is", target="cup")),
    ("is the cup right of the plate", Request("holds", relation="right_of", target="cup", references=("plate",))),
])
def test_a_request_carries_the_relation_objects_or_phrase_it_names(understander: Understander, text: str,
                                                                    expected: Request) -> None:
    assert understander.understand(text, OBJECTS) == expected
