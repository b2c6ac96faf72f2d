"""The pure maths of the GUI's mouse drag (sim/drag_geometry.py): rays, planes, carrying upright."""

import math

import numpy as np
import pytest

from agent.core.world import Scene, SceneObject, quat_to_matrix, yaw_quat
from sim import drag_geometry as dg

SIZE = (1024, 768)


def look_at(eye, target, up=(0.0, 0.0, 1.0)):
    """An OpenGL view matrix as pybullet's computeViewMatrix gives it: 16 floats, column-major."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    f = (target - eye) / np.linalg.norm(target - eye)
    s = np.cross(f, up) / np.linalg.norm(np.cross(f, up))
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m.T.ravel().tolist()


def perspective(fov_deg, aspect, near=0.01, far=100.0):
    """An OpenGL projection matrix as pybullet's computeProjectionMatrixFOV gives it: 16 floats, column-major."""
    t = 1.0 / math.tan(math.radians(fov_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = t / aspect, t
    m[2, 2], m[2, 3], m[3, 2] = (far + near) / (near - far), 2 * far * near / (near - far), -1.0
    return m.T.ravel().tolist()


EYE = (0.6, -0.9, 1.1)
VIEW = look_at(EYE, (0.05, 0.05, 0.0))
PROJ = perspective(60.0, SIZE[0] / SIZE[1])


def pixel_of(point):
    clip = dg.gl_matrix(PROJ) @ dg.gl_matrix(VIEW) @ np.r_[point, 1.0]
    ndc = clip[:3] / clip[3]
    return (ndc[0] + 1) / 2 * SIZE[0], (1 - ndc[1]) / 2 * SIZE[1]


def test_gl_matrix_reads_pybullets_column_major_floats():
    m = dg.gl_matrix(list(range(16)))
    assert m[0].tolist() == [0, 4, 8, 12] and m[:, 3].tolist() == [12, 13, 14, 15]


def test_pixel_ray_through_the_window_centre_points_at_the_camera_target():
    origin, direction = dg.pixel_ray((SIZE[0] / 2, SIZE[1] / 2), SIZE, VIEW, PROJ)
    to_target = np.subtract((0.05, 0.05, 0.0), EYE)
    assert direction == pytest.approx(to_target / np.linalg.norm(to_target), abs=1e-9)


@pytest.mark.parametrize("point", [(0.2, -0.1, 0.05), (-0.4, 0.3, 0.0), (0.0, 0.0, 0.3)])
def test_pixel_ray_passes_through_the_point_seen_at_that_pixel(point):
    origin, direction = dg.pixel_ray(pixel_of(point), SIZE, VIEW, PROJ)
    offset = np.subtract(point, origin)
    assert np.linalg.norm(offset - (offset @ direction) * direction) < 1e-9


def test_pixel_ray_starts_at_the_near_plane_in_front_of_the_eye():
    origin, direction = dg.pixel_ray((100.0, 600.0), SIZE, VIEW, PROJ)
    assert np.linalg.norm(np.subtract(origin, EYE)) < 0.05 and direction @ np.subtract(origin, EYE) > 0
    assert np.linalg.norm(direction) == pytest.approx(1.0)


def test_pixel_rows_grow_downwards_so_a_lower_pixel_looks_lower():
    _, high = dg.pixel_ray((512, 100), SIZE, VIEW, PROJ)
    _, low = dg.pixel_ray((512, 700), SIZE, VIEW, PROJ)
    assert low[2] < high[2]


def test_ray_plane_meets_the_plane_at_its_height():
    point = dg.ray_plane(np.array([0.0, 0.0, 1.0]), np.array([0.6, 0.0, -0.8]), 0.2)
    assert point == pytest.approx([0.6, 0.0, 0.2])


def test_ray_plane_is_none_for_a_ray_parallel_to_the_plane():
    assert dg.ray_plane(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), 0.0) is None


def test_ray_plane_is_none_for_a_plane_behind_the_ray():
    assert dg.ray_plane(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.6, 0.8]), 0.0) is None


def test_upright_keeps_the_yaw_of_an_object_already_upright():
    q = yaw_quat(0.7)
    assert quat_to_matrix(dg.upright(q, (0, 0, 0, 1))) == pytest.approx(quat_to_matrix(q), abs=1e-9)


def test_upright_stands_a_leaning_object_up_with_its_heading_kept():
    lean = np.array([math.sin(0.15), 0.0, 0.0, math.cos(0.15)])  # 17 degrees about x
    yaw = np.array(yaw_quat(1.0))
    # yaw first, then lean: the leaning object still faces (about) yaw 1.0
    x1, y1, z1, w1 = lean
    x2, y2, z2, w2 = yaw
    q = (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
         w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)
    r = quat_to_matrix(dg.upright(q, (0, 0, 0, 1)))
    assert r[:, 2] == pytest.approx([0, 0, 1], abs=1e-9)
    assert math.atan2(r[1, 0], r[0, 0]) == pytest.approx(1.0, abs=0.05)


def test_upright_stands_an_object_lying_on_its_side_back_up():
    on_side = (math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4))  # 90 degrees about x
    assert quat_to_matrix(dg.upright(on_side, (0, 0, 0, 1)))[:, 2] == pytest.approx([0, 0, 1], abs=1e-9)


def test_upright_measures_up_by_the_axis_that_was_up_in_the_scene():
    side_up = (math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4))  # a box set up lying on its side
    r = quat_to_matrix(dg.upright(side_up, side_up))
    assert r == pytest.approx(quat_to_matrix(side_up), abs=1e-9)


def test_upright_gives_an_upside_down_object_its_scene_orientation():
    upside_down = (1.0, 0.0, 0.0, 0.0)
    assert dg.upright(upside_down, yaw_quat(0.3)) == pytest.approx(yaw_quat(0.3))


CUP = SceneObject("cup", "cylinder", (0.08, 0.08, 0.1), (-0.25, -0.1, 0.05))
PLATE = SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.0, 0.0, 0.01))
SCENE = Scene((PLATE, CUP), table_size=(1.0, 0.7))


def test_carry_height_over_the_bare_table_is_lift_above_it():
    assert dg.carry_height(SCENE, "cup", (-0.3, 0.2), lift=0.02) == pytest.approx(0.02 + 0.05)


def test_carry_height_over_another_object_clears_its_top():
    assert dg.carry_height(SCENE, "cup", (0.0, 0.0), lift=0.02) == pytest.approx(0.02 + 0.02 + 0.05)


def test_carry_height_counts_an_object_the_footprint_only_overlaps():
    edge = (0.12 + 0.03, 0.0)  # the cup's centre is beside the plate, its side over the plate's rim
    assert dg.carry_height(SCENE, "cup", edge, lift=0.02) == pytest.approx(0.02 + 0.02 + 0.05)


def test_carry_height_beyond_the_table_edge_stays_at_table_height():
    assert dg.carry_height(SCENE, "cup", (-0.9, 0.0), lift=0.02) == pytest.approx(0.02 + 0.05)
