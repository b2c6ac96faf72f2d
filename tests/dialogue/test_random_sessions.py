"""Random teaching sessions on the real stack (spaCy NLU, pybullet world, SQLite memory).

Hypothesis drives the dialogue with random sequences of utterances and world actions (moves,
drags off the table, cues, undo, forget, yes/no, cancel) and checks after every step: no
exception, exactly one reply per utterance and none to a world action, the memory holds
exactly the demonstrations the robot thanked for and has not taken back, and no stored
demonstration is invalid.

A reply is one robot turn: what `respond` returns and `on_say` hears between the utterance and
listening again. A turn may have several sentences ("OK, I will put ..." then "Done."; an answer
then a reminder of the task it waits for), each said once and none blank. Generation is
derandomized, so every run tries the same sessions.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agent.dialogue.manager import DialogueManager
from agent.dialogue.replies import render
from agent.dialogue.validity import demonstration_problem
from agent.memory.long_term import LongTermMemory
from tests.dialogue.conftest import SCRIPTS

UTTERANCES = [
    "put the cup to the right of the plate", "put the milk behind the bowl", "put the cup on top of the plate",
    "put it here", "no, put it here", "undo", "forget 'right of'", "forget 'behind'", "yes", "no", "cancel",
    "never mind", "hello", "what do you know?", "is the cup to the right of the plate?", "where is the milk?",
    "'under' is a new relation", "put the cup next to the plate", "blah blah",
]
OBJECTS = ["cup", "milk", "plate", "bowl"]

say = st.tuples(st.just("say"), st.sampled_from(UTTERANCES))
move = st.tuples(st.just("move"), st.sampled_from(OBJECTS), st.floats(-0.4, 0.4), st.floats(-0.25, 0.25))
drag = st.tuples(st.just("drag"), st.sampled_from(OBJECTS), st.sampled_from([0.9, -0.9]), st.just(0.0))
steps = st.lists(st.one_of(say, say, move, drag), min_size=1, max_size=14)


@pytest.fixture(scope="module")
def world():
    from sim import PybulletWorld, load_scene

    w = PybulletWorld()
    w.setup()
    yield w, load_scene(str(SCRIPTS / "scene.json"))
    w.shutdown()


ACKNOWLEDGEMENTS = (
    ("learned", render("thanks", phrase="")[:20]), ("undone", "OK, I forgot the last demonstration"),
    ("forgotten", "OK, I forgot everything"), ("restored", "OK, I remember"),
)
"""How the robot's sentence opens when the memory changed: a demonstration stored, undone, a relation forgotten, restored."""


def _ids(memory: LongTermMemory) -> set[str]:
    return {d.id for d in memory.demonstrations()}


@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                   HealthCheck.too_slow])
@given(steps)
def test_random_sessions_keep_memory_equal_to_the_acknowledged_valid_demonstrations(world, understander, actions) -> None:
    sim, scene = world
    sim.reset(scene)
    with LongTermMemory(":memory:") as memory:
        understander.set_relations(memory.relations)  # the shared pipeline may know a relation taught earlier
        said: list[str] = []
        dialogue = DialogueManager(understander=understander, world=sim, memory=memory, on_say=said.append)
        expected: set[str] = set()
        lessons: list[tuple[str, set[str]]] = []
        for action in actions:
            before = _ids(memory)
            if action[0] == "move":
                sim.move(action[1], action[2], action[3])
            elif action[0] == "drag":
                sim.move(action[1], action[2], action[3], 0.2)
            else:
                said.clear()
                replies = dialogue.respond(action[1])
                # Exactly one reply: one turn, all the robot said, with sentences, none blank or repeated,
                # and at most one change to the memory acknowledged.
                assert said == replies, action
                assert replies and all(r.strip() for r in replies), action
                assert len(set(replies)) == len(replies), (action, replies)
                acknowledged = [kind for r in replies for kind, opening in ACKNOWLEDGEMENTS if r.startswith(opening)]
                assert len(acknowledged) <= 1, (action, replies)
                after = _ids(memory)
                if acknowledged == ["learned"]:
                    added = after - before
                    assert len(added) == 1
                    expected |= added
                    lessons.append(("demonstration", added))
                elif acknowledged == ["undone"]:
                    kind, ids = lessons.pop() if lessons else ("demonstration", before - after)
                    assert kind == "demonstration" and before - after == ids
                    expected -= ids
                elif acknowledged == ["forgotten"]:
                    expected -= before - after
                    lessons.append(("forget", before - after))
                elif acknowledged == ["restored"]:
                    kind, ids = lessons.pop()
                    assert kind == "forget" and after - before == ids
                    expected |= ids
            assert _ids(memory) == expected
            for demo in memory.demonstrations():
                final = demo.scene.with_pose(demo.target, *demo.final[demo.target])
                assert demonstration_problem(demo.scene, final, demo.relation, demo.target, demo.references) is None
