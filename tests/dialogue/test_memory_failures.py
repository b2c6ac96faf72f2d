"""A memory that cannot store is answered in a sentence; a bug in storing is raised as a bug.

The dialogue catches only the failures the Memory port names (MemoryFileError: disk full, file
locked, closed or gone, read-only, changed by another session), so that a programming error is
never spoken as "I could not remember that".
"""

from __future__ import annotations

import numpy as np
import pytest

from agent.core.errors import MemoryFileError
from agent.core.world import Demonstration
from agent.dialogue.manager import DialogueManager, State
from agent.dialogue.replies import render
from agent.memory.long_term import LongTermMemory, RelationEntry
from tests.dialogue.doubles import RegexUnderstander, TableWorld

COMMAND = "put the cup right of the plate"


class FailingMemory(LongTermMemory):
    """The SQLite memory whose next stores raise `fail_with` (until it is set to None)."""

    def __init__(self, fail_with: BaseException | None) -> None:
        super().__init__(":memory:")
        self.fail_with = fail_with

    def add_taught(self, demo: Demonstration) -> tuple[Demonstration, RelationEntry]:
        if self.fail_with is not None:
            raise self.fail_with
        return super().add_taught(demo)


def shown(error: BaseException) -> tuple[DialogueManager, TableWorld, FailingMemory]:
    """A dialogue that asked to be shown the command, with the cup moved there: the cue is next."""
    world, memory = TableWorld(), FailingMemory(error)
    dialogue = DialogueManager(understander=RegexUnderstander(), world=world, memory=memory, rng=np.random.default_rng(0))
    dialogue.respond(COMMAND)
    world.move("cup", 0.25, 0.05)
    return dialogue, world, memory


def test_a_store_that_fails_is_answered_with_why_and_the_robot_keeps_waiting() -> None:
    error = MemoryFileError("memory.sqlite: cannot write the memory (database or disk is full)")
    dialogue, _, memory = shown(error)
    assert dialogue.respond("put it here") == [render("store_failed", reason=str(error))]
    assert dialogue.current is State.WAIT_FOR_CUE and dialogue.pending_task() is not None and len(memory) == 0


def test_the_demonstration_is_learned_once_the_store_works_again() -> None:
    dialogue, _, memory = shown(MemoryFileError("memory.sqlite: cannot write the memory (database is locked)"))
    dialogue.respond("put it here")
    memory.fail_with = None
    assert dialogue.respond("put it here") == [render("thanks", phrase="to the right of")]
    assert [d.id for d in memory.demonstrations()] == ["right_of-001"]


@pytest.mark.parametrize("bug", [TypeError("unsupported operand"), AssertionError("undo must remove the lesson"),
                                 ValueError("a demonstration with id 'right_of-001' is already in memory"), KeyError("cup")],
                         ids=lambda e: type(e).__name__)
def test_a_bug_in_storing_is_raised_not_spoken_and_the_dialogue_listens_again(bug: BaseException) -> None:
    dialogue, _, memory = shown(bug)
    with pytest.raises(type(bug)):
        dialogue.respond("put it here")
    assert dialogue.current is State.IDLE and len(memory) == 0
