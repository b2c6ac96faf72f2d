"""Configuration of the simulated world (SimConfig): physics, feasibility and execution parameters."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SimConfig:
    gui: bool = False
    """Open the pybullet window. Falls back to DIRECT (with a warning) when no display is available."""
    gui_camera: tuple[float, float, float, tuple[float, float, float]] = (1.4, 30.0, -55.0, (0.05, 0.05, 0.0))
    """The pybullet window's camera (distance m, yaw deg, pitch deg, target): from behind the
    robot and a little to its left (yaw 0 would look straight along +y, the robot's forward, but
    the arm at rest stands in the middle of that view), so the robot's right is the screen's right."""
    arm_visuals: bool = True
    """Load the arm's meshes for the eye (the window, camera images). Without them (nothing will
    look: no window, no recording) start-up is 0.5 s faster; a camera image loads them first."""
    camera_eye: tuple[float, float, float] = (0.55, -0.95, 1.2)
    """The recorded camera's eye: above, behind and right of the robot, looking past the arm at rest."""
    camera_target: tuple[float, float, float] = (0.0, 0.06, 0.0)
    camera_fov: float = 47.0
    """Vertical field of view, degrees: the whole table top at 4:3."""
    time_step: float = 1.0 / 240.0
    """Physics step, seconds (pybullet's default)."""

    # Feasibility (paper §4.4, step 2)
    margin: float = 0.025
    """Collision margin, metres: candidates closer than this to another object are infeasible."""
    rotations: int = 8
    """Yaw rotations of the target (about gravity) at which collisions are checked."""
    broad_phase: bool = True
    """Decide easy pairs with vectorised bounding-box tests; False = pybullet for every pair (reference)."""
    native: bool = True
    """Check upright targets with the compiled pass (sim/_native.c); False: the numpy path (its
    reference; the verdicts are the same)."""
    reach_tolerance: float = 0.01
    """IK solutions whose end effector misses the goal by more than this (metres) count as unreachable."""

    # Execution (pick-and-place)
    grasp_depth: float = 0.03
    """How far below the object's top the grasp point lies (at most half the object's height)."""
    approach_height: float = 0.12
    """Height above the grasp point of the approach and retreat poses."""
    place_tolerance: float = 0.01
    """An execution is "off_target" when the object ends farther than this from the planned position."""
    settle_steps: int = 120
    """Physics steps after a person's move or a release, for the object to come to rest."""
