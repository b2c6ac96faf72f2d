"""Feasibility of placing candidates: margin at every rotation, table, support, reach, and exactness."""

import numpy as np
import pytest

from agent.core.ports import Reason
from agent.core.world import Scene, SceneObject, Task, yaw_quat
from sim import SimConfig, random_scene
from sim.feasibility import FeasibilityChecker
from tests.sim.points import around

MILK = SceneObject("milk", "box", (0.07, 0.07, 0.20), (0.0, -0.05, 0.10))
CUP = SceneObject("cup", "cylinder", (0.08, 0.08, 0.10), (-0.3, -0.2, 0.05))
TEA = SceneObject("tea", "box", (0.12, 0.07, 0.07), (-0.3, -0.2, 0.035))
PLATE = SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.25, 0.0, 0.01))
APPLE = SceneObject("apple", "sphere", (0.075, 0.075, 0.075), (-0.25, 0.1, 0.0375))


def verdict(world, scene, target, x, y, relation="right_of", refs=("milk",)):
    check = world.check(Task(scene, relation, target, refs), np.array([[x, y, 0.0]]))
    return check.reasons[0], check.positions[0]


@pytest.mark.parametrize("gap, expected", [(0.020, Reason.COLLISION), (0.030, Reason.OK)])
def test_round_target_is_judged_by_the_25mm_margin(world, gap, expected):
    scene = Scene((MILK, CUP))
    x = 0.035 + 0.04 + gap
    assert verdict(world, scene, "cup", x, -0.05)[0] is expected


@pytest.mark.parametrize("gap, expected", [(0.020, Reason.COLLISION), (0.030, Reason.OK)])
def test_box_target_is_judged_at_every_rotation_by_its_farthest_corner(world, gap, expected):
    scene = Scene((MILK, TEA))
    reach = np.hypot(0.06, 0.035)  # a half turn brings the corner this far out along x
    assert verdict(world, scene, "tea", 0.035 + reach + gap, -0.05)[0] is expected


def test_box_target_clear_face_on_still_collides_when_turned(world):
    # 30 mm from its short face: clear at yaw 0, but at 45 degrees a corner comes within 23 mm.
    scene = Scene((MILK, TEA))
    assert verdict(world, scene, "tea", 0.035 + 0.06 + 0.030, -0.05)[0] is Reason.COLLISION


def test_target_footprint_must_lie_on_the_table(world):
    scene = Scene((MILK, CUP))
    assert verdict(world, scene, "cup", 0.5 - 0.04 - 0.001, -0.25)[0] is Reason.OK
    assert verdict(world, scene, "cup", 0.5 - 0.04 + 0.001, -0.25)[0] is Reason.OFF_TABLE


def test_candidate_rests_on_the_table_whatever_height_was_asked(world):
    scene = Scene((MILK, CUP))
    check = world.check(Task(scene, "right_of", "cup", ("milk",)), np.array([[0.2, -0.1, 0.4], [0.2, -0.1, -0.3]]))
    assert check.reasons == [Reason.OK, Reason.OK]
    np.testing.assert_allclose(check.positions[:, 2], 0.05)


def test_standing_on_another_object_counts_as_a_collision_unless_asked(world):
    scene = Scene((MILK, CUP, PLATE))
    reason, position = verdict(world, scene, "cup", 0.25, 0.0)
    assert reason is Reason.COLLISION
    assert position[2] == pytest.approx(0.02 + 0.05)


def test_on_top_of_rests_on_the_reference_top(world):
    scene = Scene((MILK, CUP, PLATE))
    reason, position = verdict(world, scene, "cup", 0.27, 0.02, "on_top_of", ("plate",))
    assert reason is Reason.OK
    assert position[2] == pytest.approx(0.07)


def test_on_top_of_beside_the_reference_is_unstable(world):
    scene = Scene((MILK, CUP, PLATE))
    assert verdict(world, scene, "cup", 0.25, -0.25, "on_top_of", ("plate",))[0] is Reason.UNSTABLE
    assert verdict(world, scene, "cup", 0.0, -0.05, "on_top_of", ("plate",))[0] is Reason.UNSTABLE  # on the milk


def test_on_top_of_a_sphere_is_unstable(world):
    scene = Scene((MILK, CUP, APPLE))
    assert verdict(world, scene, "cup", -0.25, 0.1, "on_top_of", ("apple",))[0] is Reason.UNSTABLE


@pytest.mark.parametrize("sx", [-1, 1])
def test_far_corners_of_the_table_are_unreachable_and_ik_agrees(world, sx):
    scene = Scene((MILK, CUP))
    x, y = sx * (0.5 - 0.045), 0.35 - 0.045
    reason, position = verdict(world, scene, "cup", x, y)
    assert reason is Reason.UNREACHABLE
    assert world.checker.solver.solve(position + [0, 0, 0.02])[1] > world.config.reach_tolerance


@pytest.mark.parametrize("sx", [-1, 1])
def test_near_corners_of_the_table_are_reachable_and_ik_agrees(world, sx):
    scene = Scene((MILK, CUP))
    x, y = sx * (0.5 - 0.045), -0.35 + 0.045
    reason, position = verdict(world, scene, "cup", x, y)
    assert reason is Reason.OK
    assert world.checker.solver.solve(position + [0, 0, 0.02])[1] <= world.config.reach_tolerance


def test_reach_map_never_claims_a_pose_ik_cannot_reach(world):
    rng = np.random.default_rng(0)
    base = np.array(world.observe().robot_base)
    pts = np.column_stack([rng.uniform(-0.5, 0.5, 60), rng.uniform(-0.35, 0.35, 60), rng.uniform(0.0, 0.5, 60)])
    claimed = world.checker.reach.reachable(base, pts)
    assert claimed.sum() > 20
    world.checker.solver.move_base(tuple(base))
    for pt in pts[claimed]:
        assert world.checker.solver.solve(pt)[1] <= world.config.reach_tolerance, pt


def test_broad_phase_gives_the_verdicts_of_pybullet_for_every_pair(world):
    exact = FeasibilityChecker(SimConfig(broad_phase=False))
    try:
        rng = np.random.default_rng(1)
        seen = []
        for _ in range(4):
            scene = random_scene(rng, (6, 8))
            target = scene.objects[0].name
            # half anywhere within reach, half just around other objects, where the margin decides
            anywhere = np.column_stack([rng.uniform(-0.45, 0.45, 40), rng.uniform(-0.3, 0.25, 40), np.zeros(40)])
            anchors = np.array([o.position for o in scene.objects[1:]])[rng.integers(0, len(scene) - 1, 40)]
            ring = around(rng, anchors, (0.08, 0.2))
            pos = np.vstack([anywhere, ring])
            task = Task(scene, "close_to", target, (scene.objects[1].name,))
            fast, slow = world.check(task, pos), exact.check(task, pos)
            assert fast.reasons == slow.reasons
            np.testing.assert_allclose(fast.positions, slow.positions)
            seen += fast.reasons
        assert seen.count(Reason.COLLISION) > 20 and seen.count(Reason.OK) > 20
    finally:
        exact.shutdown()


@pytest.mark.parametrize("reference", [SimConfig(broad_phase=False), SimConfig(native=False)],
                         ids=["pybullet for every pair", "the numpy path"])
def test_a_tilted_object_is_judged_by_pybullet_with_the_same_verdicts(world, reference):
    lying = SceneObject("can", "cylinder", (0.06, 0.06, 0.16), (0.1, 0.0, 0.03), (0.0, 0.3826834, 0.0, 0.9238795))
    scene = Scene((MILK.moved((-0.2, 0.0, 0.10)), lying, TEA))
    exact = FeasibilityChecker(reference)
    try:
        rng = np.random.default_rng(2)
        pos = around(rng, np.tile([0.1, 0.0, 0.0], (120, 1)), (0.05, 0.2))
        task = Task(scene, "close_to", "tea", ("can",))
        fast, slow = world.check(task, pos), exact.check(task, pos)
        assert fast.reasons == slow.reasons
        assert 10 < slow.reasons.count(Reason.COLLISION) < 110
    finally:
        exact.shutdown()


def test_check_judges_the_task_scene_not_the_scene_the_world_shows(world):
    a = Scene((MILK, CUP))
    b = Scene((MILK.moved((0.2, -0.05, 0.10)), CUP))
    pos = np.array([[0.13, -0.05, 0.0], [0.35, -0.05, 0.0]])
    world.reset(a)
    in_b_while_showing_a = world.check(Task(b, "right_of", "cup", ("milk",)), pos).reasons
    world.reset(b)
    assert world.check(Task(b, "right_of", "cup", ("milk",)), pos).reasons == in_b_while_showing_a
    assert in_b_while_showing_a == [Reason.COLLISION, Reason.OK]
    assert world.observe() == world.observe()  # checking moved nothing in the world


def test_rotated_reference_is_respected(world):
    turned = SceneObject("book", "box", (0.15, 0.21, 0.03), (0.0, -0.05, 0.015), yaw_quat(np.pi / 2))
    scene = Scene((turned, CUP))
    # turned by 90 degrees the book reaches 0.105 m along x
    assert verdict(world, scene, "cup", 0.105 + 0.04 + 0.03, -0.05, refs=("book",))[0] is Reason.OK
    assert verdict(world, scene, "cup", 0.075 + 0.04 + 0.03, -0.05, refs=("book",))[0] is Reason.COLLISION


def test_unknown_target_is_a_bug_not_a_verdict(world):
    with pytest.raises(ValueError, match="target"):
        world.check(Task(Scene((MILK,)), "right_of", "cup", ("milk",)), np.zeros((1, 3)))


def test_non_finite_candidates_are_off_the_table(world):
    scene = Scene((MILK, CUP))
    check = world.check(Task(scene, "right_of", "cup", ("milk",)), np.array([[np.nan, 0.0, 0.0], [0.2, np.inf, 0.0]]))
    assert check.reasons == [Reason.OFF_TABLE, Reason.OFF_TABLE]


def test_reach_map_stays_honest_behind_a_base_at_the_far_side(world):
    # The arm faces +y; from (0, 0.45) the table lies behind it, where joints 1 and 7 run out.
    rng = np.random.default_rng(2)
    base = np.array([0.0, 0.45, 0.0])
    pts = np.column_stack([rng.uniform(-0.5, 0.5, 80), rng.uniform(-0.35, 0.35, 80), rng.uniform(0.0, 0.3, 80)])
    claimed = world.checker.reach.reachable(base, pts)
    assert claimed.sum() > 10
    world.checker.solver.move_base(tuple(base))
    try:
        for pt in pts[claimed]:
            assert world.checker.solver.solve(pt)[1] <= world.config.reach_tolerance, pt
    finally:
        world.checker.solver.move_base(tuple(world.observe().robot_base))
