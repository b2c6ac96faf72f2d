"""Dragging objects with the mouse in pybullet's window, upright (replaces pybullet's own picking).

pybullet's built-in picking holds an object by a ball joint at the picked point, so a cup
swings about that point and often tips over on the way; a demonstration lying down is
(rightly) refused. Here a left-button press on a movable object grabs it, and while the button
is held the object is carried by a *fixed* constraint: upright (sim.drag_geometry.upright, its
yaw kept), its bottom LIFT above the table and whatever it passes over, under the point where
the mouse ray meets the horizontal plane through the grabbed point. Letting go removes the
constraint, stills the object and physics lets it drop (onto the table, or past its edge to
the floor). The constraint's force is bounded, so a carried object that meets a taller one
pushes it gently instead of passing through it. Ctrl or Alt + drag is left to pybullet's camera.

pybullet's calls hold Python's GIL and each takes about one frame of the window (~16 ms with
software OpenGL), so the poll runs in its own thread at a modest rate: 10 Hz while idle
(pressing buffers the event, nothing is lost), as fast as the calls allow while carrying.
It takes the world's lock for each poll, so it never moves anything while the world steps
physics itself (a person's /move, the robot's pick-and-place).
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pybullet as p

from agent.core.world import Quat, Scene
from sim.client import DISPLAY_LOST, BulletClient
from sim import drag_geometry as dg

logger = logging.getLogger(__name__)

LEFT = 0
"""pybullet's index of the left mouse button."""
MOUSE_MOVE, MOUSE_BUTTON = 1, 2
"""pybullet's mouse event types (the module has no names for them)."""
IDLE_PERIOD = 0.1
"""Seconds between polls while nothing is carried."""
CARRY_PERIOD = 0.01
"""Seconds between polls while carrying (each poll itself takes ~1-3 window frames)."""
FORCE_PER_WEIGHT = 30.0
"""The carrying constraint's maximum force, in multiples of the object's weight."""


@dataclass
class _Grab:
    name: str
    body: int
    constraint: int
    orientation: Quat
    offset: np.ndarray
    """Horizontal offset (2,) from the object's centre to the grabbed point."""
    plane_z: float
    """Height of the plane the mouse ray is intersected with: the grabbed point's, as carried."""
    scene: Scene
    """The scene at the grab, the carried object upright: what it must pass over."""
    camera: tuple[tuple[int, int], list[float], list[float]]
    force: float
    last: tuple[float, float]


class MouseDrag:
    """Polls the window's mouse in a thread and carries what the person drags (see the module docstring)."""

    def __init__(self, c: BulletClient, lock: threading.RLock, bodies: Callable[[], dict[str, int]],
                 observe: Callable[[], Scene], reference: Callable[[str], Quat]) -> None:
        self.c = c
        self.lock = lock
        self.bodies = bodies
        """The movable objects now: name -> body id (the table, floor and arm cannot be dragged)."""
        self.observe = observe
        self.reference = reference
        """The orientation an object stood in when the scene was set up: which way is its up."""
        self._grab: _Grab | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def carrying(self) -> str | None:
        """The name of the object being dragged now, if any."""
        return self._grab.name if self._grab is not None else None

    def start(self) -> None:
        self.c.configureDebugVisualizer(p.COV_ENABLE_MOUSE_PICKING, 0)
        self._thread = threading.Thread(target=self._run, name="gui-mouse", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
            self._thread = None
        with self.lock:
            self.cancel()

    def cancel(self) -> None:
        """Let go of whatever is carried (call with the lock held, e.g. before the scene changes)."""
        grab, self._grab = self._grab, None
        if grab is not None:
            try:
                self.c.removeConstraint(grab.constraint)
            except p.error:  # the body (and its constraint) is already gone
                pass

    # --- the poll ----------------------------------------------------------------------------

    def _run(self) -> None:
        while not self._stop.wait(CARRY_PERIOD if self._grab is not None else IDLE_PERIOD):
            if DISPLAY_LOST.is_set():  # no window, no mouse: the session goes on headless
                return
            try:
                with self.lock:
                    if self._stop.is_set():
                        return
                    self.poll()
            except p.error as e:  # disconnected under us (shutting down)
                logger.debug("mouse poll stopped: %s", e)
                return

    def poll(self) -> None:
        """Handle the mouse events since the last poll (call with the lock held)."""
        moved: tuple[float, float] | None = None
        for kind, x, y, button, state in self.c.getMouseEvents():
            if kind == MOUSE_MOVE:
                moved = (x, y)
            elif kind == MOUSE_BUTTON and button == LEFT:
                if state & p.KEY_WAS_TRIGGERED and self._grab is None:
                    self._press(x, y)
                    moved = None
                if state & p.KEY_WAS_RELEASED and self._grab is not None:
                    if moved is not None:
                        self._carry_to(*moved)
                    self._release()
                    moved = None
        if moved is not None and self._grab is not None:
            self._carry_to(*moved)

    def _press(self, x: float, y: float) -> None:
        c = self.c
        keys = c.getKeyboardEvents()
        if any(keys.get(k, 0) & p.KEY_IS_DOWN for k in (p.B3G_CONTROL, p.B3G_ALT)):
            return  # pybullet turns or moves the camera
        w, h, view, projection = c.getDebugVisualizerCamera()[:4]
        origin, direction = dg.pixel_ray((x, y), (w, h), view, projection)
        hit_body, _, _, hit, _ = c.rayTest(origin.tolist(), (origin + 20.0 * direction).tolist())[0]
        names = {body: name for name, body in self.bodies().items()}
        if hit_body not in names:
            return
        name = names[hit_body]
        pos, orn = c.getBasePositionAndOrientation(hit_body)
        carried = dg.upright(orn, self.reference(name))
        scene = self.observe()
        scene = scene.with_pose(name, tuple(pos), carried)
        z = dg.carry_height(scene, name, pos[:2])
        mass = float(c.getDynamicsInfo(hit_body, -1)[0])
        force = FORCE_PER_WEIGHT * mass * 9.81
        target = [float(pos[0]), float(pos[1]), z]
        constraint = c.createConstraint(
            hit_body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], target, childFrameOrientation=list(carried))
        c.changeConstraint(constraint, target, jointChildFrameOrientation=list(carried), maxForce=force)
        self._grab = _Grab(name, hit_body, constraint, carried, np.asarray(hit[:2], float) - np.asarray(pos[:2], float),
                           float(hit[2]) + z - float(pos[2]), scene, ((w, h), list(view), list(projection)), force, (x, y))
        logger.debug("grabbed %s at %s", name, np.round(hit, 3))

    def _carry_to(self, x: float, y: float) -> None:
        grab = self._grab
        assert grab is not None
        if (x, y) == grab.last:
            return
        grab.last = (x, y)
        size, view, projection = grab.camera
        origin, direction = dg.pixel_ray((x, y), size, view, projection)
        point = dg.ray_plane(origin, direction, grab.plane_z)
        if point is None:  # the mouse is above the horizon: keep the object where it is
            return
        xy = point[:2] - grab.offset
        z = dg.carry_height(grab.scene, grab.name, xy)
        self.c.changeConstraint(grab.constraint, [float(xy[0]), float(xy[1]), z],
                                jointChildFrameOrientation=list(grab.orientation), maxForce=grab.force)

    def _release(self) -> None:
        grab = self._grab
        assert grab is not None
        self.cancel()
        self.c.resetBaseVelocity(grab.body, [0, 0, 0], [0, 0, 0])
        logger.debug("let go of %s", grab.name)
