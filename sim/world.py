"""PybulletWorld: the table, the Panda and the objects in real pybullet physics (the `Simulator` port).

Construction only stores the configuration; `setup()` connects (it is also called lazily by
every method), `shutdown()` disconnects. Each world has its own physics client, plus a
private one for feasibility checks, so worlds in one process never interfere.
"""

from __future__ import annotations

import contextlib
import logging
import math
import threading
from dataclasses import replace
from typing import Callable, Iterator, Sequence, cast

import numpy as np
import pybullet as p

from agent.core.ports import CandidateCheck, ExecutionResult, LinkPose
from agent.core.world import DEFAULT_ROBOT_BASE, DEFAULT_TABLE_SIZE, Quat, Scene, Task, quat_to_matrix
from sim import arm, bodies, geometry
from sim import drag_geometry
from sim.drag import MouseDrag
from sim import client as sim_client
from sim.config import SimConfig
from sim.execution import ArmContext, pick_and_place
from sim.feasibility import FeasibilityChecker

logger = logging.getLogger(__name__)


UPRIGHT_TOLERANCE = math.radians(10)
"""Radians an object's up axis may lean before `move` stands it up again."""


HAND_SPEED = 0.6
"""Metres per second a hand carries an object across the table (the carry takes at least CARRY_TIME)."""
LIFT_TIME = 0.15
"""Seconds to lift an object off the table, and to lower it again."""
CARRY_TIME = 0.3


def _hand_path(scene: Scene, name: str, end: np.ndarray, dt: float) -> list[np.ndarray]:
    """The carried object's centre at each physics step: up, across (clear of everything below), down."""
    start = np.asarray(scene.get(name).position, float)
    across = np.linspace(start[:2], end[:2], 20)
    high = max(max(drag_geometry.carry_height(scene, name, xy) for xy in across), float(start[2]), float(end[2]))
    legs = [(start, np.array([*start[:2], high]), LIFT_TIME),
            (np.array([*start[:2], high]), np.array([*end[:2], high]),
             max(CARRY_TIME, float(np.linalg.norm(end[:2] - start[:2])) / HAND_SPEED)),
            (np.array([*end[:2], high]), end, LIFT_TIME)]
    path: list[np.ndarray] = []
    for a, b, seconds in legs:
        n = max(1, int(round(seconds / dt)))
        s = (1 - np.cos(np.pi * np.arange(1, n + 1) / n)) / 2  # starts and stops gently
        path.extend(a + (b - a) * t for t in s)
    return path


def _tilt(a: Sequence[float], b: Sequence[float]) -> float:
    za, zb = quat_to_matrix(cast(Quat, tuple(a)))[:, 2], quat_to_matrix(cast(Quat, tuple(b)))[:, 2]
    return math.acos(float(np.clip(za @ zb, -1.0, 1.0)))


class PybulletWorld:
    """The world the robot acts in and the person demonstrates in."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        self.c: sim_client.BulletClient | None = None
        self.gui = False
        """True when a pybullet window is really open."""
        self.gui_message: str | None = None
        """Why --gui was refused (no display), for the CLI to print; None otherwise."""
        self.checker = FeasibilityChecker(self.config)
        self._scene: Scene = Scene(())
        self._bodies: dict[str, int] = {}
        self._table: list[int] = []
        self._table_size: tuple[float, float] | None = None
        self.robot: int = -1
        self.driver: arm.ArmDriver | None = None
        self._arm_visuals = True
        self.sim_time = 0.0
        self._step_listeners: list[Callable[[], None]] = []
        self._lock = threading.RLock()
        """Held while this world changes the scene or steps physics itself; the mouse drag waits for it."""
        self.mouse: MouseDrag | None = None
        """The person's mouse in the window (GUI only)."""
        self._carried: str | None = None
        """What a `carry` (a person's /move or /drag) holds while it runs."""

    # --- lifecycle ---------------------------------------------------------------------------

    def setup(self) -> None:
        if self.c is not None:
            return
        self.c, self.gui_message = sim_client.connect(self.config.gui)
        c = self.c
        self.gui = self.gui_message is None and self.config.gui
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(self.config.time_step)
        if self.gui:
            c.configureDebugVisualizer(p.COV_ENABLE_GUI, 0)
            distance, yaw, pitch, target = self.config.gui_camera
            c.resetDebugVisualizerCamera(distance, yaw, pitch, list(target))
        bodies.create_floor(c)
        self._build_table(DEFAULT_TABLE_SIZE)
        self._arm_visuals = self.gui or self.config.arm_visuals
        self.robot = arm.load_panda(c, DEFAULT_ROBOT_BASE, visuals=self._arm_visuals)
        self.driver = arm.ArmDriver(c, self.robot, on_step=self._tick)
        self.driver.hold()
        self.checker.setup()
        if self.gui:
            # Physics runs on its own clock, so a person can drag objects with the mouse
            # (left drag on an object in pybullet's window) while the dialogue waits for input;
            # sim/drag.py carries them upright in place of pybullet's own picking.
            self.mouse = MouseDrag(c, self._lock, lambda: dict(self._bodies), self.observe,
                                   lambda name: self._scene.get(name).orientation)
            self.mouse.start()
            c.setRealTimeSimulation(1)

    @contextlib.contextmanager
    def _stepping(self) -> Iterator[None]:
        """Step physics ourselves (deterministically) for a while, even in a real-time GUI.

        A mouse drag in progress is let go first: the person's hand does not fight a /move or the arm.
        """
        with self._lock:
            if self.mouse is not None:
                self.mouse.cancel()
            if self.gui:
                assert self.c is not None  # a window means a connected client
                self.c.setRealTimeSimulation(0)
            try:
                yield
            finally:
                if self.gui:
                    assert self.c is not None
                    self.c.setRealTimeSimulation(1)

    def shutdown(self) -> None:
        if self.mouse is not None:
            self.mouse.stop()
            self.mouse = None
        self.checker.shutdown()
        sim_client.disconnect(self.c)
        self.c = None
        self._bodies = {}

    def __enter__(self) -> PybulletWorld:
        self.setup()
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    def _tick(self) -> None:
        self.sim_time += self.config.time_step
        for listener in self._step_listeners:
            listener()

    def add_step_listener(self, listener: Callable[[], None]) -> None:
        """Call `listener` after every physics step this world makes (e.g. to record an execution)."""
        self._step_listeners.append(listener)

    def _build_table(self, size: tuple[float, float]) -> None:
        assert self.c is not None  # setup() connected
        for body in self._table:
            self.c.removeBody(body)
        self._table = bodies.create_table(self.c, size)
        self._table_size = cast(tuple[float, float], tuple(size))

    # --- scenes ------------------------------------------------------------------------------

    def reset(self, scene: Scene) -> None:
        """Show `scene`: objects at their poses (at rest), the arm at REST at the scene's base."""
        self.setup()
        c = self.c
        assert c is not None
        with self._lock:
            if self.mouse is not None:
                self.mouse.cancel()  # what it carries is about to go
            for body in self._bodies.values():
                c.removeBody(body)
            if tuple(scene.table_size) != self._table_size:
                self._build_table(scene.table_size)
            arm.place_base(c, self.robot, scene.robot_base)
            arm.set_joints(c, self.robot, arm.REST)
            assert self.driver is not None
            self.driver.hold()
            self._bodies = {o.name: bodies.create_object(c, o) for o in scene.objects}
            self._scene = scene

    def observe(self) -> Scene:
        """The current scene: every object's pose as physics has it now."""
        self.setup()
        objs = []
        for obj in self._scene.objects:
            pos, orn = bodies.pose_of(self.c, self._bodies[obj.name])
            objs.append(replace(obj, position=pos, orientation=orn))
        return replace(self._scene, objects=tuple(objs))

    def step(self, n: int = 1) -> None:
        self.setup()
        assert self.driver is not None
        with self._stepping():
            self.driver.step(n)

    def advance(self, seconds: float) -> None:
        """Let `seconds` of simulated time pass: physics runs (whole steps; a step listener samples meanwhile)."""
        n = int(round(seconds / self.config.time_step))
        if n > 0:
            self.step(n)

    @property
    def lock(self) -> threading.RLock:
        """Held while the world steps or changes the scene (the mouse drag and the tracker take it too)."""
        return self._lock

    # --- the person's hands ------------------------------------------------------------------

    def move(self, name: str, x: float, y: float, z: float | None = None) -> Scene:
        """The person puts `name` at (x, y), upright, resting on whatever is below.

        Upright: its orientation is kept unless it has tipped over (e.g. dragged off the table in
        the GUI); then it is stood up as the scene had it. With `z`, the object's centre is put at
        that height instead and physics decides where it comes to rest. Either way physics runs
        until things settle.
        """
        self.setup()
        with self._lock:  # not while a mouse poll is under way
            if name not in self._bodies:
                raise KeyError(name)
            if self.mouse is not None:
                self.mouse.cancel()  # the person puts it down by hand instead
            scene = self.observe()
            obj = scene.get(name)
            upright = self._scene.get(name).orientation
            if _tilt(obj.orientation, upright) > UPRIGHT_TOLERANCE:
                obj = obj.moved(obj.position, upright)
            if z is None:
                _, height = geometry.supports(scene, np.array([[x, y]]), exclude=name)
                z = float(geometry.rest_z(obj, height)[0]) + 5e-4
            body = self._bodies[name]
            assert self.c is not None  # it has bodies: setup() connected
            self.c.resetBasePositionAndOrientation(body, [float(x), float(y), float(z)], list(obj.orientation))
            self.c.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
            self.step(self.config.settle_steps)
            return self.observe()

    @property
    def carrying(self) -> str | None:
        """The object a person's hand holds now (a /move or /drag under way, or a mouse drag in the window), if any."""
        if self._carried is not None:
            return self._carried
        return self.mouse.carrying if self.mouse is not None else None

    def carry(self, name: str, x: float, y: float, z: float | None = None, pause: float = 0.0) -> Scene:
        """As `move`, but over time, as a hand would: lift `name`, carry it over the others, put it down (or let go at `z`).

        The carried object touches nothing on the way (the hand keeps it clear), and it ends
        exactly where `move` would put it: the last step is `move`'s own. Physics runs all
        the while, so whoever watches the scene (sim.tracker) sees it move, then rest.
        `pause`: seconds the hand stops half-way, holding it still in the air.
        """
        self.setup()
        with self._lock:
            if name not in self._bodies:
                raise KeyError(name)
            if self.mouse is not None:
                self.mouse.cancel()
            scene = self.observe()
            obj = scene.get(name)
            upright = self._scene.get(name).orientation
            orientation = upright if _tilt(obj.orientation, upright) > UPRIGHT_TOLERANCE else obj.orientation
            if z is None:
                _, height = geometry.supports(scene, np.array([[x, y]]), exclude=name)
                end_z = float(geometry.rest_z(obj.moved(obj.position, orientation), height)[0]) + 5e-4
            else:
                end_z = float(z)
            carried = scene.with_pose(name, obj.position, orientation)
            path = _hand_path(carried, name, np.array([x, y, end_z]), self.config.time_step)
            if pause > 0:
                half = len(path) // 2
                path[half:half] = [path[half]] * int(round(pause / self.config.time_step))
            body, c = self._bodies[name], self.c
            assert c is not None and self.driver is not None
            c.setCollisionFilterGroupMask(body, -1, 0, 0)
            self._carried = name
            try:
                with self._stepping():
                    for point in path:
                        c.resetBasePositionAndOrientation(body, [float(v) for v in point], list(orientation))
                        c.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
                        self.driver.step(1)
            finally:
                c.setCollisionFilterGroupMask(body, -1, 1, -1)  # pybullet's default for a dynamic body
                self._carried = None
            return self.move(name, x, y, z)

    # --- feasibility -------------------------------------------------------------------------

    def check(self, task: Task, positions: np.ndarray) -> CandidateCheck:
        """The feasibility of placing candidates in `task.scene` (whatever the world shows now)."""
        return self.checker.check(task, positions)

    # --- the robot's hands -------------------------------------------------------------------

    def pick_and_place(self, target: str, position: Sequence[float]) -> ExecutionResult:
        """Pick `target` top-down and place it with its orientation kept, its centre at `position`."""
        self.setup()
        if target not in self._bodies:
            return ExecutionResult(False, "unknown_object")
        assert self.driver is not None and self.checker.solver is not None and self.checker.reach is not None
        context = ArmContext(self.c, self.robot, self.driver, self.checker.solver, self.checker.reach, self.config,
                             self.observe, self._bodies.__getitem__)
        with self._stepping():
            return pick_and_place(context, target, np.asarray(position, float))

    def arm_links(self) -> list[LinkPose]:
        """World poses of the Panda's base and links (URDF link frames), for the recorder."""
        self.setup()
        c = self.c
        assert c is not None
        pos, orn = c.getBasePositionAndOrientation(self.robot)
        out = [LinkPose("panda_link0", tuple(pos), tuple(orn))]
        n = c.getNumJoints(self.robot)
        states = c.getLinkStates(self.robot, list(range(n)), computeForwardKinematics=True)
        for j, s in enumerate(states):
            link = c.getJointInfo(self.robot, j)[12].decode()
            out.append(LinkPose(link, tuple(s[4]), tuple(s[5])))
        return out

    def _load_arm_visuals(self) -> None:
        """Replace the arm loaded without meshes (SimConfig.arm_visuals) by one with, in the same state."""
        c = self.c
        assert c is not None and self.driver is not None
        base = c.getBasePositionAndOrientation(self.robot)
        n = c.getNumJoints(self.robot)
        joints = c.getJointStates(self.robot, list(range(n)))
        robot = arm.load_panda(c, DEFAULT_ROBOT_BASE, visuals=True)
        c.resetBasePositionAndOrientation(robot, *base)
        for j, (position, velocity, *_) in enumerate(joints):
            c.resetJointState(robot, j, position, velocity)
        c.removeBody(self.robot)
        self.robot = self.driver.robot = robot
        self.driver.hold()
        self._arm_visuals = True

    def camera_image(self, width: int = 480, height: int = 360) -> np.ndarray | None:
        """An RGB (height, width, 3) uint8 view of the table from above and behind the robot (CPU renderer).

        The eye (SimConfig.camera_eye) looks over the arm at rest, so the objects are not hidden by it.
        """
        self.setup()
        if self.gui and sim_client.DISPLAY_LOST.is_set():
            return None  # a GUI client renders even the CPU image in its window thread, which waits for good now
        if not self._arm_visuals:
            self._load_arm_visuals()
        c = self.c
        assert c is not None
        cfg = self.config
        view = c.computeViewMatrix(
            cameraEyePosition=list(cfg.camera_eye), cameraTargetPosition=list(cfg.camera_target), cameraUpVector=[0, 0, 1]
        )
        proj = c.computeProjectionMatrixFOV(fov=cfg.camera_fov, aspect=width / height, nearVal=0.05, farVal=5.0)
        w, h, rgba, _, _ = c.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER)
        return np.reshape(np.asarray(rgba, np.uint8), (h, w, 4))[:, :, :3].copy()
