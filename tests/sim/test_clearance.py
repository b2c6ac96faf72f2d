"""Bullet's rounded prisms: the distances sim.clearance computes are the ones pybullet reports."""

import numpy as np
import pytest

from agent.core.world import SceneObject, yaw_quat
from sim import bodies, clearance
from sim import client as sim_client


@pytest.fixture(scope="module")
def bullet():
    c, _ = sim_client.connect(gui=False)
    yield c
    sim_client.disconnect(c)


def _random_object(rng: np.random.Generator, name: str) -> SceneObject:
    shape = str(rng.choice(["box", "cylinder", "sphere"]))
    size = tuple(float(v) for v in rng.uniform(0.01, 0.25, 3))
    if shape == "cylinder":
        size = (size[0], size[0], size[2])
    if shape == "sphere":
        size = (size[0],) * 3
    flip = rng.random() < 0.2  # upside down is upright too
    yaw = float(rng.uniform(-np.pi, np.pi))
    orientation = yaw_quat(yaw)
    if flip:
        x, y, z, w = orientation
        orientation = (w, z, -y, -x)  # yaw * a half turn about x
    position = tuple(float(v) for v in rng.uniform([-0.15, -0.15, 0.0], [0.15, 0.15, 0.2]))
    return SceneObject(name, shape, size, position, orientation)


def _pybullet_distance(c, a: SceneObject, b: SceneObject) -> float:
    ids = [bodies.create_object(c, o, static=True, visual=False) for o in (a, b)]
    try:
        points = c.getClosestPoints(ids[0], ids[1], 1.0)
        return min(pt[8] for pt in points)
    finally:
        for i in ids:
            c.removeBody(i)


def _distance(a: SceneObject, b: SceneObject) -> float:
    pa, pb = clearance.prisms([a]), clearance.prisms([b])
    x, y, z = (np.array([v]) for v in a.position)
    return float(clearance.distance(pa, x, y, z, pb)[0])


def test_distances_of_separate_upright_objects_are_pybullets(bullet):
    # Exact for flat faces and spheres; on a cylinder's curved side pybullet's GJK stops up to
    # 2.4e-5 m long (measured on 3,000 pairs), which the feasibility check's BAND covers 4 times.
    rng = np.random.default_rng(3)
    checked = 0
    while checked < 300:
        a, b = _random_object(rng, "a"), _random_object(rng, "b")
        theirs = _pybullet_distance(bullet, a, b)
        if theirs <= 0.0:
            continue  # interpenetrating: only the sign counts (next test)
        tolerance = clearance.BAND / 2 if "cylinder" in (a.shape, b.shape) else 1e-12
        assert _distance(a, b) == pytest.approx(theirs, abs=tolerance), (a, b)
        checked += 1


def test_interpenetrating_objects_have_a_negative_distance(bullet):
    rng = np.random.default_rng(4)
    checked = 0
    while checked < 100:
        a, b = _random_object(rng, "a"), _random_object(rng, "b")
        if _pybullet_distance(bullet, a, b) > -1e-4:
            continue
        assert _distance(a, b) < 0.0
        checked += 1


def test_box_corners_are_rounded_by_the_bullet_margin():
    a = SceneObject("a", "box", (0.1, 0.1, 0.1), (0.0, 0.0, 0.05))
    b = SceneObject("b", "box", (0.1, 0.1, 0.1), (0.11, 0.11, 0.05))
    square_corners = np.hypot(0.01, 0.01)
    rounding = 2 * clearance.BULLET_MARGIN * (np.sqrt(2) - 1)
    assert _distance(a, b) == pytest.approx(square_corners + rounding, abs=1e-12)


def test_a_turned_target_is_measured_at_its_turned_footprint():
    target = SceneObject("t", "box", (0.2, 0.02, 0.05), (0.0, 0.0, 0.025))
    wall = SceneObject("w", "box", (0.02, 0.3, 0.05), (0.15, 0.0, 0.025))
    turned = clearance.turned(clearance.prisms([target]), np.array([0.0, np.pi / 2]))
    zero = np.zeros(2)
    d = clearance.distance(turned, zero, zero, zero + 0.025, clearance.prisms([wall, wall]))
    # lengthwise it reaches to 0.1, 4 cm from the wall's face at 0.14; crosswise to 0.01
    assert d == pytest.approx([0.04, 0.13], abs=1e-12)


def test_tilted_objects_are_left_to_pybullet():
    lying = SceneObject("can", "cylinder", (0.06, 0.06, 0.12), (0.0, 0.0, 0.03), (0.0, 0.7071068, 0.0, 0.7071068))
    assert not clearance.upright(lying)
    assert clearance.upright(SceneObject("ball", "sphere", (0.07,) * 3, (0.0, 0.0, 0.035), (0.3, 0.1, 0.2, 0.93)))


def test_with_a_cutoff_near_pairs_stay_exact_and_far_ones_stay_beyond_it():
    rng = np.random.default_rng(5)
    objects = [_random_object(rng, f"o{i}") for i in range(400)]
    a, b = clearance.prisms(objects[:200]), clearance.prisms(objects[200:])
    x, y, z = (np.array([o.position[i] for o in objects[:200]]) for i in range(3))
    exact = clearance.distance(a, x, y, z, b)
    cut = clearance.distance(a, x, y, z, b, cutoff=0.05)
    near = exact <= 0.05
    assert 20 < near.sum() < 180
    np.testing.assert_array_equal(cut[near], exact[near])
    assert (cut[~near] > 0.05).all() and (cut[~near] <= exact[~near] + 1e-15).all()


def test_the_core_is_inside_the_target_at_every_yaw():
    rng = np.random.default_rng(6)
    for _ in range(50):
        target, other = _random_object(rng, "t"), _random_object(rng, "o")
        yaws = rng.uniform(-np.pi, np.pi, 8)
        prism = clearance.prisms([target])
        x, y, z = (np.full(8, v) for v in target.position)
        others = clearance.prisms([other] * 8)
        at_yaws = clearance.distance(clearance.turned(prism, yaws), x, y, z, others)
        core = clearance.distance(clearance.core(prism)[np.zeros(8, int)], x, y, z, others)
        assert (core >= at_yaws - 1e-12).all()


def test_objects_too_thin_for_the_bullet_margin_are_left_to_pybullet():
    foil = SceneObject("foil", "box", (0.1, 0.1, 0.0015), (0.0, 0.0, 0.00075))
    assert not clearance.upright(foil)
