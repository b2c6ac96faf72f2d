"""Sizes far from the demonstrated ones (issue 25, item 6): what a relation learned on catalogue
objects means for a marble or a 56 cm tray, in the default learner's size-aware frame."""

import math

import numpy as np
import pytest

from agent.core.relations import RelationRegistry
from agent.core.world import Scene, SceneObject, Task, yaw_quat
from agent.model.footprint import ContactDistance
from agent.model.frame import FrameConfig, frame_for
from agent.model.learning import LEARNERS, LearnedModel, demonstration_coords, fit_demonstrations
from tests.agent.helpers import box, demo, table_scene, task

REL = RelationRegistry()
DEFAULT = LEARNERS["default"]
FRAME = DEFAULT.frame


def tray(x: float = -0.1, y: float = 0.0, yaw: float = 0.0) -> SceneObject:
    """The 56 x 40 cm tray, the largest object of the imperfect teachers' tables."""
    return SceneObject("tray", "box", (0.56, 0.40, 0.025), (x, y, 0.0125), yaw_quat(yaw))


def marble(name: str, x: float, y: float) -> SceneObject:
    return SceneObject(name, "sphere", (0.016, 0.016, 0.016), (x, y, 0.008))


def centre_distance(frame_task: Task, xy: np.ndarray) -> float:
    ref = frame_task.scene.get(frame_task.references[0])
    return float(np.hypot(*(np.asarray(xy[:2]) - np.asarray(ref.position[:2]))))


def test_far_from_measures_the_centre_distance_less_half_the_contact_distance():
    t = task("far_from")  # the cup (8 cm) and the plate (24 cm): 16 cm apart centre to centre when touching
    frame = frame_for(t, REL["far_from"], FRAME)
    point = np.array([[-0.15 + 0.45, 0.10, 0.05]])  # 45 cm right of the plate's centre
    assert frame.to_cylindrical(point)[0, 0] == pytest.approx(0.45 - 0.16 / 2)


def test_far_from_a_marble_keeps_more_centre_distance_than_a_gap_would():
    """Taught with catalogue objects, "far from" carried over to two marbles in gap units puts them
    only the demonstrated gap apart, centre to centre; half the contact keeps half of what was lost."""
    taught = demo("far_from", (0.30, 0.10))  # the cup 45 cm from the plate's centre, a 29 cm gap
    small = Scene((marble("cup", 0.10, -0.10), marble("plate", -0.15, 0.10)))
    spec = REL["far_from"]
    placed = {}
    for name, frame_config in (("gap", FrameConfig(kind="size_aware")), ("default", FRAME)):
        config = type(DEFAULT)(**{**DEFAULT.__dict__, "frame": frame_config})
        x = demonstration_coords(taught, spec, config)
        world = frame_for(Task(small, "far_from", "cup", ("plate",)), spec, frame_config).to_world(x[None, :])[0]
        placed[name] = centre_distance(Task(small, "far_from", "cup", ("plate",)), world)
    assert placed["gap"] == pytest.approx(0.29 + 0.016, abs=5e-4)  # round footprints: circumscribed 32-gons
    assert placed["default"] == pytest.approx(0.45 - 0.08 + 0.008, abs=5e-4)


def test_far_from_a_large_tray_keeps_more_gap_than_the_centre_distance_would():
    taught = demo("far_from", (0.30, 0.10))  # 45 cm from the plate's centre, a 29 cm gap
    big = Scene((box("cup", 0.30, -0.25), tray(-0.2, 0.05)))
    t = Task(big, "far_from", "cup", ("tray",))
    spec = REL["far_from"]
    x = demonstration_coords(taught, spec, DEFAULT)
    world = frame_for(t, spec, FRAME).to_world(x[None, :])[0]
    d = world[:2] - np.asarray(big.get("tray").position[:2])
    contact = ContactDistance(big.get("tray"), big.get("cup"))(np.array([math.atan2(d[1], d[0])]))[0]
    gap = float(np.hypot(*d)) - contact
    assert gap == pytest.approx(0.45 - 0.16 / 2 - contact / 2, abs=1e-6)
    assert gap > 0.45 - contact  # what the centre distance alone would leave


@pytest.mark.parametrize("relation", ["right_of", "close_to", "behind"])
def test_only_far_from_shares_the_contact_the_others_measure_the_gap(relation):
    frame = frame_for(task(relation), REL[relation], FRAME)
    assert frame.contact_share == (0.5 if relation == "far_from" else 1.0)


@pytest.mark.parametrize("yaw", [0.0, 0.4, 1.1])
def test_a_far_from_frame_round_trips_about_a_turned_tray(yaw):
    scene = Scene((box("cup", 0.35, -0.2), tray(-0.15, 0.05, yaw)))
    frame = frame_for(Task(scene, "far_from", "cup", ("tray",)), REL["far_from"], FRAME)
    rng = np.random.default_rng(2)
    points = np.column_stack([rng.uniform(-0.5, 0.5, 60), rng.uniform(-0.35, 0.35, 60), rng.uniform(0, 0.2, 60)])
    np.testing.assert_allclose(frame.to_world(frame.to_cylindrical(points)), points, atol=1e-12)


def test_a_contact_share_outside_zero_to_one_is_refused():
    with pytest.raises(ValueError, match="far_from"):
        FrameConfig(kind="size_aware", contact_shares=(("far_from", 1.5),))


def test_behind_a_56_cm_tray_beyond_its_back_edge_off_the_centres_axis_is_within_the_learned_azimuth():
    """Taught 5 cm behind a plate; behind the tray the cup 20 cm to the side of the centre's axis
    (35 degrees from it) is still typical, 40 cm to the side (past the corner, 54 degrees, which
    the person would not call behind) is not."""
    taught = demo("behind", (-0.15, 0.10 + 0.12 + 0.04 + 0.05))
    spec = REL["behind"]
    model = LearnedModel(fit_demonstrations([taught], spec, DEFAULT), spec, DEFAULT)
    t = Task(Scene((box("cup", 0.30, -0.25), tray(-0.1, -0.05))), "behind", "cup", ("tray",))
    beyond_the_back_edge = -0.05 + 0.20 + 0.04 + 0.05
    side, corner = (np.array([[-0.1 + dx, beyond_the_back_edge, 0.05]]) for dx in (0.20, 0.40))
    assert model.typical(t, side, 0.995)[0]
    assert not model.typical(t, corner, 0.995)[0]


def test_a_large_target_at_a_learned_ray_gap_is_never_farther_than_that_from_the_reference():
    """close to with a 56 cm tray as the target: the gap along the ray from the reference's
    centre is never less than the gap between the footprints, so a gap learned with a cup
    puts the tray at most that far away, at any azimuth."""
    from sim import geometry

    scene = Scene((box("cup", 0.30, -0.20), tray(-0.2, 0.1, yaw=0.5)))
    t = Task(scene, "close_to", "tray", ("cup",))
    frame = frame_for(t, REL["close_to"], FRAME)
    for phi in np.linspace(-math.pi, math.pi, 13, endpoint=False):
        world = frame.to_world(np.array([[0.06, phi, 0.0]]))[0]
        moved = scene.get("tray").moved((world[0], world[1], 0.0125))
        assert geometry.footprint_distance(moved, scene.get("cup")) <= 0.06 + 1e-9


def test_the_height_of_a_target_on_the_table_is_zero_beside_a_marble_and_a_basket():
    for ref in (marble("plate", -0.15, 0.10), SceneObject("plate", "box", (0.38, 0.28, 0.14), (-0.15, 0.1, 0.07))):
        scene = table_scene().with_object(ref)
        frame = frame_for(Task(scene, "right_of", "cup", ("plate",)), REL["right_of"], FRAME)
        assert frame.to_cylindrical(np.array([[0.4, 0.0, 0.05]]))[0, 2] == pytest.approx(0.0, abs=1e-12)


def test_a_memory_learned_with_the_far_from_share_reads_its_configuration_back(tmp_path):
    from agent.memory.long_term import LongTermMemory

    path = tmp_path / "memory.sqlite"
    with LongTermMemory(path, config=DEFAULT) as m:
        m.add_demonstration(demo("far_from", (0.30, 0.10), "far_from-001"))
    with LongTermMemory(path, read_only=True) as m:
        assert m.config_known and m.config == DEFAULT


def test_a_memory_of_a_frame_without_shares_is_stored_as_before_they_existed():
    """Files learned before the field existed still name their configuration."""
    import json

    from agent.memory.long_term import _config_json

    assert "contact_shares" not in json.loads(_config_json(LEARNERS["paper"]))["frame"]
    assert json.loads(_config_json(DEFAULT))["frame"]["contact_shares"] == [["far_from", 0.5]]


def test_a_far_from_model_is_described_by_its_gap_not_its_half_contact_radius():
    from agent.model.describe import in_units

    taught = demo("far_from", (0.30, 0.10))  # 45 cm between the centres, 16 cm of it contact: a 29 cm gap
    spec = REL["far_from"]
    m = in_units(spec, fit_demonstrations([taught], spec, DEFAULT), [taught], DEFAULT)
    assert m is not None and m.gap and m.distance_cm == pytest.approx(29.0, abs=1e-6)
