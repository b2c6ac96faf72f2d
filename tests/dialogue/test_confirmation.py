"""A heard command is read back and waits for yes or no before anything moves (issue 13)."""

from __future__ import annotations

import numpy as np
import pytest

from agent.dialogue.manager import DialogueManager, State
from agent.dialogue.replies import render
from agent.memory.long_term import LongTermMemory
from tests.dialogue.doubles import RegexUnderstander, TableWorld

COMMAND = "put the cup right of the plate"
READ_BACK = render("confirm_command", target="cup", phrase="to the right of", references="the plate")


@pytest.fixture
def dialogue(world: TableWorld):
    with LongTermMemory(":memory:") as memory:
        yield DialogueManager(understander=RegexUnderstander(), world=world, memory=memory, rng=np.random.default_rng(0))


def taught(dialogue: DialogueManager, world: TableWorld) -> None:
    """One typed demonstration, so the robot would act on the command at once."""
    dialogue.respond(COMMAND)
    world.move("cup", 0.25, 0.05)
    dialogue.respond("put it here")
    world.move("cup", -0.3, 0.15)


def test_a_heard_command_is_read_back_and_nothing_moves(dialogue, world) -> None:
    taught(dialogue, world)
    assert dialogue.respond(COMMAND, heard=True) == [READ_BACK]
    assert dialogue.current is State.CONFIRM
    assert world.executions == []


def test_yes_carries_out_the_command_read_back(dialogue, world) -> None:
    taught(dialogue, world)
    dialogue.respond(COMMAND, heard=True)
    replies = dialogue.respond("yes", heard=True)
    assert replies[0] == render("executing", target="cup", phrase="to the right of", references="the plate")
    assert len(world.executions) == 1 and dialogue.current is State.DONE  # open to correction
    assert dialogue.last_grounding() == ("command", "right_of")


def test_no_cancels_it_and_nothing_moves(dialogue, world) -> None:
    taught(dialogue, world)
    dialogue.respond(COMMAND, heard=True)
    assert dialogue.respond("no", heard=True) == [render("confirm_cancelled")]
    assert world.executions == [] and dialogue.current is State.IDLE


def test_no_while_a_demonstration_is_awaited_goes_back_to_waiting_for_it(dialogue, world) -> None:
    dialogue.respond(COMMAND)  # no model: the robot asks to be shown
    dialogue.respond("put the cup left of the plate", heard=True)
    dialogue.respond("no")
    assert dialogue.current is State.WAIT_FOR_CUE


def test_anything_else_is_heard_as_a_new_utterance(dialogue, world) -> None:
    taught(dialogue, world)
    dialogue.respond(COMMAND, heard=True)
    assert dialogue.respond("put the cup left of the plate", heard=True) == [
        render("confirm_command", target="cup", phrase="to the left of", references="the plate")]
    assert dialogue.current is State.CONFIRM and world.executions == []


def test_a_typed_command_is_not_read_back(dialogue, world) -> None:
    taught(dialogue, world)
    assert dialogue.respond(COMMAND)[0] == render("executing", target="cup", phrase="to the right of", references="the plate")


def test_a_heard_cue_is_taken_as_it_is(dialogue, world) -> None:
    dialogue.respond(COMMAND)
    world.move("cup", 0.25, 0.05)
    assert dialogue.respond("here", heard=True) == [render("thanks", phrase="to the right of")]


RIGHT_OF = "to the right of"


def test_a_heard_undo_asks_before_it_forgets_a_demonstration(dialogue, world) -> None:
    taught(dialogue, world)
    assert dialogue.respond("undo", heard=True) == [render("undo_sure", phrase=RIGHT_OF)]
    assert dialogue.current is State.CONFIRM and len(dialogue.memory.demonstrations("right_of")) == 1


def test_yes_to_a_heard_undo_forgets_the_last_demonstration(dialogue, world) -> None:
    taught(dialogue, world)
    dialogue.respond("undo", heard=True)
    assert dialogue.respond("yes", heard=True) == [render("undone_all", phrase=RIGHT_OF)]
    assert dialogue.memory.demonstrations("right_of") == [] and dialogue.current is State.IDLE


def test_no_to_a_heard_undo_keeps_the_demonstration(dialogue, world) -> None:
    taught(dialogue, world)
    dialogue.respond("undo", heard=True)
    assert dialogue.respond("no", heard=True) == [render("undo_kept", phrase=RIGHT_OF)]
    assert len(dialogue.memory.demonstrations("right_of")) == 1


def test_a_heard_undo_of_a_demonstration_from_an_earlier_session_names_it(world) -> None:
    with LongTermMemory(":memory:") as memory:
        first = DialogueManager(understander=RegexUnderstander(), world=world, memory=memory, rng=np.random.default_rng(0))
        taught(first, world)
        later = DialogueManager(understander=RegexUnderstander(), world=world, memory=memory, rng=np.random.default_rng(0))
        assert later.respond("undo", heard=True) == [render("undo_sure", phrase=RIGHT_OF)]


def test_a_heard_undo_with_nothing_to_take_back_says_so_at_once(dialogue) -> None:
    assert dialogue.respond("undo", heard=True) == [render("nothing_to_undo")]
    assert dialogue.current is State.IDLE


def test_a_typed_undo_is_done_at_once(dialogue, world) -> None:
    taught(dialogue, world)
    assert dialogue.respond("undo") == [render("undone_all", phrase=RIGHT_OF)]
    assert dialogue.memory.demonstrations("right_of") == []


def test_a_heard_undo_of_a_forget_asks_before_bringing_the_relation_back(dialogue, world) -> None:
    taught(dialogue, world)
    dialogue.respond("forget 'right of'")
    dialogue.respond("yes")
    assert dialogue.respond("undo", heard=True) == [render("undo_sure_forget", phrase=RIGHT_OF)]
    assert dialogue.respond("no", heard=True) == [render("undo_kept_forgotten", phrase=RIGHT_OF)]
    assert dialogue.memory.demonstrations("right_of") == []


def test_a_heard_that_one_was_wrong_asks_before_it_forgets_the_demonstration(dialogue, world) -> None:
    taught(dialogue, world)
    asked = render("forget_some_sure", phrase=RIGHT_OF, ids="right_of-001")
    assert dialogue.respond("that one was wrong", heard=True) == [asked]
    assert dialogue.current is State.CONFIRM and len(dialogue.memory.demonstrations("right_of")) == 1
    assert dialogue.respond("no", heard=True) == [render("forget_some_kept", ids="right_of-001")]
    assert len(dialogue.memory.demonstrations("right_of")) == 1 and dialogue.current is State.IDLE
    dialogue.respond("that one was wrong", heard=True)
    assert dialogue.respond("yes", heard=True) == [render("forgot_just_given_none", phrase=RIGHT_OF, ids="right_of-001")]
    assert dialogue.memory.demonstrations("right_of") == []
