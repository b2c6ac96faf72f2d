"""The pure geometry the person and the scene generator use agrees with pybullet's distances."""

import numpy as np
import pytest

from agent.core.world import SceneObject, yaw_quat
from sim import bodies, geometry
from sim import client as sim_client


@pytest.fixture(scope="module")
def client():
    c, _ = sim_client.connect()
    yield c
    sim_client.disconnect(c)


def random_object(rng, name):
    shape = ["box", "cylinder"][int(rng.integers(2))]
    sx, sy, sz = rng.uniform(0.02, 0.25, 3)
    size = (sx, sy, sz) if shape == "box" else (sx, sx, sz)
    pos = (rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), sz / 2 + rng.uniform(0, 0.1))
    return SceneObject(name, shape, size, pos, yaw_quat(rng.uniform(-np.pi, np.pi)))


def _outline(obj, n=150):
    """Dense points on an upright object's footprint outline (the slow, obvious reference)."""
    if obj.shape == "cylinder":
        t = np.linspace(0, 2 * np.pi, 4 * n)
        return np.asarray(obj.position[:2]) + obj.size[0] / 2 * np.c_[np.cos(t), np.sin(t)]
    hx, hy = obj.size[0] / 2, obj.size[1] / 2
    s = np.linspace(-1, 1, n)
    local = np.r_[np.c_[s * hx, np.full(n, hy)], np.c_[s * hx, np.full(n, -hy)], np.c_[np.full(n, hx), s * hy], np.c_[np.full(n, -hx), s * hy]]
    return np.asarray(obj.position[:2]) + local @ geometry.rotation(obj)[:2, :2].T


def _vertical_gap(a, b):
    la, ha = geometry.aabb(a)
    lb, hb = geometry.aabb(b)
    return max(0.0, la[2] - hb[2], lb[2] - ha[2])


def test_footprint_distance_is_exact_against_brute_force():
    rng = np.random.default_rng(0)
    for _ in range(60):
        a, b = random_object(rng, "a"), random_object(rng, "b")
        pa, pb = _outline(a), _outline(b)
        brute = np.sqrt(((pa[:, None] - pb[None]) ** 2).sum(-1)).min()
        ours = geometry.footprint_distance(a, b)
        if ours > 0:
            assert ours == pytest.approx(brute, abs=1e-4)


def test_prism_distance_matches_pybullet_within_its_gjk_tolerance(client):
    # pybullet's GJK over-reports distances of turned boxes by up to about a millimetre
    # (checked against brute force above); ours is exact, so never larger than pybullet's.
    rng = np.random.default_rng(0)
    compared = 0
    for _ in range(150):
        a, b = random_object(rng, "a"), random_object(rng, "b")
        ia, ib = bodies.create_object(client, a, static=True), bodies.create_object(client, b, static=True)
        pts = client.getClosestPoints(ia, ib, 0.5)
        client.removeBody(ia)
        client.removeBody(ib)
        if not pts or min(pt[8] for pt in pts) <= 0:
            continue
        theirs, ours = min(pt[8] for pt in pts), geometry.object_distance(a, b)
        assert theirs - 1.5e-3 <= ours <= theirs + 1e-5
        compared += 1
    assert compared > 50


def test_supports_find_the_highest_top_under_a_point():
    from agent.core.world import Scene

    plate = SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.0, 0.0, 0.01))
    book = SceneObject("book", "box", (0.15, 0.21, 0.03), (0.0, 0.0, 0.035), yaw_quat(np.pi / 2))
    scene = Scene((plate, book))
    index, height = geometry.supports(scene, np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1], [0.3, 0.0]]))
    assert index.tolist() == [1, 1, 0, -1]  # turned, the book reaches 0.105 along x and 0.075 along y
    np.testing.assert_allclose(height, [0.05, 0.05, 0.02, 0.0])


def test_distinct_yaws_skip_rotations_the_shape_cannot_tell_apart():
    cup = SceneObject("cup", "cylinder", (0.08, 0.08, 0.1), (0, 0, 0.05))
    tea = SceneObject("tea", "box", (0.12, 0.07, 0.07), (0, 0, 0.035))
    assert len(geometry.distinct_yaws(cup, 8)) == 1 and len(geometry.distinct_yaws(tea, 8)) == 4
