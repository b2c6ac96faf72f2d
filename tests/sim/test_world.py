"""The pybullet world: scenes in and out, the person's moves, the robot's pick-and-place, isolation."""

import numpy as np
import pytest

from agent.core.world import Scene, SceneObject, Task, yaw_quat
from sim import PybulletWorld, SimConfig, load_scene

BOOK = SceneObject("book", "box", (0.15, 0.21, 0.03), (-0.2, -0.1, 0.015), yaw_quat(0.4))


def positions(scene):
    return np.array([o.position for o in scene.objects])


def test_observe_returns_the_scene_it_was_reset_to(world):
    scene = load_scene("breakfast")
    world.reset(scene)
    seen = world.observe()
    assert seen.names == scene.names
    np.testing.assert_allclose(positions(seen), positions(scene), atol=1e-9)


def test_objects_stay_put_under_gravity(world):
    scene = load_scene("cluttered")
    world.reset(scene)
    world.step(240)
    np.testing.assert_allclose(positions(world.observe()), positions(scene), atol=1e-3)


def test_move_puts_an_object_on_the_table_keeping_its_orientation(world):
    world.reset(Scene((BOOK, SceneObject("cup", "cylinder", (0.08, 0.08, 0.1), (0.2, -0.1, 0.05)))))
    book = world.move("book", 0.1, 0.1).get("book")
    np.testing.assert_allclose(book.position, (0.1, 0.1, 0.015), atol=2e-3)
    np.testing.assert_allclose(np.abs(book.orientation), np.abs(yaw_quat(0.4)), atol=2e-3)


def test_move_rests_the_object_on_what_is_below(world):
    world.reset(load_scene("breakfast"))
    cup = world.move("cup", 0.0, -0.05).get("cup")  # onto the plate
    assert cup.position[2] == pytest.approx(0.02 + 0.05, abs=2e-3)


def test_move_with_a_height_lets_physics_drop_it(world):
    world.reset(load_scene("breakfast"))
    cup = world.move("cup", 0.3, -0.2, 0.3).get("cup")
    assert cup.position[2] < 0.3


def test_pick_and_place_moves_the_object_in_physics_to_within_a_centimetre(world):
    world.reset(Scene((BOOK, SceneObject("cup", "cylinder", (0.08, 0.08, 0.1), (0.2, -0.1, 0.05)))))
    goal = (0.15, 0.12, 0.015)
    result = world.pick_and_place("book", goal)
    book = world.observe().get("book")
    assert result.ok and result.reason == "ok"
    assert np.linalg.norm(np.subtract(book.position, goal)) < 0.01
    assert result.error == pytest.approx(np.linalg.norm(np.subtract(book.position, goal)))
    np.testing.assert_allclose(np.abs(book.orientation), np.abs(yaw_quat(0.4)), atol=0.01)  # orientation kept
    np.testing.assert_allclose(world.observe().get("cup").position, (0.2, -0.1, 0.05), atol=2e-3)  # neighbour untouched


def test_pick_and_place_can_stack(world):
    world.reset(load_scene("breakfast"))
    result = world.pick_and_place("cup", (0.0, -0.05, 0.07))
    assert result.ok, result


def test_unreachable_placement_is_a_value_not_an_exception(world):
    world.reset(load_scene("breakfast"))
    result = world.pick_and_place("cup", (0.45, 0.3, 0.05))
    assert not result.ok and result.reason == "unreachable"
    np.testing.assert_allclose(world.observe().get("cup").position, (0.22, -0.02, 0.05), atol=1e-3)


def test_unknown_object_is_a_value(world):
    world.reset(load_scene("breakfast"))
    assert world.pick_and_place("teapot", (0.0, 0.0, 0.05)).reason == "unknown_object"


def test_two_worlds_in_one_process_do_not_interfere(world):
    other = PybulletWorld()
    try:
        world.reset(load_scene("breakfast"))
        other.reset(load_scene("simple"))
        other.move("cup", 0.3, -0.2)
        assert world.observe() == world.observe()
        np.testing.assert_allclose(world.observe().get("cup").position, (0.22, -0.02, 0.05), atol=1e-6)
        assert other.observe().names == ["plate", "cup", "milk"]
        task = Task(load_scene("breakfast"), "right_of", "cup", ("plate",))
        pos = np.array([[0.3, -0.1, 0.0], [0.0, -0.05, 0.0]])
        assert world.check(task, pos).reasons == other.check(task, pos).reasons
    finally:
        other.shutdown()


def test_arm_links_name_every_panda_link(world):
    names = [link.name for link in world.arm_links()]
    assert names[0] == "panda_link0" and "panda_hand" in names and "panda_grasptarget" in names


def test_camera_image_is_a_small_rgb_picture(world):
    world.reset(load_scene("breakfast"))
    image = world.camera_image(64, 48)
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8 and image.std() > 5


def test_a_world_loaded_without_arm_meshes_acts_and_looks_the_same():
    """SimConfig(arm_visuals=False) skips the meshes (start-up); a camera image loads them first."""
    scene = load_scene("breakfast")
    world, bare = PybulletWorld(), PybulletWorld(SimConfig(arm_visuals=False))
    try:
        world.reset(scene)
        bare.reset(scene)
        done = [w.pick_and_place("cup", (0.1, -0.1, 0.05)) for w in (world, bare)]
        assert done[1] == done[0] and done[0].position is not None
        assert bare.arm_links() == world.arm_links()
        np.testing.assert_array_equal(bare.camera_image(64, 48), world.camera_image(64, 48))
        assert bare.arm_links() == world.arm_links()
    finally:
        world.shutdown()
        bare.shutdown()


def test_gui_without_a_display_falls_back_to_direct_and_says_why(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    w = PybulletWorld(SimConfig(gui=True))
    try:
        w.setup()
        assert not w.gui and "display" in w.gui_message
    finally:
        w.shutdown()


def test_an_object_let_go_beyond_the_edge_is_reported_dropped(world):
    world.reset(load_scene("breakfast"))
    result = world.pick_and_place("cup", (0.56, -0.1, 0.05))
    assert not result.ok and result.reason == "dropped"
    assert result.position[2] < -0.05


def test_an_object_set_down_on_another_and_toppling_is_off_target(world):
    world.reset(load_scene("breakfast"))
    result = world.pick_and_place("juice", (0.27, -0.02, 0.19))  # on the cup's rim, mostly overhanging
    assert not result.ok and result.reason == "off_target" and result.error > 0.01


@pytest.mark.parametrize("name", ["breakfast", "simple", "cluttered"])
def test_every_active_object_of_a_named_scene_can_be_picked(world, name):
    scene = load_scene(name)
    for obj in scene.objects:
        if obj.active:
            grasp = np.add(obj.position, (0, 0, obj.size[2] / 2 - min(0.03, obj.size[2] / 2)))
            for z in (0.0, world.config.approach_height):
                assert world.checker.solver.solve(grasp + (0, 0, z))[1] <= world.config.reach_tolerance, obj.name


def test_an_object_the_catalogue_lacks_is_first_class(world):
    crate = SceneObject("crate", "box", (0.12, 0.10, 0.08), (0.15, 0.0, 0.04), color=(0.4, 0.3, 0.2))
    cup = SceneObject("cup", "cylinder", (0.08, 0.08, 0.10), (-0.2, -0.1, 0.05))
    scene = Scene((crate, cup))
    world.reset(scene)
    task = Task(scene, "right_of", "cup", ("crate",))
    reasons = world.check(task, np.array([[0.30, 0.0, 0.0], [0.15, 0.0, 0.0]])).reasons
    assert [r.value for r in reasons] == ["ok", "collision"]
    assert world.pick_and_place("crate", (0.0, 0.1, 0.04)).ok


def test_reachability_follows_the_scenes_robot_base(world):
    milk = SceneObject("milk", "box", (0.07, 0.07, 0.2), (0.0, 0.0, 0.1))
    cup = SceneObject("cup", "cylinder", (0.08, 0.08, 0.1), (-0.3, 0.0, 0.05))
    near, far = Scene((milk, cup)), Scene((milk, cup), robot_base=(0.0, -0.9, 0.0))
    pos = np.array([[0.2, 0.2, 0.0]])
    assert world.check(Task(near, "right_of", "cup", ("milk",)), pos).reasons[0].value == "ok"
    assert world.check(Task(far, "right_of", "cup", ("milk",)), pos).reasons[0].value == "unreachable"
