"""The cylindrical frame about the references (paper §4.1): anchoring, scaling, frame modes, round-trips."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agent.model.frame import FrameConfig, frame_for, wrap_angle
from agent.core.relations import DEFAULT_RELATIONS, FrameMode, RelationRegistry
from agent.core.world import Scene, Task
from tests.agent.helpers import box, table_scene, task
from tests.strategies import finite, tasks

REL = RelationRegistry()
CONFIGS = [FrameConfig(), FrameConfig("max_half_extent"), FrameConfig("none", "none")]
points = st.lists(st.tuples(*[st.floats(-1.0, 1.0, **finite)] * 3), min_size=1, max_size=8).map(np.array)


def test_origin_is_the_bottom_centre_of_the_references_box():
    frame = frame_for(task("right_of"), REL["right_of"])
    np.testing.assert_allclose(frame.origin, [-0.15, 0.10, 0.0])


def test_origin_encloses_all_references():
    t = task("between", references=("plate", "milk"))
    frame = frame_for(t, REL["between"])
    # plate spans x [-0.27, -0.03], y [-0.02, 0.22]; milk spans x [0.265, 0.335], y [0.165, 0.235]
    np.testing.assert_allclose(frame.origin, [(-0.27 + 0.335) / 2, (-0.02 + 0.235) / 2, 0.0])


def test_radius_is_scaled_by_half_the_horizontal_diagonal_and_height_by_the_box_height():
    frame = frame_for(task("right_of"), REL["right_of"])
    assert frame.radius_scale == pytest.approx(0.5 * math.hypot(0.24, 0.24))
    assert frame.height_scale == pytest.approx(0.02)
    r, phi, h = frame.to_cylindrical(np.array([[-0.15 + 0.12, 0.10, 0.02]]))[0]
    assert (r, phi, h) == pytest.approx((0.12 / (0.5 * math.hypot(0.24, 0.24)), 0.0, 1.0))


def test_absolute_azimuth_is_zero_along_plus_x_and_a_quarter_turn_behind():
    frame = frame_for(task("behind"), REL["behind"])
    phis = frame.to_cylindrical(np.array([[0.5, 0.10, 0.0], [-0.15, 0.5, 0.0], [-0.5, 0.10, 0.0]]))[:, 1]
    np.testing.assert_allclose(phis, [0.0, math.pi / 2, -math.pi])


def test_toward_target_azimuth_points_at_the_targets_initial_position():
    t = task("close_to", table_scene(cup=(-0.15, -0.30)))  # cup straight in front of the plate
    frame = frame_for(t, REL["close_to"])
    assert frame.azimuth_offset == pytest.approx(-math.pi / 2)
    assert frame.to_cylindrical(t.scene.position("cup")[None])[0, 1] == pytest.approx(0.0)
    assert frame.radius_scale == pytest.approx(0.5 * math.hypot(0.24, 0.24))


def test_relative_radius_is_one_at_the_targets_initial_position():
    t = task("closer", table_scene(cup=(0.25, 0.40)))
    frame = frame_for(t, REL["closer"])
    r, phi, _ = frame.to_cylindrical(t.scene.position("cup")[None])[0]
    assert (r, phi) == pytest.approx((1.0, 0.0))
    assert frame.radius_scale == pytest.approx(math.hypot(0.40, 0.30))


def test_a_target_starting_on_the_axis_falls_back_to_plus_x_and_the_minimum_scale():
    t = task("closer", table_scene(cup=(-0.15, 0.10)))
    frame = frame_for(t, REL["closer"], FrameConfig(min_scale=0.01))
    assert frame.azimuth_offset == 0.0 and frame.radius_scale == 0.01


def test_tiny_references_are_floored_at_the_minimum_scale():
    scene = Scene((box("cup", 0.1, 0.1), box("pin", 0.0, 0.0, size=(0.002, 0.002, 0.001))))
    frame = frame_for(Task(scene, "right_of", "cup", ("pin",)), REL["right_of"], FrameConfig(min_scale=0.02))
    assert frame.radius_scale == 0.02 and frame.height_scale == 0.02


def test_unscaled_frame_measures_metres():
    frame = frame_for(task("right_of"), REL["right_of"], FrameConfig("none", "none"))
    assert frame.to_cylindrical(np.array([[0.05, 0.10, 0.3]]))[0] == pytest.approx((0.2, 0.0, 0.3))


def test_unknown_scale_names_are_rejected():
    with pytest.raises(ValueError, match="radius_scale"):
        FrameConfig(radius_scale="diameter")


def test_every_relation_declares_a_frame_mode():
    modes = {s.id: s.frame_mode for s in DEFAULT_RELATIONS}
    assert modes["close_to"] is FrameMode.TOWARD_TARGET and modes["other_side"] is FrameMode.RELATIVE
    assert modes["right_of"] is FrameMode.ABSOLUTE


@settings(max_examples=60, deadline=None)
@given(tasks(), points, st.sampled_from(CONFIGS))
def test_world_to_cylindrical_to_world_round_trips(t, pts, config):
    frame = frame_for(t, REL[t.relation], config)
    np.testing.assert_allclose(frame.to_world(frame.to_cylindrical(pts)), pts, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(tasks(), st.lists(st.tuples(st.floats(1e-3, 5.0, **finite), st.floats(-math.pi, math.pi, **finite),
                                   st.floats(-3.0, 3.0, **finite)), min_size=1, max_size=8).map(np.array))
def test_cylindrical_to_world_to_cylindrical_round_trips_off_the_axis(t, coords):
    frame = frame_for(t, REL[t.relation])
    back = frame.to_cylindrical(frame.to_world(coords))
    np.testing.assert_allclose(back[:, [0, 2]], coords[:, [0, 2]], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(wrap_angle(back[:, 1] - coords[:, 1]), 0.0, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(tasks(), points, st.tuples(st.floats(-0.3, 0.3, **finite), st.floats(-0.3, 0.3, **finite)))
def test_moving_the_whole_scene_sideways_leaves_the_coordinates_unchanged(t, pts, shift):
    moved = Scene(tuple(o.moved(np.add(o.position, (*shift, 0.0))) for o in t.scene))
    spec = REL[t.relation]
    a = frame_for(t, spec).to_cylindrical(pts)
    b = frame_for(Task(moved, t.relation, t.target, t.references), spec).to_cylindrical(pts + (*shift, 0.0))
    np.testing.assert_allclose(a[:, [0, 2]], b[:, [0, 2]], atol=1e-9)
    np.testing.assert_allclose(wrap_angle(a[:, 1] - b[:, 1]) * a[:, 0], 0.0, atol=1e-7)


def test_azimuths_lie_in_minus_pi_to_pi():
    frame = frame_for(task("close_to"), REL["close_to"])
    rng = np.random.default_rng(0)
    phi = frame.to_cylindrical(rng.uniform(-1, 1, (500, 3)))[:, 1]
    assert phi.min() >= -math.pi and phi.max() < math.pi


def test_an_angle_a_hair_below_minus_pi_wraps_to_minus_pi_not_plus_pi():
    below = np.nextafter(-math.pi, -4.0)
    assert -math.pi <= float(wrap_angle(below)) < math.pi
    assert float(wrap_angle(math.pi)) == -math.pi
