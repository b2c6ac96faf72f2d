"""The Simulator port (and its FeasibilityChecker part): what the dialogue relies on, for pybullet and the double.

The dialogue's unit tests run on TableWorld (tests/dialogue/doubles.py), which has no physics;
these say that it and PybulletWorld agree where the dialogue looks: the scene as reset and
observed, one verdict per candidate, a person's move, the arm's pick-and-place.
"""

from __future__ import annotations

import numpy as np
import pytest

from agent.core.ports import ExecutionResult, LinkPose, Reason, Simulator
from agent.core.world import Task
from tests.dialogue.doubles import TableWorld, table_scene

SCENE = table_scene()
FREE = (0.25, 0.05)
"""A spot on the table 20 cm from every object, within the arm's reach."""


@pytest.fixture(params=["pybullet", "table double"])
def world(request: pytest.FixtureRequest) -> Simulator:
    w: Simulator = request.getfixturevalue("pybullet_world") if request.param == "pybullet" else TableWorld()
    w.setup()
    w.reset(SCENE)
    return w


def task(world: Simulator) -> Task:
    return Task(world.observe(), "right_of", "cup", ("plate",))


def test_the_scene_observed_after_a_reset_is_the_scene_reset_to(world: Simulator) -> None:
    seen = world.observe()
    assert seen.names == SCENE.names
    for obj in SCENE:
        assert np.allclose(seen.position(obj.name), obj.position, atol=0.005)


def test_the_check_judges_every_candidate_once_with_a_reason(world: Simulator) -> None:
    positions = np.array([[*FREE, 0.05], [0.30, 0.20, 0.10], [5.0, 0.0, 0.05]])
    verdict = world.check(task(world), positions)
    assert np.asarray(verdict.positions).shape == (3, 3) and len(verdict.reasons) == 3
    assert all(isinstance(r, Reason) for r in verdict.reasons)
    assert verdict.feasible.tolist() == [r is Reason.OK for r in verdict.reasons]


def test_a_free_spot_on_the_table_is_feasible_and_rests_where_it_was_asked(world: Simulator) -> None:
    verdict = world.check(task(world), np.array([[*FREE, 0.05]]))
    assert verdict.reasons == [Reason.OK]
    assert np.allclose(np.asarray(verdict.positions)[0, :2], FREE, atol=0.005)


def test_a_spot_inside_another_object_collides(world: Simulator) -> None:
    milk = SCENE.position("milk")
    assert world.check(task(world), np.array([milk])).reasons == [Reason.COLLISION]


def test_a_spot_off_the_table_is_off_the_table(world: Simulator) -> None:
    assert world.check(task(world), np.array([[5.0, 0.0, 0.05]])).reasons == [Reason.OFF_TABLE]


def test_the_person_moving_an_object_leaves_it_at_rest_on_the_table_there(world: Simulator) -> None:
    scene = world.move("fork", 0.2, -0.2)
    assert np.allclose(scene.position("fork")[:2], (0.2, -0.2), atol=0.005)
    assert scene.position("fork")[2] == pytest.approx(SCENE.get("fork").size[2] / 2, abs=0.005)
    assert np.allclose(world.observe().position("fork"), scene.position("fork"))


def test_a_pick_and_place_to_a_free_spot_puts_the_target_there(world: Simulator) -> None:
    start = world.sim_time
    result = world.pick_and_place("cup", [*FREE, 0.05])
    assert isinstance(result, ExecutionResult) and result.ok and result.reason == "ok"
    assert result.position is not None and np.allclose(result.position[:2], FREE, atol=0.01)
    assert np.allclose(world.observe().position("cup")[:2], FREE, atol=0.01)
    assert world.sim_time >= start


def test_a_pick_and_place_of_an_object_not_there_fails_with_a_reason(world: Simulator) -> None:
    result = world.pick_and_place("banana", [*FREE, 0.05])
    assert not result.ok and result.reason == "unknown_object"


def test_the_arm_and_the_camera_can_be_shown(world: Simulator) -> None:
    links = world.arm_links()
    assert links and all(isinstance(link, LinkPose) for link in links)
    image = world.camera_image(64, 48)
    assert image is None or (image.shape == (48, 64, 3) and image.dtype == np.uint8)


def test_a_step_listener_hears_every_physics_step_and_a_world_without_physics_never_calls_it(world: Simulator) -> None:
    start, calls = world.sim_time, []
    world.add_step_listener(lambda: calls.append(world.sim_time))
    world.pick_and_place("cup", [*FREE, 0.05])
    assert bool(calls) == (world.sim_time > start)
    assert calls == sorted(calls) and all(start <= t <= world.sim_time for t in calls)


def test_a_world_without_a_window_asked_for_has_nothing_to_tell_about_it(world: Simulator) -> None:
    assert world.gui_message is None
