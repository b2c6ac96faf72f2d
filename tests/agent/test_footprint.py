"""Footprints and the contact distance s(phi) of the size-aware frame."""

import math

import numpy as np
import pytest

from agent.core.world import SceneObject, yaw_quat
from agent.model.footprint import ContactDistance, footprint


def box(name, size, position=(0.0, 0.0, 0.05), yaw=0.0):
    return SceneObject(name, "box", size, position, yaw_quat(yaw))


def test_two_axis_aligned_boxes_touch_at_the_sum_of_their_half_widths():
    s = ContactDistance(box("ref", (0.2, 0.1, 0.1)), box("t", (0.06, 0.04, 0.1)))
    np.testing.assert_allclose(s(np.array([0.0, math.pi / 2, math.pi, -math.pi / 2])), [0.13, 0.07, 0.13, 0.07])


def test_a_rotated_box_is_exact():
    # a square turned by 45 degrees reaches half its diagonal along x
    s = ContactDistance(box("ref", (0.1, 0.1, 0.1), yaw=math.pi / 4), box("t", (0.02, 0.02, 0.1)))
    assert s(np.array([0.0]))[0] == pytest.approx(0.05 * math.sqrt(2) + 0.01)


def test_round_objects_touch_at_the_sum_of_their_radii_to_within_half_a_percent():
    ref = SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.0, 0.0, 0.01))
    cup = SceneObject("cup", "cylinder", (0.08, 0.08, 0.1), (0.3, 0.0, 0.05))
    s = ContactDistance(ref, cup)(np.linspace(-math.pi, math.pi, 37))
    assert np.all(s >= 0.16 - 1e-12) and np.all(s <= 0.16 * 1.005)


def test_the_contact_distance_does_not_depend_on_where_the_objects_stand():
    a = ContactDistance(box("ref", (0.2, 0.1, 0.1)), box("t", (0.06, 0.04, 0.1)))
    b = ContactDistance(box("ref", (0.2, 0.1, 0.1), (0.3, -0.2, 0.05)), box("t", (0.06, 0.04, 0.1), (-0.4, 0.1, 0.05)))
    phi = np.linspace(-3, 3, 11)
    np.testing.assert_allclose(a(phi), b(phi))


def test_footprints_are_counter_clockwise():
    poly = footprint(box("b", (0.2, 0.1, 0.1)))
    area = 0.5 * np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
    assert area == pytest.approx(0.02)


def _at(s: ContactDistance, azimuth: np.ndarray, gap: np.ndarray) -> np.ndarray:
    rho = s.centre_distance(azimuth, gap)
    return np.stack([rho * np.cos(azimuth), rho * np.sin(azimuth)], axis=1)


def test_the_footprint_gap_is_the_shortest_distance_between_the_footprints():
    from sim import geometry

    ref, target = box("ref", (0.24, 0.16, 0.02), yaw=0.3), box("t", (0.08, 0.05, 0.1), yaw=-0.7)
    s = ContactDistance(ref, target)
    xy = np.array([[0.3, 0.2], [-0.25, 0.05], [0.02, -0.3]])
    expected = [geometry.footprint_distance(box("t", (0.08, 0.05, 0.1), (x, y, 0.05), yaw=-0.7), ref) for x, y in xy]
    np.testing.assert_allclose(s.gap(xy), expected, atol=1e-12)


def test_a_corner_gap_is_shorter_than_the_gap_along_the_ray():
    # diagonally off a square's corner, the footprints are closest corner to corner
    s = ContactDistance(box("ref", (0.1, 0.1, 0.1)), box("t", (0.1, 0.1, 0.1)))
    xy = np.array([[0.2, 0.2]])
    assert s.gap(xy)[0] == pytest.approx(0.1 * math.sqrt(2))
    assert s.gap(xy)[0] < math.hypot(0.2, 0.2) - s(np.array([math.pi / 4]))[0] + 1e-12


def test_placing_at_a_gap_and_measuring_it_again_gives_the_gap_back():
    rng = np.random.default_rng(0)
    s = ContactDistance(box("ref", (0.24, 0.16, 0.02), yaw=0.3), SceneObject("cup", "cylinder", (0.08, 0.08, 0.1), (0, 0, 0.05)))
    azimuth, gap = rng.uniform(-math.pi, math.pi, 200), rng.uniform(-0.02, 0.3, 200)
    np.testing.assert_allclose(s.gap(_at(s, azimuth, gap)), gap, atol=1e-12)


def test_a_zero_gap_is_the_contact_distance():
    s = ContactDistance(box("ref", (0.2, 0.1, 0.1)), box("t", (0.06, 0.04, 0.1), yaw=0.4))
    phi = np.linspace(-3, 3, 13)
    np.testing.assert_allclose(s.centre_distance(phi, np.zeros(13)), s(phi))
