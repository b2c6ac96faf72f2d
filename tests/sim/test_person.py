"""The simulated person: its ground truth of each relation, and demonstrations that satisfy it."""

import numpy as np
import pytest

from agent.core.relations import DEFAULT_RELATIONS
from agent.core.world import Scene, SceneObject, Task
from sim import geometry, random_scene
from sim.demos import make_task
from sim.person import PersonConfig, SimulatedPerson

PERSON = SimulatedPerson()
PLATE = SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.0, 0.0, 0.01))
CUP = SceneObject("cup", "cylinder", (0.08, 0.08, 0.10), (-0.3, -0.2, 0.05))
MILK = SceneObject("milk", "box", (0.07, 0.07, 0.20), (0.3, 0.1, 0.10))
BOWL = SceneObject("bowl", "cylinder", (0.15, 0.15, 0.06), (0.0, -0.25, 0.03))
SCENE = Scene((PLATE, CUP, MILK, BOWL))


def judged(relation, x, y, z=0.05, refs=("plate",)):
    return PERSON.judge(Task(SCENE, relation, "cup", refs), (x, y, z))


@pytest.mark.parametrize(
    "relation, x, y, expected",
    [
        ("right_of", 0.22, 0.0, True),
        ("right_of", 0.22, 0.15, True),  # 34 degrees off +x
        ("right_of", 0.18, 0.22, False),  # 51 degrees off +x
        ("right_of", 0.40, 0.0, False),  # gap 0.24 > 0.20
        ("right_of", -0.22, 0.0, False),
        ("left_of", -0.22, 0.0, True),
        ("behind", 0.0, 0.22, True),
        ("in_front_of", 0.0, -0.22, True),
        ("in_front_of", 0.0, 0.22, False),
    ],
)
def test_directional_relations(relation, x, y, expected):
    assert judged(relation, x, y) is expected


def test_close_to_is_a_small_gap_in_any_direction():
    assert judged("close_to", -0.2, 0.0) and judged("close_to", 0.0, 0.2)
    assert not judged("close_to", 0.3, 0.0)  # gap 0.14


def test_far_from_needs_distance_and_gap():
    assert judged("far_from", -0.42, 0.15) and not judged("far_from", 0.3, 0.0)


def test_between_is_near_the_middle_of_the_segment():
    refs = ("plate", "milk")  # from (0, 0) to (0.3, 0.1)
    assert judged("between", 0.15, 0.05, refs=refs)
    assert not judged("between", 0.28, 0.093, refs=refs)  # t > 0.75
    assert not judged("between", 0.12, 0.16, refs=refs)  # 0.12 off the line


def test_among_is_near_the_centroid():
    refs = ("plate", "milk", "bowl")  # centroid (0.1, -0.05)
    assert judged("among", 0.1, -0.05, refs=refs)
    assert not judged("among", 0.3, -0.25, refs=refs)


def test_closer_and_farther_compare_with_the_initial_distance():
    # the cup starts 0.36 m from the plate
    assert judged("closer", -0.2, 0.0) and not judged("closer", -0.3, 0.0)
    assert judged("farther", 0.45, 0.25) and not judged("farther", 0.3, 0.2)


def test_other_side_flips_the_direction():
    assert judged("other_side", 0.3, 0.2)  # straight across
    assert not judged("other_side", -0.3, 0.2)  # 90 degrees round
    assert not judged("other_side", 0.06, 0.04)  # across but far too close (< 0.5 x initial)


def test_on_top_of_rests_on_the_reference():
    assert judged("on_top_of", 0.05, 0.02, z=0.07)
    assert not judged("on_top_of", 0.05, 0.02, z=0.05)  # inside the plate
    assert not judged("on_top_of", 0.2, 0.0, z=0.07)  # beside it


def test_placements_hovering_above_the_table_are_not_judged_placed():
    assert not judged("right_of", 0.22, 0.0, z=0.2)


def test_a_relation_without_ground_truth_is_never_satisfied():
    assert not PERSON.knows("next_to") and not judged("next_to", 0.22, 0.0)


@pytest.mark.parametrize("spec", DEFAULT_RELATIONS, ids=lambda s: s.id)
def test_demonstrations_satisfy_the_persons_own_judge(world, spec):
    rng = np.random.default_rng(5)
    done = 0
    for _ in range(60):
        scene = random_scene(rng)
        task = make_task(scene, spec, PERSON, rng)
        if task is None:
            continue
        world.reset(scene)
        final = PERSON.demonstrate(world, task, rng)
        if final is None:
            continue
        target = final.get(task.target)
        assert PERSON.judge(task, target.position)
        assert scene.moved_objects(final, tolerance=0.003) == [task.target]
        others = [o for o in final.objects if o.name not in (task.target, *(task.references if spec.id == "on_top_of" else ()))]
        assert all(geometry.object_distance(target, o) >= PERSON.config.margin - 0.003 for o in others)
        done += 1
        if done == 2:
            break
    assert done == 2


def test_the_person_varies_like_a_person_but_is_reproducible():
    task = Task(SCENE, "right_of", "cup", ("plate",))
    a = [PERSON.find_position(task, np.random.default_rng(s)) for s in range(8)]
    b = [PERSON.find_position(task, np.random.default_rng(s)) for s in range(8)]
    np.testing.assert_array_equal(a, b)
    gaps = [geometry.footprint_distance(CUP.moved(tuple(p)), PLATE) for p in a]
    assert np.std(gaps) > 0.005 and np.std([p[1] for p in a]) > 0.005


def test_a_person_with_a_narrow_sense_gives_up_rather_than_misplace():
    crowded = Scene((PLATE, CUP, SceneObject("tray", "box", (0.30, 0.22, 0.02), (0.28, 0.0, 0.01))))
    narrow = SimulatedPerson(PersonConfig(max_gap=0.01, tries=50))
    assert narrow.find_position(Task(crowded, "right_of", "cup", ("plate",)), np.random.default_rng(0)) is None
