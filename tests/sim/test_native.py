"""The compiled check (sim/_native.c) gives the numpy path's verdicts and resting positions, bit for bit."""

import numpy as np
import pytest

from agent.core.ports import Reason
from agent.core.world import Scene, SceneObject, Task
from sim import SimConfig, random_scene
from sim.feasibility import FeasibilityChecker
from tests.sim.points import around


@pytest.fixture(scope="module")
def numpy_path():
    checker = FeasibilityChecker(SimConfig(native=False))
    yield checker
    checker.shutdown()


def candidates(rng: np.random.Generator, scene: Scene, n: int) -> np.ndarray:
    """Anywhere on and beyond the table, rings around objects where the margin decides, and broken values."""
    anywhere = np.column_stack([rng.uniform(-0.7, 0.7, n), rng.uniform(-0.5, 0.5, n), rng.uniform(0, 0.3, n)])
    ring = around(rng, np.array([o.position for o in scene.objects])[rng.integers(0, len(scene), n)], (0.0, 0.2))
    broken = np.array([[np.nan, 0.0, 0.0], [0.1, np.inf, 0.0], [0.0, 0.0, np.nan], [-np.inf, np.nan, 0.0]])
    return np.vstack([anywhere, ring, broken])


@pytest.mark.parametrize("relation", ["close_to", "right_of", "on_top_of"])
def test_compiled_check_equals_the_numpy_path_on_random_scenes(world, numpy_path, relation):
    assert world.config.native
    rng = np.random.default_rng(5)
    seen: list[Reason] = []
    for _ in range(12):
        scene = random_scene(rng, (3, 9))
        task = Task(scene, relation, scene.objects[0].name, (scene.objects[1].name,))
        pos = candidates(rng, scene, 150)
        fast, reference = world.check(task, pos), numpy_path.check(task, pos)
        assert fast.reasons == reference.reasons
        np.testing.assert_array_equal(fast.positions, reference.positions)
        np.testing.assert_array_equal(fast.feasible, reference.feasible)
        seen += fast.reasons
    if relation == "on_top_of":  # anywhere but the reference's top is unstable
        expected = {Reason.OK, Reason.OFF_TABLE, Reason.UNSTABLE}
    else:
        expected = {Reason.OK, Reason.COLLISION, Reason.OFF_TABLE, Reason.UNREACHABLE}
    assert expected <= set(seen)


def test_a_tilted_target_is_checked_by_the_numpy_path(world, numpy_path):
    lying = SceneObject("can", "cylinder", (0.06, 0.06, 0.16), (0.1, 0.0, 0.03), (0.0, 0.3826834, 0.0, 0.9238795))
    milk = SceneObject("milk", "box", (0.07, 0.07, 0.20), (-0.2, 0.0, 0.10))
    task = Task(Scene((milk, lying)), "right_of", "can", ("milk",))
    pos = np.array([[-0.1, 0.0, 0.0], [0.05, 0.0, 0.0], [0.9, 0.0, 0.0]])
    fast, reference = world.check(task, pos), numpy_path.check(task, pos)
    assert fast.reasons == reference.reasons == [Reason.COLLISION, Reason.OK, Reason.OFF_TABLE]


def test_a_verdict_code_outside_the_table_is_refused():
    from sim import _native

    assert _native.lookup(np.array([1, 0], np.int32), ("a", "b")) == ["b", "a"]
    with pytest.raises(ValueError, match="code 2"):
        _native.lookup(np.array([0, 2], np.int32), ("a", "b"))


def test_an_object_with_a_nan_coordinate_gets_the_numpy_paths_verdicts(world, numpy_path):
    can = SceneObject("can", "cylinder", (0.06, 0.06, 0.12), (float("nan"), 0.0, 0.06))
    tea = SceneObject("tea", "box", (0.12, 0.07, 0.07), (-0.3, -0.2, 0.035))
    task = Task(Scene((can, tea)), "close_to", "tea", ("can",))
    pos = np.array([[0.1, 0.0, 0.0], [-0.2, 0.05, 0.0]])
    assert world.check(task, pos).reasons == numpy_path.check(task, pos).reasons


def test_positions_of_another_shape_are_refused(world):
    scene = random_scene(np.random.default_rng(0), (3, 4))
    task = Task(scene, "close_to", scene.objects[0].name, (scene.objects[1].name,))
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        world.check(task, np.zeros((2, 3, 1)))


@pytest.mark.parametrize("nodes", [(1, 4), (0, 7), (-1, -4), (1, 2**30), (2.5, 4)])
def test_a_reach_grid_without_two_whole_nodes_per_axis_is_refused_not_read(nodes):
    from sim import _native

    prism = np.array([0, 0, 1, 0, 0.029, 0.029, 1, 0, 0.029, 0.001], float)
    scalars = np.array([0.6, 0.4, 0.03, 0.03, 0.03, 1e-9, 0, -2, 0.025, 1e-4, -1, 0.03, 0.03, 0.03], float)
    reach = np.array([0, -0.45, 0, 0.0, 0.02, 1.0, -0.04, 0.04, 0.64, -3.2, 3.2, np.pi / 2, 0.03, 0.12, *nodes], float)
    ok = np.ones(4, np.uint8)  # refused before the grid is read, whatever its length
    with pytest.raises(ValueError, match="reach"):
        _native.check(scalars, np.zeros((0, 16)), reach, ok, np.zeros((0, 17)), np.full((1, 3), 0.03), prism[None],
                      prism.copy(), np.zeros((1, 3)), np.empty(1, np.int32), np.empty((1, 3)))
