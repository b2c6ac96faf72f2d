"""The state machine's flows (paper §3.4, §4.4), on a physics-free world and a regex understander.

The real memory and model are used; the world and NLU are small doubles (tests/dialogue/doubles.py)
so each flow is checked in milliseconds. test_conversations.py runs the same flows end to end.
"""

from __future__ import annotations

import numpy as np
import pytest

from agent.dialogue.manager import LISTENING, TRANSITIONS, DialogueManager, State, mermaid
from agent.memory.long_term import LongTermMemory
from agent.model.learning import learner_config
from agent.dialogue.replies import render
from tests.dialogue.doubles import ListRecorder, RegexUnderstander, TableWorld

COMMAND = "put the cup right of the plate"


@pytest.fixture
def dialogue(world: TableWorld, memory: LongTermMemory, recorder: ListRecorder) -> DialogueManager:
    return DialogueManager(understander=RegexUnderstander(), world=world, memory=memory, recorder=recorder,
                           rng=np.random.default_rng(0))


def teach(dialogue: DialogueManager, world: TableWorld, x: float = 0.25, y: float = 0.05) -> list[str]:
    dialogue.respond(COMMAND)
    world.move("cup", x, y)
    return dialogue.respond("put it here")


# --- the five flows ------------------------------------------------------------------------------


def test_a_command_without_a_model_asks_to_be_shown(dialogue: DialogueManager) -> None:
    assert dialogue.respond(COMMAND) == [render("no_model", phrase="to the right of")]
    assert dialogue.current is State.WAIT_FOR_CUE


def test_a_command_whose_candidates_are_all_infeasible_asks_to_be_shown(dialogue, world) -> None:
    teach(dialogue, world)
    world.blocked = True
    (reply,) = dialogue.respond(COMMAND)
    assert reply.startswith("Sorry, I cannot do it with my current knowledge: every place I considered collides with the ")
    assert dialogue.current is State.WAIT_FOR_CUE


def test_a_command_with_a_feasible_candidate_is_executed(dialogue, world) -> None:
    teach(dialogue, world, 0.25, 0.05)
    world.move("cup", -0.3, 0.15)
    replies = dialogue.respond(COMMAND)
    assert replies == [render("executing", target="cup", phrase="to the right of", references="the plate"), render("done")]
    assert dialogue.current is State.DONE
    assert np.allclose(world.scene.position("cup")[:2], [0.25, 0.05], atol=0.01)


def test_a_demonstration_is_stored_with_the_scene_at_command_time(dialogue, world, memory) -> None:
    before = world.scene
    assert teach(dialogue, world, 0.25, 0.05) == [render("thanks", phrase="to the right of")]
    (demo,) = memory.demonstrations("right_of")
    assert demo.id == "right_of-001" and demo.command == COMMAND
    assert [o.position for o in demo.scene] == [o.position for o in before]
    assert demo.target == "cup" and demo.references == ("plate",)
    assert np.allclose(demo.target_final_position, [0.25, 0.05, 0.05])
    assert memory.entry("right_of").n_demonstrations == 1
    assert dialogue.current is State.IDLE


def test_a_correction_after_execution_takes_the_same_update_path(dialogue, world, memory) -> None:
    teach(dialogue, world, 0.25, 0.05)
    dialogue.respond(COMMAND)
    world.move("cup", 0.30, -0.10)
    assert dialogue.respond("no, put it here") == [render("thanks", phrase="to the right of")]
    second = memory.demonstrations("right_of")[1]
    assert np.allclose(second.target_final_position[:2], [0.30, -0.10])
    assert second.scene.get("cup").position == pytest.approx((0.25, 0.05, 0.05))  # where the command found it


# --- cues that cannot be learned -------------------------------------------------------------------


def test_a_cue_when_nothing_moved_asks_again(dialogue, memory) -> None:
    dialogue.respond(COMMAND)
    assert dialogue.respond("put it here") == [render("nothing_moved", target="cup")]
    assert dialogue.current is State.WAIT_FOR_CUE and len(memory) == 0


def test_a_demonstration_that_cannot_be_stored_is_answered_and_the_robot_keeps_waiting(dialogue, world, memory) -> None:
    dialogue.respond(COMMAND)
    world.move("cup", 0.25, 0.05)
    memory.close()  # the memory file is gone from under the robot
    (reply,) = dialogue.respond("put it here")
    assert reply.startswith("Sorry, I could not remember that demonstration")
    assert dialogue.current is State.WAIT_FOR_CUE


def test_a_demonstration_with_the_wrong_object_is_not_learned(dialogue, world, memory) -> None:
    dialogue.respond(COMMAND)
    world.move("milk", 0.2, -0.2)
    assert dialogue.respond("put it here") == [render("wrong_object", moved="the milk", target="cup")]
    assert dialogue.current is State.WAIT_FOR_CUE and len(memory) == 0
    world.move("cup", 0.25, 0.05)
    assert dialogue.respond("put it here") == [render("thanks", phrase="to the right of")]


def test_a_cue_with_no_task_pending_says_so(dialogue) -> None:
    assert dialogue.respond("put it here") == [render("no_task")]
    assert dialogue.current is State.IDLE


def test_a_second_cue_after_thanks_has_no_task(dialogue, world) -> None:
    teach(dialogue, world)
    assert dialogue.respond("put it here") == [render("no_task")]


def test_a_new_command_while_waiting_drops_the_pending_one(dialogue, world) -> None:
    dialogue.respond(COMMAND)
    replies = dialogue.respond("put the milk left of the plate")
    assert replies == [render("dropped_pending", target="cup", phrase="to the right of", references="the plate"),
                       render("no_model", phrase="to the left of")]
    world.move("milk", -0.25, 0.05)
    assert dialogue.respond("put it here") == [render("thanks", phrase="to the left of")]


# --- errors and context ----------------------------------------------------------------------------


@pytest.mark.parametrize("waiting", [False, True], ids=["idle", "waiting"])
def test_an_nlu_error_is_answered_with_its_sentence_and_the_state_is_kept(dialogue, waiting: bool) -> None:
    if waiting:
        dialogue.respond(COMMAND)
    before = dialogue.current
    assert dialogue.respond("put the banana right of the plate") == ["I don't know an object called 'banana'."]
    assert dialogue.current is before


def test_it_refers_to_the_previous_commands_target(dialogue, world) -> None:
    teach(dialogue, world)
    dialogue.respond("put it left of the milk")
    assert dialogue.understander.calls[-1][2] == "cup"
    assert dialogue.pending is not None and dialogue.pending.command.target == "cup"


def test_an_execution_failure_asks_to_be_shown(dialogue, world) -> None:
    teach(dialogue, world)
    world.fail_execution = "unreachable"
    replies = dialogue.respond(COMMAND)
    assert replies[-1] == render("execution_failed", target="cup", failure=render("failure_unreachable"))
    assert dialogue.current is State.WAIT_FOR_CUE


# --- what it knows ---------------------------------------------------------------------------------


def test_what_do_you_know_lists_learned_relations(dialogue, world) -> None:
    assert dialogue.respond("what do you know?") == [render("knows_nothing")]
    teach(dialogue, world)
    (reply,) = dialogue.respond("what do you know?")
    assert reply == "I have learned 1 relation: 'to the right of' (1 demonstration)."


def test_what_a_relation_means_is_summarised(dialogue, world) -> None:
    assert dialogue.respond("what does 'right of' mean?") == [render("meaning_unknown", phrase="to the right of")]
    teach(dialogue, world, 0.25, 0.05)
    (reply,) = dialogue.respond("what does 'right of' mean?")
    assert reply.startswith("'to the right of': I learned it from 1 demonstration. I usually put the object about 25 cm")
    assert "to its right" in reply


def test_a_question_about_an_unknown_relation_is_answered_with_the_nlus_sentence_and_how_to_teach_it(dialogue) -> None:
    assert dialogue.respond("what does 'zorp' mean?") == ["I don't know the relation 'zorp'.", render("new_relation_hint")]


def test_undo_forgets_exactly_the_last_demonstration(dialogue, world, memory) -> None:
    teach(dialogue, world, 0.25, 0.05)
    teach(dialogue, world, 0.28, 0.00)
    assert dialogue.respond("forget the last demonstration") == [
        render("undone", phrase="to the right of", demonstrations="1 demonstration")]
    assert [d.id for d in memory.demonstrations()] == ["right_of-001"]
    assert dialogue.respond("undo") == [render("undone_all", phrase="to the right of")]
    assert dialogue.respond("undo") == [render("nothing_to_undo")]


def test_forget_a_relation_asks_first_and_forgets_on_yes(dialogue, world, memory) -> None:
    teach(dialogue, world)
    fields = {"phrase": "to the right of", "demonstrations": "1 demonstration"}
    assert dialogue.respond("forget 'right of'") == [render("forget_sure", **fields)]
    assert dialogue.current is State.CONFIRM and memory.model("right_of") is not None
    assert dialogue.respond("yes") == [render("forgotten", **fields)]
    assert memory.model("right_of") is None and dialogue.current is State.IDLE
    assert dialogue.respond("forget 'right of'") == [render("nothing_to_forget", phrase="to the right of")]


def test_meta_questions_keep_the_pending_task(dialogue, world) -> None:
    dialogue.respond(COMMAND)
    dialogue.respond("what do you know?")
    assert dialogue.current is State.WAIT_FOR_CUE
    world.move("cup", 0.25, 0.05)
    assert dialogue.respond("put it here") == [render("thanks", phrase="to the right of")]


# --- recording hooks and the table itself ------------------------------------------------------------


def test_every_state_change_utterance_plan_and_update_is_recorded(dialogue, world, recorder) -> None:
    teach(dialogue, world)
    assert recorder.states[:5] == [("idle", "understand", "hear"), ("understand", "command", "grounded"),
                                   ("command", "plan", "stored"), ("plan", "query", "planned"),
                                   ("query", "wait_for_cue", "asked")]
    assert recorder.states[-1] == ("thank", "idle", "thanked")
    assert recorder.utterances[0] == ("person", COMMAND)
    assert recorder.utterances[1] == ("robot", render("no_model", phrase="to the right of"))
    assert len(recorder.plans) == 1 and recorder.models[0].relation == "right_of"
    assert recorder.models[0].demonstrations == 1 and recorder.models[0].where == "as taught for plate"


def test_the_reply_callback_hears_each_sentence_as_it_is_said(world, memory) -> None:
    heard: list[str] = []
    d = DialogueManager(understander=RegexUnderstander(), world=world, memory=memory, on_say=heard.append)
    assert d.respond(COMMAND) == heard


def test_the_transition_table_names_only_known_states_and_conditions() -> None:
    states = {s.value for s in State}
    for t in TRANSITIONS:
        sources = t["source"] if isinstance(t["source"], list) else [t["source"]]
        assert set(sources) | {t["dest"]} <= states
        conditions = t.get("conditions", [])
        for c in [conditions] if isinstance(conditions, str) else conditions:
            assert callable(getattr(DialogueManager, c))


def test_every_state_but_the_listening_ones_moves_on_by_itself() -> None:
    sources = {s for t in TRANSITIONS for s in (t["source"] if isinstance(t["source"], list) else [t["source"]])}
    assert sources == {s.value for s in State}
    hear = [t for t in TRANSITIONS if t["trigger"] == "hear"]
    assert {s for t in hear for s in t["source"]} == {s.value for s in LISTENING}


def test_the_diagram_shows_every_transition() -> None:
    text = mermaid()
    for t in TRANSITIONS:
        sources = t["source"] if isinstance(t["source"], list) else [t["source"]]
        for s in sources:
            assert f"{s} --> {t['dest']}: {t['trigger']}" in text


def test_the_dialogue_imports_no_adapter_library() -> None:
    """architecture.md: the dialogue talks to the world, NLU and recorder only through the ports."""
    import subprocess
    import sys

    code = ("import sys, agent.dialogue.manager; "
            "print([m for m in ('nlu', 'sim', 'spacy', 'pybullet', 'rerun') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_every_trigger_is_declared_on_the_manager() -> None:
    for t in TRANSITIONS:
        assert callable(getattr(DialogueManager, t["trigger"]))


@pytest.mark.parametrize("utterance, reply", [
    ("'' is a new relation", render("relation_name_empty")),
    ("'???' is a new relation", render("relation_name_empty")),
    ("'cup' is a new relation", render("relation_name_is_object", phrase="cup")),
    ("'milk carton' is a new relation", render("relation_name_is_object", phrase="milk carton")),
    (f"'{'x' * 300}' is a new relation", render("relation_name_too_long")),
    ("'put' is a new relation", render("relation_name_unfit", phrase="put")),
    ("'move over' is a new relation", render("relation_name_unfit", phrase="move over")),
    ("'the' is a new relation", render("relation_name_unfit", phrase="the")),
    ("'uh of' is a new relation", render("relation_name_unfit", phrase="uh of")),
])
def test_a_new_relation_name_that_is_empty_an_object_a_verb_or_too_long_is_refused_and_not_stored(
        dialogue, memory, utterance: str, reply: str) -> None:
    before = list(memory.relations.ids)
    assert dialogue.respond(utterance) == [reply]
    assert list(memory.relations.ids) == before
    assert dialogue.state == State.IDLE.value


def test_a_relation_name_with_a_preposition_and_a_content_word_is_accepted(dialogue, memory) -> None:
    assert dialogue.respond("'in' is a new relation")[0].startswith("OK, 'in' is new to me.")
    assert "in" in memory.relations


def test_an_untypical_plan_says_why_and_asks_to_be_shown(world) -> None:
    """Taught tightly right of the plate, with the milk standing there: free places exist, none typical."""
    with LongTermMemory(":memory:", config=learner_config("default")) as memory:
        dialogue = DialogueManager(understander=RegexUnderstander(), world=world, memory=memory,
                                   recorder=ListRecorder(), rng=np.random.default_rng(0))
        for x, y in ((0.25, 0.05), (0.26, 0.05), (0.25, 0.06), (0.255, 0.055)):
            dialogue.respond(COMMAND)
            world.move("cup", x, y)
            dialogue.respond("no, put it here")
            world.move("cup", -0.3, 0.15)
        world.move("milk", 0.25, 0.05)
        executed = len(world.executions)
        assert dialogue.respond(COMMAND) == [
            "I found places I can reach, but none I would call to the right of the plate by what you showed me: "
            "the places that look like it collide with the milk. Can you show me?"]
        assert dialogue.current is State.WAIT_FOR_CUE and len(world.executions) == executed


def test_cancel_drops_the_pending_task(dialogue, world, memory) -> None:
    dialogue.respond(COMMAND)
    assert dialogue.respond("never mind") == [render("cancelled", target="cup", phrase="to the right of",
                                                     references="the plate")]
    assert dialogue.current is State.IDLE and dialogue.pending is None
    world.move("cup", 0.25, 0.05)
    assert dialogue.respond("put it here") == [render("no_task")]
    assert len(memory) == 0


def test_undo_after_forget_brings_the_relation_back_not_another_demonstration(dialogue, world, memory) -> None:
    teach(dialogue, world)
    dialogue.respond("put the milk behind the plate")
    world.move("milk", 0.0, 0.25)
    dialogue.respond("put it here")
    dialogue.respond("forget 'right of'")
    dialogue.respond("yes")
    assert {d.relation for d in memory.demonstrations()} == {"behind"}
    assert dialogue.respond("undo") == [render("unforgotten", phrase="to the right of", demonstrations="1 demonstration")]
    assert sorted(d.id for d in memory.demonstrations()) == ["behind-001", "right_of-001"]
