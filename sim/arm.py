"""The Franka Panda: loading, top-down inverse kinematics, a reachability map, and joint motion.

The gripper always points straight down with one fixed yaw in the world. Why: the grasp is a
fixed constraint, so whatever yaw the hand has at the pick it must have at the place for the
object to keep its orientation (paper §4.4: "our method aims to keep the object's orientation").
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, cast

import numpy as np
import pybullet as p

from agent.core.outputs import OutputError, check_output, write_binary_atomically
from sim import client as sim_client
from sim.client import BulletClient

logger = logging.getLogger(__name__)

PANDA_URDF = "franka_panda/panda.urdf"
ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
EE_LINK = 11
"""panda_grasptarget: the point between the fingertips."""
REST = (0.0, -0.4, 0.0, -2.4, 0.0, 2.0, 0.785)
BASE_YAW = math.pi / 2
"""The arm faces +y (away from the robot, across the table), formats.md's world frame."""
DOWN_EULER = (math.pi, 0.0, math.pi / 2)
"""Gripper pointing down, fingers closing along world x: the yaw the hand has at REST."""
MAX_FORCE = 87.0


def load_panda(c: BulletClient, base: tuple[float, float, float], visuals: bool = True) -> int:
    """A fixed-base Panda at `base`, at REST, that collides with nothing.

    Why no collisions: the paper's feasibility test does not model the hand; a hand that
    pushed neighbours aside would make results depend on gripper geometry it never checks.
    The carried object still collides with everything (it is held by a constraint).

    `visuals=False` skips the visual meshes, which only the eye needs (the window, camera
    images) and which are most of the loading time (0.5 s of 0.6 s for the first Panda of a
    process); the kinematics and dynamics are the same.
    """
    robot = c.loadURDF(
        PANDA_URDF,
        basePosition=list(base),
        baseOrientation=c.getQuaternionFromEuler([0.0, 0.0, BASE_YAW]),
        useFixedBase=True,
        flags=0 if visuals else p.URDF_IGNORE_VISUAL_SHAPES,
    )
    for link in range(-1, c.getNumJoints(robot)):
        c.setCollisionFilterGroupMask(robot, link, 0, 0)
    set_joints(c, robot, REST)
    for j in FINGER_JOINTS:
        c.resetJointState(robot, j, 0.04)
    return robot


def place_base(c: BulletClient, robot: int, base: tuple[float, float, float] | list[float] | np.ndarray) -> None:
    """Put the URDF base frame at `base`, facing +y.

    Why not plain `resetBasePositionAndOrientation(robot, base)`: that places the base link's
    centre of mass, which sits 5 cm off the URDF frame for the Panda; `loadURDF` places the frame.
    """
    orn = c.getQuaternionFromEuler([0.0, 0.0, BASE_YAW])
    info = c.getDynamicsInfo(robot, -1)
    com, com_orn = c.multiplyTransforms(list(map(float, base)), orn, info[3], info[4])
    c.resetBasePositionAndOrientation(robot, com, com_orn)


def joint_limits(c: BulletClient, robot: int) -> tuple[np.ndarray, np.ndarray]:
    infos = [c.getJointInfo(robot, j) for j in ARM_JOINTS]
    return np.array([i[8] for i in infos]), np.array([i[9] for i in infos])


def set_joints(c: BulletClient, robot: int, q: tuple[float, ...] | list[float] | np.ndarray) -> None:
    for j, v in zip(ARM_JOINTS, q):
        c.resetJointState(robot, j, float(v))


def down_quaternion(c: BulletClient) -> tuple[float, float, float, float]:
    return tuple(c.getQuaternionFromEuler(list(DOWN_EULER)))


def seed_for(base: np.ndarray, goal: np.ndarray) -> list[float]:
    """REST turned about the base towards the goal, with the wrist turned back to keep the hand's yaw.

    Turning joint 1 and joint 7 together is an exact symmetry of the top-down pose, so the
    solver behaves the same in every direction (and a radial reachability map is valid).
    """
    az = math.atan2(goal[1] - base[1], goal[0] - base[0]) - BASE_YAW
    az = (az + math.pi) % (2 * math.pi) - math.pi
    seed = list(REST)
    seed[0] = az
    seed[6] = REST[6] + az
    return seed


class IkSolver:
    """Top-down IK on a Panda kept for computing only (its joints are set freely).

    It lives in the feasibility client, so solving never teleports the arm the world shows.
    """

    def __init__(self, c: BulletClient, base: tuple[float, float, float]) -> None:
        self.c = c
        self.base = np.asarray(base, float)
        self.robot = load_panda(c, base, visuals=False)  # never seen
        self.down = down_quaternion(c)
        self.lower, self.upper = joint_limits(c, self.robot)

    def move_base(self, base: tuple[float, float, float]) -> None:
        if np.allclose(base, self.base):
            return
        self.base = np.asarray(base, float)
        place_base(self.c, self.robot, base)

    def solve(self, goal: np.ndarray | list[float], seed: list[float] | None = None, refine: int = 3) -> tuple[np.ndarray, float]:
        """Joint angles (7,) putting the grasp point at `goal` pointing down, and the FK error in metres.

        The error is measured by forward kinematics, because pybullet's IK returns a pose
        even for unreachable goals (library-notes §4: 94 mm off, no error), and after clamping
        to the joint limits, which pybullet's IK ignores but the real motors do not.
        """
        goal = np.asarray(goal, float)
        c = self.c
        set_joints(c, self.robot, seed if seed is not None else seed_for(self.base, goal))
        q = np.zeros(7)
        err = np.inf
        for _ in range(refine):
            sol = c.calculateInverseKinematics(
                self.robot, EE_LINK, list(goal), list(self.down), maxNumIterations=100, residualThreshold=1e-5
            )
            q = np.clip(np.asarray(sol[:7], float), self.lower, self.upper)
            set_joints(c, self.robot, q)
            ee = c.getLinkState(self.robot, EE_LINK, computeForwardKinematics=True)[4]
            err = float(np.linalg.norm(np.subtract(ee, goal)))
            if err < 1e-3:
                break
        return q, err


@dataclass(frozen=True)
class ReachMap:
    """Top-down reachability by horizontal distance from the base and height, validated by real IK.

    Exactly radial (see `seed_for`). A point counts as reachable only when all four grid
    nodes around it are: a conservative reading of a smooth map (tests check it against IK).
    """

    r: np.ndarray  # (R,) metres from the base axis
    z: np.ndarray  # (Z,) metres above the base
    ok: np.ndarray  # (R, Z) bool
    azimuth: tuple[float, float] = (-math.pi, math.pi)
    """Turns of joint 1 (radians from the arm's facing direction +y) for which the symmetry holds:
    beyond them joint 1 or joint 7 (turned back by the same angle) hits its limit, e.g. for
    points behind a base placed at the table's far side."""

    def reachable(self, base: np.ndarray, points: np.ndarray) -> np.ndarray:
        pts = np.atleast_2d(np.asarray(points, float))
        rel = pts - np.asarray(base, float)
        r = np.hypot(rel[:, 0], rel[:, 1])
        z = rel[:, 2]
        az = (np.arctan2(rel[:, 1], rel[:, 0]) - BASE_YAW + math.pi) % (2 * math.pi) - math.pi
        inside = (r >= self.r[0]) & (r <= self.r[-1]) & (z >= self.z[0]) & (z <= self.z[-1])
        inside &= (az >= self.azimuth[0]) & (az <= self.azimuth[1])
        dr, dz = self.r[1] - self.r[0], self.z[1] - self.z[0]
        i = np.clip(((r - self.r[0]) / dr).astype(int), 0, len(self.r) - 2)
        k = np.clip(((z - self.z[0]) / dz).astype(int), 0, len(self.z) - 2)
        ok = self.ok[i, k] & self.ok[i + 1, k] & self.ok[i, k + 1] & self.ok[i + 1, k + 1]
        return inside & ok


REACH_MAP_FILE = Path(__file__).with_name("reach_map.npz")
"""The map as shipped: computed once by `write_reach_map()`, checked by its key at load."""
_REACH_FORMAT = 1


def reach_map_key(tolerance: float = 0.01, dr: float = 0.02, dz: float = 0.04, r_max: float = 1.0,
                  z_min: float = -0.04, z_max: float = 0.64) -> str:
    """A hash of everything the map depends on: the Panda's URDF, pybullet's version, the seed pose and the grid.

    A stored map is used only when its key is this one, so a changed URDF, IK seed or grid is
    never read from a stale file (it is recomputed instead).
    """
    import pybullet_data

    h = hashlib.sha256()
    h.update((Path(pybullet_data.getDataPath()) / PANDA_URDF).read_bytes())
    h.update(repr((_REACH_FORMAT, importlib.metadata.version("pybullet"), REST, DOWN_EULER, BASE_YAW, EE_LINK,
                   ARM_JOINTS, tolerance, dr, dz, r_max, z_min, z_max)).encode())
    return h.hexdigest()[:16]


@functools.lru_cache(maxsize=4)
def reach_map(tolerance: float = 0.01, dr: float = 0.02, dz: float = 0.04, r_max: float = 1.0, z_min: float = -0.04, z_max: float = 0.64) -> ReachMap:
    """The map for these parameters: the shipped file or the user's cache when its key matches, else computed.

    Why cached: computing it takes ~900 IK solves (about 2 s), at every start otherwise.
    """
    grid = (tolerance, dr, dz, r_max, z_min, z_max)
    key = reach_map_key(*grid)
    cached = _user_cache(key)
    for path in (REACH_MAP_FILE, cached):
        found = _read_reach_map(path, key)
        if found is not None:
            return found
    logger.info("computing the reachability map (key %s); it is cached in %s", key, cached)
    computed = compute_reach_map(*grid)
    try:
        _write_reach_map(computed, key, cached)
    except (OSError, OutputError) as e:  # a read-only home: compute again next time
        logger.warning("could not cache the reachability map in %s: %s", cached, e)
    return computed


def compute_reach_map(tolerance: float = 0.01, dr: float = 0.02, dz: float = 0.04, r_max: float = 1.0, z_min: float = -0.04, z_max: float = 0.64) -> ReachMap:
    """Compute the map with real IK, in a private client (deterministic: fixed seeds, no randomness)."""
    c, _ = sim_client.connect(gui=False)
    try:
        solver = IkSolver(c, (0.0, 0.0, 0.0))
        rs = np.round(np.arange(0.0, r_max + 1e-9, dr), 6)
        zs = np.round(np.arange(z_min, z_max + 1e-9, dz), 6)
        ok = np.zeros((len(rs), len(zs)), bool)
        direction = (math.cos(BASE_YAW), math.sin(BASE_YAW))
        for i, r in enumerate(rs):
            for k, z in enumerate(zs):
                goal = np.array([r * direction[0], r * direction[1], z])
                ok[i, k] = solver.solve(goal)[1] <= tolerance
        # seed_for turns joint 1 by az and joint 7 by az too; keep both off their limits.
        band = 0.05
        lo = max(solver.lower[0], solver.lower[6] - REST[6]) + band
        hi = min(solver.upper[0], solver.upper[6] - REST[6]) - band
        return ReachMap(rs, zs, ok, (float(lo), float(hi)))
    finally:
        sim_client.disconnect(c)


def write_reach_map(path: Path = REACH_MAP_FILE) -> Path:
    """Compute the map for the default parameters and store it with its key (to ship it as package data)."""
    _write_reach_map(compute_reach_map(), reach_map_key(), path)
    return path


def _user_cache(key: str) -> Path:
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "spatial-teach" / f"reach-map-{key}.npz"


def _write_reach_map(m: ReachMap, key: str, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    check_output(path, "npz")
    # Atomic: never a half-written map for another process to read.
    write_binary_atomically(path, lambda f: np.savez(f, key=np.array(key), r=m.r, z=m.z, ok=m.ok,
                                                     azimuth=np.array(m.azimuth)))


def _read_reach_map(path: Path, key: str) -> ReachMap | None:
    """The stored map if the file exists, is readable and carries `key`; None otherwise."""
    try:
        with np.load(path, allow_pickle=False) as data:
            if str(data["key"]) != key:
                logger.debug("%s is for another arm or grid (key %s, need %s)", path, data["key"], key)
                return None
            return ReachMap(data["r"].copy(), data["z"].copy(), data["ok"].astype(bool),
                            cast(tuple[float, float], tuple(map(float, data["azimuth"]))))
    except (OSError, KeyError, ValueError) as e:
        if path.exists():
            logger.warning("ignoring the unreadable reachability map %s: %s", path, e)
        return None


class ArmDriver:
    """Drives the world's Panda with position-controlled motors, stepping physics as it goes."""

    def __init__(self, c: BulletClient, robot: int, on_step: Callable[[], None] | None = None) -> None:
        self.c = c
        self.robot = robot
        self.on_step = on_step

    def joints(self) -> np.ndarray:
        return np.array([s[0] for s in self.c.getJointStates(self.robot, list(ARM_JOINTS))])

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.c.stepSimulation()
            if self.on_step is not None:
                self.on_step()

    def move_to(self, q: np.ndarray, max_steps: int = 480, tol: float = 2e-3) -> bool:
        """Servo the arm to joint angles `q`; True if it arrived within `tol` radians."""
        self.c.setJointMotorControlArray(
            self.robot, list(ARM_JOINTS), p.POSITION_CONTROL, targetPositions=list(map(float, q)), forces=[MAX_FORCE] * 7
        )
        for _ in range(max_steps):
            self.step()
            if np.max(np.abs(self.joints() - q)) < tol:
                return True
        return False

    def gripper(self, width: float, settle: int = 0) -> None:
        self.c.setJointMotorControlArray(
            self.robot, list(FINGER_JOINTS), p.POSITION_CONTROL, targetPositions=[width] * 2, forces=[20.0] * 2
        )
        self.step(settle)

    def ee_pose(self) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        s = self.c.getLinkState(self.robot, EE_LINK, computeForwardKinematics=True)
        return tuple(s[4]), tuple(s[5])

    def hold(self) -> None:
        """Hold the current joint angles (motors on), e.g. after a reset."""
        q = self.joints()
        self.c.setJointMotorControlArray(
            self.robot, list(ARM_JOINTS), p.POSITION_CONTROL, targetPositions=list(map(float, q)), forces=[MAX_FORCE] * 7
        )
