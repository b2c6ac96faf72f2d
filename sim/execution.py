"""Pick-and-place by the Panda: IK waypoints, motor motion with physics stepping, a fixed-constraint grasp.

approach above the object → descend → grasp → lift → carry → descend at the place → release →
retreat → home. The hand keeps one yaw throughout, so the object keeps its orientation.
Failures are values: "unreachable" (the pick or the place is off the reachability map, no IK
solution within tolerance, or the hand did not get to the object; nothing is displaced), "dropped" (the object
left the hand or fell off the table), "off_target" (it came to rest too far from the goal).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, cast

import numpy as np
import pybullet as p

from agent.core.ports import ExecutionResult
from agent.core.world import Scene, Vec3
from sim import arm, geometry
from sim.config import SimConfig


@dataclass(frozen=True)
class ArmContext:
    """What a pick-and-place needs of the world, handed over by `PybulletWorld.pick_and_place`."""

    client: Any
    """The world's physics client (a pybullet BulletClient)."""
    robot: int
    driver: arm.ArmDriver
    solver: arm.IkSolver
    """IK on the feasibility checker's private copy of the arm."""
    reach: arm.ReachMap
    config: SimConfig
    observe: Callable[[], Scene]
    body: Callable[[str], int]
    """An object's pybullet body id by name."""

RELEASE_CLEARANCE = 0.003
"""The object is let go this far above its resting height, so it never starts inside the support."""
CARRY_CLEARANCE = 0.04
"""While carried, the object's bottom stays this far above every other object's top."""


REST_SLACK = 0.002
"""A goal this far below the resting height at its (x, y) is released at the resting height instead."""
PICK_TOLERANCE = 0.01
"""The hand must be this close to the grasp point before the grasp is made (else nothing is moved)."""

CARTESIAN_STEP = 0.03
"""Longest straight-line step between IK waypoints, metres."""


def _waypoints(ctx: ArmContext, scene: Scene, target: str, goal: np.ndarray) -> dict[str, np.ndarray]:
    """Grasp-point positions of each phase, in order; the hand keeps its offset to the object's centre."""
    obj = scene.get(target)
    ext = geometry.shape_half_extents(obj)
    depth = min(ctx.config.grasp_depth, float(ext[2]))
    start = np.asarray(obj.position, float)
    grip = np.array([0.0, 0.0, ext[2] - depth])  # grasp point relative to the object's centre
    pick = start + grip
    # Never drive the object into what will support it: a goal below the resting height at its
    # (x, y) (e.g. the table's height over a plate's rim) cannot be reached by the object, and
    # pressing it down there shoves the support and can topple the object. Release at the
    # resting height instead; the final check then reports the miss honestly as off_target.
    _, support = geometry.supports(scene, goal[None, :2], exclude=target)
    lowest = float(geometry.rest_z(obj, support)[0])
    release = goal.copy()
    if release[2] < lowest - REST_SLACK:
        release[2] = lowest
    place = release + grip + np.array([0.0, 0.0, RELEASE_CLEARANCE])
    others_top = max((geometry.top_z(o) for o in scene.objects if o.name != target), default=0.0)
    carry_z = max(
        pick[2] + ctx.config.approach_height,
        place[2] + ctx.config.approach_height,
        others_top + CARRY_CLEARANCE + (2 * ext[2] - depth),
    )
    return {
        "above_pick": np.array([pick[0], pick[1], carry_z]),
        "pick": pick,
        "lift": np.array([pick[0], pick[1], carry_z]),
        "above_place": np.array([place[0], place[1], carry_z]),
        "place": place,
        "retreat": np.array([place[0], place[1], carry_z]),
    }


def _segment(a: np.ndarray | None, b: np.ndarray) -> list[np.ndarray]:
    """Points every <= CARTESIAN_STEP from a (exclusive) to b (inclusive); just b from anywhere."""
    if a is None:
        return [b]
    n = max(1, int(np.ceil(np.linalg.norm(b - a) / CARTESIAN_STEP)))
    return [a + (b - a) * (i / n) for i in range(1, n + 1)]


def _follow(driver: arm.ArmDriver, qs: list[np.ndarray]) -> None:
    """Pass through the intermediate configurations loosely and stop precisely at the last one."""
    for q in qs[:-1]:
        driver.move_to(q, tol=0.02)
    driver.move_to(qs[-1])


def _unreachable(ctx: ArmContext, target: str, goal: np.ndarray) -> ExecutionResult:
    return ExecutionResult(False, "unreachable", error=float(np.linalg.norm(goal - ctx.observe().position(target))))


def _grasp_poses_reachable(ctx: ArmContext, scene: Scene, points: dict[str, np.ndarray]) -> bool:
    """The pick and the place, and the approach poses above them, on the reachability map.

    The same test the feasibility check applies to candidates (`FeasibilityChecker._reachable`),
    now also at the PICK: an object within ~0.27 m of the base cannot be grasped top-down. The
    IK chain below is seeded by the previous waypoint (its redundant joints drift along the
    way), so the map, not the chain, is what makes execution agree with the planner's check.
    """
    reach = ctx.reach
    up = np.array([0.0, 0.0, ctx.config.approach_height])
    place = points["place"] - np.array([0.0, 0.0, RELEASE_CLEARANCE])  # the grasp point at rest, as checked
    poses = np.array([points["pick"], points["pick"] + up, place, place + up])
    base = np.asarray(scene.robot_base, float)
    return bool(np.all(reach.reachable(base, poses)))


def pick_and_place(ctx: ArmContext, target: str, goal: np.ndarray) -> ExecutionResult:
    """Check reachability and plan every waypoint first (nothing moves if one is out of reach), then execute and check."""
    c, solver, driver = ctx.client, ctx.solver, ctx.driver
    scene = ctx.observe()
    solver.move_base(scene.robot_base)
    points = _waypoints(ctx, scene, target, goal)
    if not _grasp_poses_reachable(ctx, scene, points):
        return _unreachable(ctx, target, goal)
    plan: dict[str, list[np.ndarray]] = {}
    seed: list[float] | None = None
    previous: np.ndarray | None = None
    for name, point in points.items():
        # Straight Cartesian segments in short steps: joint-space jumps would swing the hand
        # (and the carried object) through the scene and overshoot when setting it down.
        steps = _segment(previous, point)
        plan[name] = []
        for waypoint in steps:
            q, err = solver.solve(waypoint, seed=seed)
            if err > ctx.config.reach_tolerance:
                return _unreachable(ctx, target, goal)
            plan[name].append(q)
            seed = list(q)
        previous = point

    body = ctx.body(target)
    driver.gripper(0.04)
    _follow(driver, plan["above_pick"])
    _follow(driver, plan["pick"])
    if np.linalg.norm(np.asarray(driver.ee_pose()[0]) - points["pick"]) > PICK_TOLERANCE:
        # The hand is not at the object: a grasp made here would hold it off-centre (or drag it).
        # The arm touches nothing, so nothing has moved yet; go home and say so.
        driver.move_to(np.asarray(arm.REST))
        return _unreachable(ctx, target, goal)
    driver.gripper(0.0, settle=10)
    ee_pos, ee_orn = driver.ee_pose()
    obj_pos, obj_orn = c.getBasePositionAndOrientation(body)
    inv_pos, inv_orn = c.invertTransform(ee_pos, ee_orn)
    rel_pos, rel_orn = c.multiplyTransforms(inv_pos, inv_orn, obj_pos, obj_orn)
    grasp = c.createConstraint(
        ctx.robot, arm.EE_LINK, body, -1, p.JOINT_FIXED, [0, 0, 0],
        parentFramePosition=rel_pos, childFramePosition=[0, 0, 0], parentFrameOrientation=rel_orn,
    )
    c.changeConstraint(grasp, maxForce=500)
    held = True
    try:
        for name in ("lift", "above_place", "place"):
            _follow(driver, plan[name])
            ee_now, ee_orn_now = driver.ee_pose()
            obj_now, _ = c.getBasePositionAndOrientation(body)
            expected = np.asarray(c.multiplyTransforms(ee_now, ee_orn_now, rel_pos, rel_orn)[0])
            if np.linalg.norm(np.asarray(obj_now) - expected) > 0.03:
                held = False
                break
    finally:
        c.removeConstraint(grasp)
    driver.gripper(0.04, settle=ctx.config.settle_steps)
    _follow(driver, plan["retreat"])
    driver.move_to(np.asarray(arm.REST))
    final = np.asarray(c.getBasePositionAndOrientation(body)[0], float)
    error = float(np.linalg.norm(final - goal))
    position = cast(Vec3, tuple(float(v) for v in final))
    if not held or final[2] < -0.05:
        return ExecutionResult(False, "dropped", position, error)
    if error > ctx.config.place_tolerance:
        return ExecutionResult(False, "off_target", position, error)
    return ExecutionResult(True, "ok", position, error)
