"""Sessions: world actions as typed in chat and scripts, one recording step each, arm streaming."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from agent.dialogue.manager import DialogueManager
from agent.memory.long_term import LongTermMemory
from app.session import Session, rounded_mm, stream_execution, world_action
from agent.dialogue.replies import render
from agent.core.world import SceneObject
from tests.dialogue.doubles import ListRecorder, RegexUnderstander, TableWorld


@pytest.fixture
def session():
    world = TableWorld()
    world.scene = world.scene.with_object(SceneObject("cereal box", "box", (0.19, 0.07, 0.26), (0.3, -0.2, 0.13)))
    recorder = ListRecorder()
    with LongTermMemory(":memory:") as memory:
        dialogue = DialogueManager(understander=RegexUnderstander(), world=world, memory=memory, recorder=recorder)
        yield Session(dialogue, world, None, recorder)


def test_move_takes_multi_word_names(session: Session) -> None:
    assert world_action(session, "/move cereal box -0.1 0.25") == ["(the person moves the cereal box to x=-0.100 y=0.250)"]
    assert session.world.observe().position("cereal box")[:2] == pytest.approx([-0.1, 0.25], abs=1e-3)


@pytest.mark.parametrize("line, reply", [
    ("/move cup", render("chat_usage_move")),
    ("/move cup left 0.1", render("chat_usage_move")),
    ("/move banana 0.1 0.1", render("chat_no_object", name="banana")),
    ("/fly", render("chat_bad_action", action="/fly")),
    ("/demo", render("chat_no_demo")),
])
def test_bad_world_actions_are_answered_not_raised(session: Session, line: str, reply: str) -> None:
    assert world_action(session, line) == [reply]


@pytest.mark.parametrize("x, y", [("nan", "0"), ("inf", "0.1"), ("0.1", "-inf"), ("5", "5"), ("0.1", "0.4")])
def test_move_off_the_table_or_to_a_non_number_is_refused_and_nothing_moves(session: Session, x: str, y: str) -> None:
    before = session.world.observe()
    sx, sy = before.table_size
    assert world_action(session, f"/move cup {x} {y}") == [
        render("chat_move_off_table", x=x, y=y, half_x=sx / 2, half_y=sy / 2)]
    assert list(session.world.observe().position("cup")) == list(before.position("cup"))


def test_scene_and_models_list_what_is_there(session: Session) -> None:
    assert world_action(session, "/scene")[0] == "plate (cylinder) at x=0.000 y=0.050 z=0.010"
    assert world_action(session, "/models") == [render("knows_nothing")]


def test_every_utterance_and_action_is_one_step(session: Session) -> None:
    session.say("put the cup right of the plate")
    world_action(session, "/move cup 0.25 0.05")
    world_action(session, "/scene")
    assert session.step == 2


def test_what_the_person_did_is_logged_with_the_dialogue(session: Session) -> None:
    world_action(session, "/move cup 0.25 0.05")
    assert session.recorder.utterances[-1] == ("world", "(the person moves the cup to x=0.250 y=0.050)")  # type: ignore[attr-defined]  # the test double records utterances


def test_coordinates_are_shown_to_the_millimetre_without_negative_zero() -> None:
    assert f"{rounded_mm(-0.00004):.3f}" == "0.000"
    assert rounded_mm(0.12345) == 0.123


@dataclass
class SteppingWorld(TableWorld):
    """Physics stepped by hand: each tick advances the clock and calls the step listeners."""

    listeners: list = field(default_factory=list)

    def add_step_listener(self, listener) -> None:
        self.listeners.append(listener)

    def tick(self) -> None:
        self.sim_time += 0.01
        for listener in self.listeners:
            listener()


def test_execution_is_streamed_at_the_given_sim_interval() -> None:
    world, recorder = SteppingWorld(), ListRecorder()
    stream_execution(world, recorder, every=0.1)
    for _ in range(100):
        world.tick()
    assert 9 <= recorder.scenes <= 10
    assert np.isclose(world.sim_time, 1.0)


@pytest.mark.parametrize("line", ["/drag cup 0 0 1e308", "/drag cup nan 0 0.1", "/drag cup 5 0 0.1", "/drag cup 0 0 -1"])
def test_a_drag_out_of_any_hands_reach_is_refused_and_nothing_moves(session: Session, line: str) -> None:
    before = session.world.observe().get("cup").position
    (reply,) = world_action(session, line)
    assert reply.startswith("(a hand lets go within 2 m of the table's centre and at most 2 m up")
    assert session.world.observe().get("cup").position == before
