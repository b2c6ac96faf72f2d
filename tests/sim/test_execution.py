"""Pick-and-place near the robot base (bug report: "off_target for objects near the base").

The base stands at (0, -0.45); a top-down grasp reaches ~0.27-0.78 m from it. An object to pick
inside that inner half-disc must be refused as "unreachable" before anything moves; an object
that can be picked must be set down within the 1 cm place tolerance.
"""

import numpy as np
import pytest

from agent.core.world import Task
from sim import arm, load_scene


def _positions(scene):
    return {o.name: np.asarray(o.position) for o in scene.objects}


def _resting_goal(world, scene, xy):
    """The goal as the planner would give it: the resting position the feasibility check returns."""
    verdict = world.check(Task(scene, "right_of", "cup", ("plate",)), np.array([[xy[0], xy[1], 0.0]]))
    return verdict.positions[0], verdict.reasons[0].value


def test_a_cup_0_20_m_in_front_of_the_base_is_unreachable_and_nothing_moves(world):
    world.reset(load_scene("breakfast"))
    before = _positions(world.move("cup", 0.0, -0.25))  # 0.20 m from the base: inside the reach gap
    result = world.pick_and_place("cup", (0.2, 0.0, 0.05))
    assert not result.ok and result.reason == "unreachable" and result.position is None
    after = _positions(world.observe())
    for name, pos in before.items():
        np.testing.assert_allclose(after[name], pos, atol=1e-4, err_msg=name)


def test_a_cup_picked_0_39_m_from_the_base_is_placed_on_the_plate_rim_within_a_centimetre(world):
    world.reset(load_scene("breakfast"))
    scene = world.move("cup", 0.3, -0.2)
    goal, reason = _resting_goal(world, scene, (-0.1, 0.0))
    assert goal[2] == pytest.approx(0.07, abs=1e-3)  # (-0.1, 0) is over the plate's rim: it rests on the plate
    result = world.pick_and_place("cup", goal)
    cup = world.observe().get("cup")
    assert result.ok and result.reason == "ok", result
    assert np.linalg.norm(np.subtract(cup.position, goal)) < 0.01
    np.testing.assert_allclose(world.observe().get("plate").position, scene.get("plate").position, atol=1e-3)


def test_a_goal_below_its_resting_height_is_not_forced_into_the_support(world):
    """Asked to put the cup at table height where the plate is, the robot sets it down on the plate
    (it neither shoves the plate nor topples the cup) and reports the miss of the height as off_target."""
    world.reset(load_scene("breakfast"))
    scene = world.move("cup", 0.3, -0.2)
    result = world.pick_and_place("cup", (-0.1, 0.0, 0.05))
    cup = world.observe().get("cup")
    assert not result.ok and result.reason == "off_target"
    assert result.error == pytest.approx(0.02, abs=3e-3)  # only the impossible 2 cm of height
    np.testing.assert_allclose(cup.position, (-0.1, 0.0, 0.07), atol=3e-3)
    np.testing.assert_allclose(np.abs(cup.orientation), np.abs(scene.get("cup").orientation), atol=0.01)  # upright
    np.testing.assert_allclose(world.observe().get("plate").position, scene.get("plate").position, atol=1e-3)


@pytest.mark.parametrize("start", [(0.0, -0.3), (-0.1, -0.25), (0.1, -0.25), (0.0, -0.2), (0.2, -0.3)])
def test_objects_in_the_reach_gap_in_front_of_the_base_are_refused_before_moving(world, start):
    world.reset(load_scene("breakfast"))
    before = _positions(world.move("cup", *start))
    result = world.pick_and_place("cup", (0.2, 0.0, 0.05))
    assert result.reason == "unreachable"
    np.testing.assert_allclose(world.observe().get("cup").position, before["cup"], atol=1e-4)


@pytest.mark.parametrize("start", [(0.1, -0.2), (-0.2, -0.25), (0.3, -0.3)])
def test_objects_just_beyond_the_reach_gap_are_placed_within_a_centimetre(world, start):
    world.reset(load_scene("breakfast"))
    scene = world.move("cup", *start)
    goal, _ = _resting_goal(world, scene, (0.2, 0.0))
    result = world.pick_and_place("cup", goal)
    assert result.ok and result.error < 0.01, result


def test_the_grasp_is_not_made_when_the_hand_did_not_reach_the_object(world, monkeypatch):
    world.reset(load_scene("breakfast"))
    before = _positions(world.observe())
    real = world.driver.move_to

    def stalls_low(q, max_steps=480, tol=2e-3):  # the arm never gets down to the grasp
        return real(q, max_steps=min(max_steps, 5), tol=tol)

    monkeypatch.setattr(world.driver, "move_to", stalls_low)
    result = world.pick_and_place("cup", (0.3, -0.2, 0.05))
    monkeypatch.undo()
    assert result.reason == "unreachable" and result.position is None
    after = _positions(world.observe())
    for name, pos in before.items():
        np.testing.assert_allclose(after[name], pos, atol=1e-3, err_msg=name)
    world.driver.move_to(np.asarray(arm.REST))
