"""Issue 30 in the state machine: a queue of tasks from one utterance, "put it back" and goodbye.

On the physics-free world and a regex understander (tests/dialogue/doubles.py), which here also
reads "A, then B" as two tasks; the conversation scripts 65-74 run the same flows end to end.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pytest

from agent.core.outcomes import GroundedCommand, Outcome, Request
from agent.dialogue.manager import DialogueManager, State
from agent.dialogue.replies import render
from agent.memory.long_term import LongTermMemory
from tests.dialogue.doubles import ListRecorder, RegexUnderstander, TableWorld

RIGHT, LEFT = "put the cup right of the plate", "put the milk left of the plate"
TWO = f"{RIGHT}, then {LEFT}"


class TasksUnderstander(RegexUnderstander):
    """The regex understander, plus "A, then B" as a queue and the two new requests."""

    def understand(self, text: str, objects: Sequence[str], context_target: str | None = None) -> Outcome:
        t = text.lower().strip(" .!?")
        if t in ("put it back", "bye", "quit"):
            return Request("put_back" if t == "put it back" else "goodbye")
        if ", then " not in t:
            return super().understand(text, objects, context_target)
        outcomes = [super(TasksUnderstander, self).understand(part, objects, context_target) for part in t.split(", then ")]
        first, *rest = outcomes
        if not all(isinstance(o, GroundedCommand) for o in outcomes):
            return next(o for o in outcomes if not isinstance(o, GroundedCommand))
        assert isinstance(first, GroundedCommand)
        return GroundedCommand(first.target, first.relation, first.references, then=tuple(rest))  # type: ignore[arg-type]


@pytest.fixture
def dialogue(world: TableWorld, memory: LongTermMemory, recorder: ListRecorder) -> DialogueManager:
    return DialogueManager(understander=TasksUnderstander(), world=world, memory=memory, recorder=recorder,
                           rng=np.random.default_rng(0))


def show(dialogue: DialogueManager, world: TableWorld, name: str, x: float, y: float) -> list[str]:
    world.move(name, x, y)
    return dialogue.respond("put it here")


def teach_both(dialogue: DialogueManager, world: TableWorld) -> None:
    dialogue.respond(RIGHT)
    show(dialogue, world, "cup", 0.25, 0.05)
    dialogue.respond(LEFT)
    show(dialogue, world, "milk", -0.25, 0.05)
    world.move("cup", -0.30, 0.15)
    world.move("milk", 0.30, 0.20)


UNDERSTOOD = render("tasks_understood", first="the cup to the right of the plate", rest="the milk to the left of the plate")


def test_the_robot_says_what_it_understood_and_does_the_tasks_in_order(dialogue, world) -> None:
    teach_both(dialogue, world)
    replies = dialogue.respond(TWO)
    assert replies == [UNDERSTOOD,
                       render("executing", target="cup", phrase="to the right of", references="the plate"), render("done"),
                       render("executing", target="milk", phrase="to the left of", references="the plate"), render("done")]
    assert [target for target, _ in world.executions[-2:]] == ["cup", "milk"]
    assert dialogue.current is State.DONE and dialogue.queue == []


def test_a_task_without_a_model_is_asked_for_and_the_next_waits(dialogue, world) -> None:
    replies = dialogue.respond(TWO)
    assert replies == [UNDERSTOOD, render("no_model", phrase="to the right of")]
    assert dialogue.current is State.WAIT_FOR_CUE and [c.target for c in dialogue.queue] == ["milk"]
    replies = show(dialogue, world, "cup", 0.25, 0.05)
    assert replies == [render("thanks", phrase="to the right of"), render("no_model", phrase="to the left of")]
    assert dialogue.pending is not None and dialogue.pending.command.target == "milk"
    assert show(dialogue, world, "milk", -0.25, 0.05) == [render("thanks", phrase="to the left of")]
    assert dialogue.current is State.IDLE


def test_each_task_of_a_queue_is_learned_with_the_utterance_that_asked_for_it(dialogue, world, memory) -> None:
    dialogue.respond(TWO)
    show(dialogue, world, "cup", 0.25, 0.05)
    show(dialogue, world, "milk", -0.25, 0.05)
    assert [d.command for d in memory.demonstrations("right_of") + memory.demonstrations("left_of")] == [TWO, TWO]


def test_cancel_drops_the_current_task_says_what_is_left_and_goes_on(dialogue, world, memory) -> None:
    dialogue.respond(TWO)
    replies = dialogue.respond("cancel")
    assert replies == [render("cancelled", target="cup"), render("tasks_left", tasks="the milk to the left of the plate"),
                       render("no_model", phrase="to the left of")]
    assert dialogue.current is State.WAIT_FOR_CUE and dialogue.pending is not None
    assert dialogue.pending.command.target == "milk"
    assert dialogue.respond("cancel") == [render("cancelled", target="milk")]
    assert dialogue.current is State.IDLE and memory.demonstrations("right_of") == []


def test_a_new_command_drops_the_rest_of_the_queue_and_says_so(dialogue, world) -> None:
    dialogue.respond(TWO)
    replies = dialogue.respond("put the cup left of the plate")
    assert render("dropped_queue", tasks="the milk to the left of the plate") in replies
    assert dialogue.queue == []


def test_undo_after_a_queue_takes_back_the_last_task_s_lesson(dialogue, world, memory) -> None:
    dialogue.respond(TWO)
    show(dialogue, world, "cup", 0.25, 0.05)
    show(dialogue, world, "milk", -0.25, 0.05)
    dialogue.respond("undo")
    assert len(memory.demonstrations("left_of")) == 0 and len(memory.demonstrations("right_of")) == 1


def test_a_heard_queue_is_read_back_whole_before_anything_moves(dialogue, world) -> None:
    teach_both(dialogue, world)
    done = len(world.executions)
    assert dialogue.respond(TWO, heard=True) == [render(
        "confirm_tasks", tasks="the cup to the right of the plate, then the milk to the left of the plate")]
    assert len(world.executions) == done
    replies = dialogue.respond("yes")
    assert replies[0] == UNDERSTOOD and replies.count(render("done")) == 2


def test_the_recording_shows_the_queue(dialogue, world, recorder) -> None:
    dialogue.respond(TWO)
    queue = [text for speaker, text in recorder.utterances if speaker == "queue"]
    assert queue == [render("queue_log", now="the cup to the right of the plate", rest="the milk to the left of the plate")]


# --- put it back ----------------------------------------------------------------------------------


def test_put_back_returns_the_target_to_where_it_stood_and_leaves_the_memory(dialogue, world, memory) -> None:
    teach_both(dialogue, world)
    dialogue.respond(RIGHT)
    assert np.allclose(world.scene.position("cup")[:2], [0.25, 0.05], atol=0.01)
    n = len(memory.demonstrations("right_of"))
    assert dialogue.respond("put it back") == [render("put_back_done", target="cup")]
    assert np.allclose(world.scene.position("cup")[:2], [-0.30, 0.15], atol=1e-6)
    assert len(memory.demonstrations("right_of")) == n and dialogue.current is State.IDLE
    assert dialogue.respond("put it back") == [render("put_back_nothing")]


def test_put_back_with_nothing_placed_by_the_robot_says_so(dialogue, world) -> None:
    dialogue.respond(RIGHT)
    show(dialogue, world, "cup", 0.25, 0.05)  # the person moved it, not the robot
    assert dialogue.respond("put it back") == [render("put_back_nothing")]
    assert world.executions == []


def test_put_back_refuses_a_spot_that_is_taken_now(dialogue, world) -> None:
    teach_both(dialogue, world)
    dialogue.respond(RIGHT)
    world.move("milk", -0.30, 0.15)
    (reply,) = dialogue.respond("put it back")
    assert reply == render("put_back_blocked", target="cup", why=render("put_back_collision", other="milk"))
    assert np.allclose(world.scene.position("cup")[:2], [0.25, 0.05], atol=0.01)


def test_put_back_of_a_queue_takes_back_the_last_placement_first(dialogue, world) -> None:
    teach_both(dialogue, world)
    dialogue.respond(TWO)
    dialogue.respond("put it back")
    assert np.allclose(world.scene.position("milk")[:2], [0.30, 0.20], atol=1e-6)
    assert not np.allclose(world.scene.position("cup")[:2], [-0.30, 0.15], atol=0.01)


# --- goodbye --------------------------------------------------------------------------------------


def test_goodbye_ends_the_chat(dialogue) -> None:
    assert dialogue.respond("bye") == [render("goodbye")]
    assert dialogue.ended


def test_goodbye_ends_the_chat_with_a_question_open_and_changes_nothing(dialogue, world, memory) -> None:
    dialogue.respond(RIGHT)
    show(dialogue, world, "cup", 0.25, 0.05)
    dialogue.respond("forget 'right of'")
    assert dialogue.current is State.CONFIRM
    assert dialogue.respond("quit") == [render("goodbye")]
    assert dialogue.ended and dialogue.question is None and len(memory.demonstrations("right_of")) == 1
