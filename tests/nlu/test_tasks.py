"""Several tasks in one utterance (issue 30): nlu/tasks.py through the real pipeline, and its pure rules."""

from __future__ import annotations

import pytest

from agent.core.outcomes import GroundedCommand, NluError
from nlu.tasks import Piece, Said, tasks_of
from nlu.understander import SpacyUnderstander

SCENE = ("cup", "plate", "fork", "knife", "spoon", "apple", "banana", "kettle", "tray", "tea", "milk")


def tasks(understander: SpacyUnderstander, text: str) -> list[tuple[str, str, tuple[str, ...]]]:
    outcome = understander.understand(text, SCENE)
    assert isinstance(outcome, GroundedCommand), outcome
    return [(t.target, t.relation, t.references) for t in outcome.tasks]


@pytest.mark.parametrize("text, expected", [
    ("put the cup left of the plate and the fork behind it",
     [("cup", "left_of", ("plate",)), ("fork", "behind", ("plate",))]),
    ("first put the apple on the plate, then the banana next to it",
     [("apple", "on_top_of", ("plate",)), ("banana", "close_to", ("plate",))]),
    ("move the spoon next to the cup, then the knife next to the spoon",
     [("spoon", "close_to", ("cup",)), ("knife", "close_to", ("spoon",))]),
    ("put the cup left of the plate and after that put the fork behind it",
     [("cup", "left_of", ("plate",)), ("fork", "behind", ("plate",))]),
    ("Put the tea right of the cup. Then put the milk left of the cup.",
     [("tea", "right_of", ("cup",)), ("milk", "left_of", ("cup",))]),
    ("put the knife right of the plate, the fork left of the plate and then the spoon in front of it",
     [("knife", "right_of", ("plate",)), ("fork", "left_of", ("plate",)), ("spoon", "in_front_of", ("plate",))]),
])
def test_several_tasks_are_a_queue_in_the_order_said(understander, text, expected) -> None:
    assert tasks(understander, text) == expected


def test_it_in_a_later_task_is_the_object_named_just_before(understander) -> None:
    assert tasks(understander, "put the spoon behind the kettle, then the knife in front of it")[1] == \
        ("knife", "in_front_of", ("kettle",))


def test_an_explicit_then_makes_two_tasks_of_one_target(understander) -> None:
    assert tasks(understander, "first put the cup on the tray, then put it left of the plate") == \
        [("cup", "on_top_of", ("tray",)), ("cup", "left_of", ("plate",))]


@pytest.mark.parametrize("text, expected", [
    ("Put the cup near the kettle. Hmm. Put the cup on the tray.", ("cup", "on_top_of", ("tray",))),
    ("put the cup left of the plate, no wait, right of the plate", ("cup", "right_of", ("plate",))),
    ("Don't put the fork near the knife. Put it far from the knife.", ("fork", "far_from", ("knife",))),
    ("put the cup between the fork and the knife", ("cup", "between", ("fork", "knife"))),
])
def test_a_later_instruction_for_the_same_target_or_a_restart_stays_one_task(understander, text, expected) -> None:
    assert tasks(understander, text) == [expected]


def test_two_relations_for_one_target_joined_by_and_are_asked_back(understander) -> None:
    outcome = understander.understand("put the cup left of the plate and right of the kettle", SCENE)
    assert isinstance(outcome, NluError) and outcome.error == "ambiguous_relation"


def test_a_task_that_fails_makes_the_whole_utterance_its_error_saying_which(understander) -> None:
    outcome = understander.understand("put the cup left of the plate and then put the mango behind it", SCENE)
    assert isinstance(outcome, NluError) and outcome.error == "unknown_object"
    assert outcome.message.startswith("In the second task ('put the mango behind it'): I don't know an object called 'mango'")


def test_next_to_is_a_relation_not_a_connector(understander) -> None:
    assert tasks(understander, "put the cup next to the plate and the fork next to the knife") == \
        [("cup", "close_to", ("plate",)), ("fork", "close_to", ("knife",))]


# --- the pure rules -------------------------------------------------------------------------------

def said(target: str, relation: str, ref: str, restart: bool = False, sequenced: bool = False) -> Said:
    return Said(GroundedCommand(target, relation, (ref,)), True, Piece("", restart, sequenced), target)


def in_task(ordinal: str, text: str, error: NluError) -> NluError:
    return NluError(error.error, f"{ordinal}: {error.message}")


def test_different_targets_make_a_queue() -> None:
    outcome = tasks_of([said("cup", "left_of", "plate"), said("fork", "behind", "plate")], in_task)
    assert isinstance(outcome, GroundedCommand) and [t.target for t in outcome.tasks] == ["cup", "fork"]


def test_a_restart_replaces_the_task_before_it_whatever_its_target() -> None:
    outcome = tasks_of([said("cup", "left_of", "plate"), said("fork", "behind", "plate", restart=True)], in_task)
    assert outcome == GroundedCommand("fork", "behind", ("plate",))


def test_the_same_target_sequenced_is_two_tasks_and_unsequenced_one() -> None:
    twice = [said("cup", "left_of", "plate"), said("cup", "behind", "plate", sequenced=True)]
    assert len(tasks_of(twice, in_task).tasks) == 2  # type: ignore[union-attr]  # a command, as asserted by len
    assert tasks_of([twice[0], said("cup", "behind", "plate")], in_task) == GroundedCommand("cup", "behind", ("plate",))


def test_an_error_among_tasks_is_the_answer_with_its_ordinal() -> None:
    wrong = Said(NluError("unknown_object", "no mango"), True, Piece("the mango behind it"), None)
    assert tasks_of([said("cup", "left_of", "plate"), wrong], in_task) == NluError("unknown_object", "second: no mango")


def test_a_clause_opened_by_or_offers_a_choice_and_is_no_task_of_its_own(understander):
    outcome = understander.understand("Put the can in front of the kettle, or maybe behind it.", SCENE + ("can",))
    assert isinstance(outcome, NluError) and outcome.error == "ambiguous_relation"
